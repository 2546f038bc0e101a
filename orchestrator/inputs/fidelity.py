"""How much of a scene is modelled: time step, settling, particle scale, periodic depth."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from orchestrator.errors import ConfigError
from orchestrator.inputs.base import Strict

#: The fields each particle scaling method takes (besides ``method``).
SCALE_FIELDS = {"exact": ("factor",), "coarse_graining": ("factor",), "scalping": ("cut_radius",)}


class ParticleScale(Strict):
    """Scaling of the size distribution to afford a scene (chapter §1.5.2).

    ``exact``: every radius times ``factor``, a geometrically similar scene (the rig
    grows with the particles, the count stays). ``coarse_graining``: every radius times
    ``factor`` with the density kept while the rig stays, so the count falls as
    ``factor**-3``. ``scalping``: the size classes below ``cut_radius`` (m) are removed
    and the lost mass fraction is reported; the rig stays.
    """

    method: Literal["exact", "scalping", "coarse_graining"]
    factor: float | None = Field(None, gt=0, description="exact, coarse_graining")
    cut_radius: float | None = Field(None, gt=0, description="m, scalping")

    @model_validator(mode="after")
    def _fields_of_method(self) -> ParticleScale:
        allowed = SCALE_FIELDS[self.method]
        for name in sorted(self.model_fields_set - {"method"}):
            if name not in allowed and getattr(self, name) is not None:
                raise ConfigError(
                    f"{name}: not used by {self.method} scaling, got {name}="
                    f"{getattr(self, name)!r}; it takes: {', '.join(allowed)}",
                    field=name,
                )
        for name in allowed:
            if getattr(self, name) is None:
                raise ConfigError(
                    f"{name}: {self.method} scaling needs {name} "
                    f"({ParticleScale.model_fields[name].description}, > 0)",
                    field=name,
                )
        return self


class Fidelity(Strict):
    """How much of the scene is modelled; each knob trades accuracy for time."""

    timestep_fraction: float = Field(0.2, gt=0, description="of the Rayleigh time")
    max_timestep_fraction: float = Field(0.35, gt=0, description="refused above this")
    settle_velocity: float = Field(0.005, gt=0, description="m/s, RMS translational")
    settle_check_interval_s: float = Field(
        0.05, gt=0, description="s, simulated time between settle checks"
    )
    settle_max_time_s: float = Field(
        5.0, gt=0, description="s, cap per settle phase; a run that hits it is not settled"
    )
    thermo_interval_s: float = Field(
        0.05, gt=0, description="s, simulated time between thermo lines in the log"
    )
    particle_scale: ParticleScale | None = None
    periodic_depth: bool = Field(
        False,
        description="plane tests (draw_down, shear_box): true models the depth (y) as a "
        "periodic slice of an endless rig, geometry.depth deep (boundary f p f, no front "
        "and back walls), so the angles carry no wall friction; false (default) models a "
        "slab between frictional front and back walls. Other experiments refuse true",
    )
