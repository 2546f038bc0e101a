"""The small protocol every calibration test follows."""

from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

from pydantic import BaseModel, ConfigDict, ValidationError

from orchestrator.errors import ConfigError
from orchestrator.inputs.derived import GRAVITY, mean_particle_volume, scaled_material
from orchestrator.inputs.psd import RIG_KEEPING_METHODS
from orchestrator.inputs.shapes import clump_sphere_masses
from orchestrator.io.frame import ParticleFrame

if TYPE_CHECKING:
    from orchestrator.run.runspec import RunSpec

log = logging.getLogger(__name__)

#: Chapter §1.5.2: at least 10-20 particles across every dimension of the rig.
MIN_PARTICLES_ACROSS = 10

#: The measures every complete run reports besides its experiment's own (run.checks).
GENERIC_MEASURES = {"max_overlap_ratio": "1"}


class Geometry(BaseModel):
    """Base of every experiment's geometry block (strict, frozen, SI units, finite)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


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
    #: Where the reference chapter treats the test (section, Table 1.2 row), for
    #: ``demcal describe``.
    chapter: ClassVar[str] = ""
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
        shared out over each clump's spheres (with_sphere_masses).
        """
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


def across_warnings(sizes: dict[str, float], particle_diameter: float) -> list[str]:
    """The particles-across warnings (chapter §1.5.2) for every named rig dimension."""
    found = (
        particles_across_warning(name, size, particle_diameter) for name, size in sizes.items()
    )
    return [w for w in found if w]


def free_fall_time(height: float, gravity: float = GRAVITY) -> float:
    return math.sqrt(2.0 * max(height, 0.0) / gravity)


def steps(duration_s: float, dt: float) -> int:
    return max(1, math.ceil(duration_s / dt))


@dataclass
class Scene:
    """What an experiment adds to a deck: template variables, files, warnings."""

    variables: dict[str, Any]
    files: dict[str, str] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)


def modelled_spec(spec: RunSpec) -> RunSpec:
    """``spec`` as its deck models it: ``fidelity.particle_scale`` applied (chapter §1.5.2).

    The material's sizes are scaled; for the methods that keep the rig (scalping, coarse
    graining) a ``geometry.particles`` count is rescaled so the same solid volume fills
    it. Without a particle scale the spec is returned as it is.
    """
    scale = spec.fidelity.particle_scale
    if scale is None:
        return spec
    material = scaled_material(spec.material, scale)
    geometry = spec.geometry
    count = getattr(geometry, "particles", None)
    if scale.method in RIG_KEEPING_METHODS and isinstance(count, int):
        ratio = mean_particle_volume(spec.material) / mean_particle_volume(material)
        scaled_count = max(1, round(count * ratio))
        try:
            geometry = type(geometry).model_validate(
                {**geometry.model_dump(), "particles": scaled_count}
            )
        except ValidationError as exc:
            raise ConfigError(
                f"geometry.particles: {scale.method} keeps the rig, so its {count} particles "
                f"become {scaled_count}, which the experiment refuses "
                f"({exc.errors()[0]['msg']}); give more particles or a smaller factor",
                field="geometry.particles",
            ) from None
    return dataclasses.replace(spec, material=material, geometry=geometry)


def with_sphere_masses(outputs, material):
    """``outputs`` of an experiment's ``read`` with every frame's clump masses shared out.

    Frames may sit inside dataclasses, dicts, lists or tuples; anything else is kept.
    Spheres (not clumps) and frames without masses pass unchanged.
    """
    if material.clump is None:
        return outputs
    if isinstance(outputs, ParticleFrame):
        if outputs.masses is None or not len(outputs):
            return outputs
        masses = clump_sphere_masses(outputs.masses, outputs.radii, material)
        return dataclasses.replace(outputs, masses=masses)
    if dataclasses.is_dataclass(outputs) and not isinstance(outputs, type):
        changes = {
            f.name: with_sphere_masses(getattr(outputs, f.name), material)
            for f in dataclasses.fields(outputs)
            if f.init
        }
        return dataclasses.replace(outputs, **changes)
    if isinstance(outputs, dict):
        return {key: with_sphere_masses(value, material) for key, value in outputs.items()}
    if isinstance(outputs, list | tuple):
        return type(outputs)(with_sphere_masses(value, material) for value in outputs)
    return outputs
