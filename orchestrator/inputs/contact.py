"""The contact law and its coefficients, particle-particle and particle-wall."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from orchestrator.inputs.base import Strict


class Contact(Strict):
    """Contact law and its coefficients, particle-particle and particle-wall."""

    normal_model: Literal["hertz"] = "hertz"
    rolling_model: Literal["epsd2", "cdt", "epsd", "epsd3"] = "epsd2"
    sliding_friction: float = Field(0.5, ge=0)
    rolling_friction: float = Field(0.3, ge=0)
    restitution: float = Field(0.5, gt=0, le=1)
    wall_sliding_friction: float = Field(0.5, ge=0)
    wall_rolling_friction: float = Field(0.3, ge=0)
    wall_restitution: float | None = Field(None, gt=0, le=1, description="default: restitution")
    rolling_viscous_damping: float = Field(0.3, ge=0, description="epsd and epsd3 only")
    rolling_stiffness: float = Field(2.25, gt=0, description="epsd3 prefactor")
    cohesion_model: Literal["none", "sjkr"] = Field(
        "none", description="sjkr: simplified JKR, particle-particle only"
    )
    cohesion_energy_density: float = Field(0.0, ge=0, description="J/m3, sjkr only")

    @property
    def wall_restitution_value(self) -> float:
        return self.restitution if self.wall_restitution is None else self.wall_restitution
