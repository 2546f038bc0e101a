"""The calibratable parameters: where each lives in a workflow and its LIGGGHTS name."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ParameterInfo:
    name: str
    section: str
    liggghts: str
    unit: str
    description: str

    @property
    def path(self) -> str:
        return f"{self.section}.{self.name}"


PARAMETERS: dict[str, ParameterInfo] = {
    p.name: p
    for p in (
        ParameterInfo(
            "sliding_friction", "contact", "coefficientFriction", "1", "particle-particle"
        ),
        ParameterInfo(
            "rolling_friction", "contact", "coefficientRollingFriction", "1", "particle-particle"
        ),
        ParameterInfo("restitution", "contact", "coefficientRestitution", "1", "particle-particle"),
        ParameterInfo(
            "wall_sliding_friction", "contact", "coefficientFriction", "1", "particle-wall"
        ),
        ParameterInfo(
            "wall_rolling_friction", "contact", "coefficientRollingFriction", "1", "particle-wall"
        ),
        ParameterInfo(
            "wall_restitution", "contact", "coefficientRestitution", "1", "particle-wall"
        ),
        ParameterInfo("density", "material", "density", "kg/m3", "particle (solid) density"),
        ParameterInfo("youngs_modulus", "material", "youngsModulus", "Pa", "Hertz stiffness"),
        ParameterInfo("poisson_ratio", "material", "poissonsRatio", "1", "Hertz stiffness"),
    )
}


def parameter(name: str) -> ParameterInfo:
    """The parameter called ``name``; an unknown name lists the known ones."""
    from orchestrator.errors import ConfigError

    try:
        return PARAMETERS[name]
    except KeyError:
        raise ConfigError(
            f"unknown parameter {name!r}; known parameters: {', '.join(PARAMETERS)}",
            field=name,
        ) from None
