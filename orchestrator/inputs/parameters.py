"""The calibratable parameters: the one table of where each lives, its LIGGGHTS name and
whether it acts between particles or on the walls, and the typed ways to read and set them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from pydantic import ValidationError, model_validator

from orchestrator.errors import ConfigError
from orchestrator.inputs.base import Strict
from orchestrator.inputs.contact import Contact
from orchestrator.inputs.material import Material


@dataclass(frozen=True)
class ParameterInfo:
    name: str
    section: Literal["contact", "material"]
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


class Range(Strict):
    """The range a free parameter is calibrated within."""

    low: float
    high: float

    @model_validator(mode="after")
    def _ordered(self) -> Range:
        if not self.low < self.high:
            raise ValueError(f"low < high must hold, got low={self.low:g}, high={self.high:g}")
        return self


def parameter(name: str) -> ParameterInfo:
    """The parameter called ``name``; an unknown name lists the known ones."""
    try:
        return PARAMETERS[name]
    except KeyError:
        raise ConfigError(
            f"unknown parameter {name!r}; known parameters: {', '.join(PARAMETERS)}",
            field=name,
        ) from None


def parameter_values(material: Material, contact: Contact) -> dict[str, float]:
    """Every calibratable value of a material and contact law (not only the free ones)."""
    values = {}
    for name, info in PARAMETERS.items():
        section = contact if info.section == "contact" else material
        values[name] = getattr(section, name)
    values["wall_restitution"] = contact.wall_restitution_value
    return values


def with_values(
    material: Material, contact: Contact, values: dict[str, float]
) -> tuple[Material, Contact]:
    """``material`` and ``contact`` with parameter values applied, validated again."""
    changes: dict[str, dict[str, float]] = {"material": {}, "contact": {}}
    for name, value in values.items():
        changes[parameter(name).section][name] = value
    resolved = []
    for section, model in (("material", material), ("contact", contact)):
        data = {**model.model_dump(exclude_none=True), **changes[section]}
        try:
            resolved.append(type(model).model_validate(data))
        except ValidationError as exc:
            from_pydantic = exc.errors()[0]
            where = ".".join(str(p) for p in from_pydantic["loc"])
            field = f"{section}.{where}" if where else section
            value = from_pydantic.get("input")
            raise ConfigError(
                f"{field}: {from_pydantic['msg'].removeprefix('Value error, ')}, got {value!r}",
                field=field,
            ) from None
    return resolved[0], resolved[1]
