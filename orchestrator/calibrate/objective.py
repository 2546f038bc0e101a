"""How far measures are from their targets, in units of the targets' measurement error.

The cumulative error of a run is ``sum_i w_i ((y_i - t_i) / e_i)^2`` over the targeted
measures ``i`` (value ``y_i``, target ``t_i`` with error ``e_i``, weight ``w_i``, 1 by
default): 0 on target, 1 per measure at the edge of its band.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from orchestrator.workflow.targets import Target


@dataclass(frozen=True)
class Comparison:
    measure: str
    value: float
    target: float
    error: float

    @property
    def normalised(self) -> float:
        return (self.value - self.target) / self.error

    @property
    def within(self) -> bool:
        return abs(self.value - self.target) <= self.error

    def to_json(self) -> dict:
        return {
            "value": self.value,
            "target": self.target,
            "error": self.error,
            "normalised": self.normalised,
            "within": self.within,
        }


def compare(measures: Mapping[str, float], targets: Mapping[str, Target]) -> list[Comparison]:
    """One comparison per target whose measure is present."""
    return [
        Comparison(name, float(measures[name]), t.value, t.error)
        for name, t in targets.items()
        if name in measures
    ]


def cumulative_error(
    measures: Mapping[str, float],
    targets: Mapping[str, Target],
    weights: Mapping[str, float] | None = None,
) -> float:
    weights = weights or {}
    return sum(weights.get(c.measure, 1.0) * c.normalised**2 for c in compare(measures, targets))
