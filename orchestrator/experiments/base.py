"""The small protocol every calibration test follows."""

from __future__ import annotations

import logging
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

from pydantic import BaseModel, ConfigDict

if TYPE_CHECKING:
    from orchestrator.deck import Scene
    from orchestrator.runspec import RunSpec

log = logging.getLogger(__name__)

#: Chapter §1.5.2: at least 10-20 particles across every dimension of the rig.
MIN_PARTICLES_ACROSS = 10


class Geometry(BaseModel):
    """Base of every experiment's geometry block (strict, frozen, SI units)."""

    model_config = ConfigDict(extra="forbid", frozen=True)


class Experiment:
    """One calibration test of the chapter's Table 1.2: a deck template plus its measures.

    ``scene`` derives the template variables and rig files for a run (pure). ``read``
    loads the run's outputs through ``orchestrator.io`` (the only step that touches
    files) and ``evaluate`` turns them into measures with pure functions, so that tests
    can feed ``evaluate`` synthetic outputs of known answer.
    """

    kind: ClassVar[str]
    version: ClassVar[int]
    template: ClassVar[str]
    Geometry: ClassVar[type[Geometry]]
    #: measure name -> unit
    measures: ClassVar[dict[str, str]]
    #: Whether the deck can model the depth (y) as periodic (``fidelity.periodic_depth``):
    #: only plane tests, whose measured faces are uniform along the depth, can.
    takes_periodic_depth: ClassVar[bool] = False

    def scene(self, spec: RunSpec, dt: float) -> Scene:
        raise NotImplementedError

    def read(self, run_dir: Path) -> Any:
        raise NotImplementedError

    def evaluate(self, outputs: Any, spec: RunSpec) -> dict[str, Any]:
        raise NotImplementedError

    def measure(self, run_dir: Path, spec: RunSpec) -> dict[str, Any]:
        """The measures of a finished run, on the spec as its deck modelled it.

        With particle scaling that is the scaled material; with clumps, dumped masses are
        shared out over each clump's spheres (shapes.with_sphere_masses).
        """
        from orchestrator.deck import modelled_spec
        from orchestrator.shapes import with_sphere_masses

        modelled = modelled_spec(spec)
        outputs = with_sphere_masses(self.read(run_dir), modelled.material)
        return self.evaluate(outputs, modelled)


def particles_across_warning(name: str, size: float, particle_diameter: float) -> str | None:
    """A warning when a rig dimension holds fewer than 10 particle diameters."""
    across = size / particle_diameter
    if across >= MIN_PARTICLES_ACROSS:
        return None
    return (
        f"geometry.{name}: {size:.4g} m is only {across:.1f} particle diameters across; "
        f"at least {MIN_PARTICLES_ACROSS}-20 are recommended (chapter §1.5.2), "
        "expect wall effects"
    )


def free_fall_time(height: float, gravity: float = 9.81) -> float:
    return math.sqrt(2.0 * max(height, 0.0) / gravity)
