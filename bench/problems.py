"""Analytic forward models for the calibration-efficiency benchmark (numpy only).

Two Python environments import this file: demcal's (bench/calibration_efficiency.py)
and the peers' (bench/peers_runner.py and bench/acces_user_script.py, with GrainLearning
and ACCES installed), so it must not import demcal. The measures are those of
tests/unit/analytic.py, written as one formula with a table of coefficients:

    y = base + a (1 - exp(-3 s)) + b s + c r      (s sliding, r rolling friction)

The hidden truth is off the centre of the box on purpose: ACCES (CMA-ES) starts its
search at the centre, and a truth there would be found by its first mean.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

NAMES = ("sliding_friction", "rolling_friction")
SPACE = {"sliding_friction": (0.1, 0.9), "rolling_friction": (0.0, 0.5)}
LOW = np.array([SPACE[n][0] for n in NAMES])
HIGH = np.array([SPACE[n][1] for n in NAMES])
TRUTH = {"sliding_friction": 0.62, "rolling_friction": 0.17}

#: measure -> (base, a, b, c); see the module docstring.
COEFFICIENTS = {
    "aor_deg": (18.0, 14.0, 0.0, 28.0),  # like an angle of repose: up with both frictions
    "mass_kg": (2.0, 0.0, 3.0, -4.0),  # up with sliding, down with rolling: crosses aor
    "twin_deg": (10.0, 7.0, 0.0, 15.0),  # nearly aor's combination: an ill-posed pair
}


def measure(name: str, params: Mapping[str, float]) -> float:
    base, a, b, c = COEFFICIENTS[name]
    s, r = params["sliding_friction"], params["rolling_friction"]
    return float(base + a * (1.0 - np.exp(-3.0 * s)) + b * s + c * r)


@dataclass(frozen=True)
class Problem:
    """Targets are the measures at TRUTH with band half-widths ``errors``."""

    name: str
    errors: dict[str, float]
    description: str
    noise: float = 0.0  # standard deviation of the scatter, as a share of each band
    fail_above: float | None = None  # runs fail where sliding_friction exceeds this
    unique: bool = True  # False: the bands overlap along a valley, no unique truth

    @property
    def targets(self) -> dict[str, float]:
        return {m: measure(m, TRUTH) for m in self.errors}

    def fails(self, params: Mapping[str, float]) -> bool:
        return self.fail_above is not None and params["sliding_friction"] > self.fail_above

    def evaluate(self, params: Mapping[str, float], rng: np.random.Generator | None = None):
        """The measured values at ``params``, or None where the run fails."""
        if self.fails(params):
            return None
        values = {m: measure(m, params) for m in self.errors}
        if self.noise:
            rng = rng if rng is not None else np.random.default_rng()
            for m, e in self.errors.items():
                values[m] += self.noise * e * float(rng.standard_normal())
        return values

    def normalised(self, values: Mapping[str, float]) -> dict[str, float]:
        return {m: (values[m] - t) / self.errors[m] for m, t in self.targets.items()}

    def cumulative(self, values: Mapping[str, float]) -> float:
        """demcal's cumulative error: sum over measures of ((y - t) / e)^2."""
        return float(sum(z * z for z in self.normalised(values).values()))

    def inside(self, values: Mapping[str, float] | None) -> bool:
        return values is not None and all(abs(z) <= 1.0 for z in self.normalised(values).values())


CROSSING = {"aor_deg": 0.7, "mass_kg": 0.15}

PROBLEMS = {
    p.name: p
    for p in (
        Problem("crossing", dict(CROSSING), "aor + mass: isolines cross"),
        Problem(
            "three",
            {**CROSSING, "twin_deg": 0.5},
            "aor + mass + twin: three measures",
        ),
        Problem(
            "noisy",
            dict(CROSSING),
            "aor + mass, each run scattered by a fifth of the band",
            noise=0.2,
        ),
        Problem(
            "ill_posed",
            {"aor_deg": 0.7, "twin_deg": 0.5},
            "aor + twin: isolines nearly parallel",
            unique=False,
        ),
        Problem(
            "failing",
            dict(CROSSING),
            "aor + mass, runs fail where sliding friction > 0.7",
            fail_above=0.7,
        ),
    )
}


def to_unit(params: Mapping[str, float]) -> np.ndarray:
    return (np.array([params[n] for n in NAMES]) - LOW) / (HIGH - LOW)


def from_unit(unit) -> dict[str, float]:
    values = LOW + np.asarray(unit, dtype=float) * (HIGH - LOW)
    return dict(zip(NAMES, map(float, values), strict=True))


def unit_distance(a: Mapping[str, float], b: Mapping[str, float]) -> float:
    """Euclidean distance in the unit box (each parameter's range scaled to 1)."""
    return float(np.linalg.norm(to_unit(a) - to_unit(b)))


def distance_to_feasible(problem: Problem, params: Mapping[str, float], n: int = 201) -> float:
    """Unit-box distance from ``params`` to the nearest point where every noise-free
    measure is inside its band (0 inside; the honest error when the truth is not unique)."""
    u = np.linspace(0.0, 1.0, n)
    grid = np.column_stack([g.ravel() for g in np.meshgrid(u, u, indexing="ij")])
    values = LOW + grid * (HIGH - LOW)
    ok = np.ones(len(grid), dtype=bool)
    for m, t in problem.targets.items():
        base, a, b, c = COEFFICIENTS[m]
        y = base + a * (1 - np.exp(-3 * values[:, 0])) + b * values[:, 0] + c * values[:, 1]
        ok &= np.abs(y - t) <= problem.errors[m]
    if problem.fail_above is not None:
        ok &= values[:, 0] <= problem.fail_above
    if not ok.any():
        return float("inf")
    return float(np.min(np.linalg.norm(grid[ok] - to_unit(params), axis=1)))
