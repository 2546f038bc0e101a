"""The registry of calibration tests: one module each, listed here explicitly."""

from __future__ import annotations

from orchestrator.errors import ConfigError
from orchestrator.experiments.base import Experiment
from orchestrator.experiments.bulk_density import BulkDensity
from orchestrator.experiments.cone import Cone
from orchestrator.experiments.confined_compression import ConfinedCompression
from orchestrator.experiments.direct_shear import DirectShear
from orchestrator.experiments.discharge import Discharge
from orchestrator.experiments.draw_down import DrawDown
from orchestrator.experiments.drop import DropTest
from orchestrator.experiments.funnel import Funnel
from orchestrator.experiments.inclined_wall import InclinedWall
from orchestrator.experiments.lifting_cylinder import LiftingCylinder
from orchestrator.experiments.penetration import Penetration
from orchestrator.experiments.rotating_drum import RotatingDrum
from orchestrator.experiments.shear_box import ShearBox

REGISTRY: dict[str, Experiment] = {
    e.kind: e
    for e in (
        LiftingCylinder(),
        RotatingDrum(),
        Funnel(),
        Cone(),
        BulkDensity(),
        DropTest(),
        InclinedWall(),
        ConfinedCompression(),
        DirectShear(),
        Penetration(),
        DrawDown(),
        ShearBox(),
        Discharge(),
    )
}


def get_experiment(kind: str) -> Experiment:
    """The experiment registered as ``kind``; unknown kinds list the known ones."""
    try:
        return REGISTRY[kind]
    except KeyError:
        raise ConfigError(
            f"kind: unknown experiment {kind!r}; known experiments: {', '.join(REGISTRY)}",
            field="kind",
        ) from None


__all__ = ["REGISTRY", "Experiment", "get_experiment"]
