"""What an experiment takes and gives, read from its code: geometry keys (default, unit,
meaning), measures (unit) and the chapter section, for ``demcal describe`` and the
workflow scaffold of ``demcal new``.

A geometry field's description reads ``"UNIT, meaning"`` (or only the meaning for a
count or a ratio), so the unit is not written twice.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from typing import Any

from orchestrator.experiments import get_experiment
from orchestrator.experiments.base import GENERIC_MEASURES

#: The units a geometry description may start with (SI, and degrees at the user edge).
UNITS = ("m/s", "deg/s", "kg/m3", "kg/s", "J/m3", "m", "s", "deg", "Pa", "kg")


@dataclass(frozen=True)
class GeometryKey:
    name: str
    #: the value a workflow gets without the key; None: derived from the particle size
    default: Any
    unit: str  # "" for counts and ratios
    meaning: str


@dataclass(frozen=True)
class ExperimentDescription:
    kind: str
    summary: str  # the first paragraph of the experiment's module docstring
    details: str  # the paragraphs after it: what the deck does and why
    chapter: str
    geometry: list[GeometryKey]
    measures: dict[str, str]  # measure -> unit, the experiment's own and the generic ones
    takes_periodic_depth: bool


def split_description(text: str | None) -> tuple[str, str]:
    """``"m/s, lift speed"`` -> ``("m/s", "lift speed")``; a text without a unit is all
    meaning."""
    text = (text or "").strip()
    head, _, rest = text.partition(",")
    if head.strip() in UNITS:
        return head.strip(), rest.strip()
    if text in UNITS:
        return text, ""
    return "", text


def geometry_keys(kind: str) -> list[GeometryKey]:
    """Every geometry key of ``kind`` in declaration order; an unknown kind is refused
    with the list of known ones."""
    model = get_experiment(kind).Geometry
    keys = []
    for name, field in model.model_fields.items():
        unit, meaning = split_description(field.description)
        default = field.get_default(call_default_factory=True)
        keys.append(GeometryKey(name, default, unit, meaning))
    return keys


def _paragraph(text: str) -> str:
    """A docstring paragraph on one line, or one line per ``- `` item of a list."""
    items: list[str] = []
    for line in text.splitlines():
        line = line.strip()
        if line.startswith("- ") or not items:
            items.append(line)
        else:
            items[-1] += " " + line
    return "\n".join(items)


def describe_experiment(kind: str) -> ExperimentDescription:
    experiment = get_experiment(kind)
    doc = sys.modules[type(experiment).__module__].__doc__ or ""
    paragraphs = [_paragraph(p) for p in doc.strip().split("\n\n") if p.strip()]
    summary = paragraphs[0] if paragraphs else ""
    return ExperimentDescription(
        kind=kind,
        summary=summary,
        details="\n\n".join(paragraphs[1:]),
        chapter=experiment.chapter,
        geometry=geometry_keys(kind),
        measures={**experiment.measures, **GENERIC_MEASURES},
        takes_periodic_depth=experiment.takes_periodic_depth,
    )
