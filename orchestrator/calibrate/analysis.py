"""Bands, their overlap and an honest verdict, from response surfaces (chapter §1.7).

A point of the parameter box is inside measure i's band when
``|y_i(p) - t_i| <= e_i + widen * s_i + u_i(p)`` (target ``t_i`` with error ``e_i``,
repeat spread ``s_i``, and ``u_i`` the posterior standard deviation of the surface's mean
there, its own noise taken out): where the runs scatter more than the band and are too
few to average it out, the surface is not known well enough to exclude a point, and the
region grows, so a noisy calibration cannot claim ``unique``. The feasible region is the
intersection of all bands; the answer is the point of least cumulative error
``sum_i w_i ((y_i - t_i) / e_i)^2`` inside it, taken in expectation over the surfaces'
posterior (so an unexplored corner is not the answer).

Verdicts: ``unique`` when the feasible region spans at most ``unique_extent`` of every
parameter's range; ``ambiguous`` when it is larger (one measure over two parameters is
always ambiguous: its band is a strip along an isoline, chapter Figure 1.3);
``no_overlap`` when the bands do not meet, with the conflicting pairs named and the
least-error compromise given.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from orchestrator.calibrate.space import Space
from orchestrator.workflow.schema import Target

Predictor = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]

#: Isolines closer than this (degrees between the gradients) are "nearly parallel".
PARALLEL_DEG = 20.0


@dataclass
class Analysis:
    verdict: str
    best: dict[str, float]
    predicted: dict[str, float]
    cumulative_error: float
    feasible_fraction: float
    extents: dict[str, tuple[float, float]]
    conflicts: list[tuple[str, str]] = field(default_factory=list)
    unreachable: list[str] = field(default_factory=list)
    parallel: list[tuple[str, str, float]] = field(default_factory=list)
    advice: str = ""

    def to_json(self) -> dict:
        return {
            "verdict": self.verdict,
            "parameters": self.best,
            "predicted": self.predicted,
            "cumulative_error": self.cumulative_error,
            "feasible_fraction": self.feasible_fraction,
            "feasible_extent": {k: list(v) for k, v in self.extents.items()},
            "conflicts": [list(c) for c in self.conflicts],
            "unreachable": self.unreachable,
            "nearly_parallel": [
                {"measures": [a, b], "angle_deg": angle} for a, b, angle in self.parallel
            ],
            "advice": self.advice,
        }


@dataclass
class Bands:
    """Surfaces and band masks evaluated on a set of unit-cube points."""

    points: np.ndarray
    values: dict[str, np.ndarray]
    inside: dict[str, np.ndarray]
    blocked: np.ndarray
    cumulative: np.ndarray
    #: ``sum_i w_i (s_i / e_i)^2`` from the surfaces' posterior std: large where no run is
    uncertainty: np.ndarray | None = None

    @property
    def expected(self) -> np.ndarray:
        """The expected cumulative error under the posterior (mean term plus variance term):
        the answer is chosen on it, so it stays where runs support the surfaces."""
        return self.cumulative if self.uncertainty is None else self.cumulative + self.uncertainty

    @property
    def feasible(self) -> np.ndarray:
        mask = ~self.blocked
        for inside in self.inside.values():
            mask &= inside
        return mask


def mean_uncertainty(std, noise_std: float) -> np.ndarray:
    """The posterior standard deviation of a surface's mean, from its predictive one
    (which includes the scatter of a single new run, ``noise_std``)."""
    return np.sqrt(np.maximum(np.square(std) - noise_std**2, 0.0))


def evaluate_bands(
    points: np.ndarray,
    predictors: Mapping[str, Predictor],
    targets: Mapping[str, Target],
    *,
    weights: Mapping[str, float] | None = None,
    spread: Mapping[str, float] | None = None,
    widen: float = 0.0,
    blocked: Callable[[np.ndarray], np.ndarray] | None = None,
    noise: Mapping[str, float] | None = None,
) -> Bands:
    """``noise``: each surface's fitted run-to-run scatter; given, the bands also widen
    by the posterior uncertainty of the surface's mean (module docstring)."""
    weights = weights or {}
    spread = spread or {}
    values, inside = {}, {}
    cumulative = np.zeros(len(points))
    uncertainty = np.zeros(len(points))
    for name, target in targets.items():
        mean, std = predictors[name](points)
        values[name] = mean
        band = target.error + widen * spread.get(name, 0.0)
        if noise is not None:
            band = band + mean_uncertainty(std, noise.get(name, 0.0))
        inside[name] = np.abs(mean - target.value) <= band
        weight = weights.get(name, 1.0)
        cumulative += weight * ((mean - target.value) / target.error) ** 2
        uncertainty += weight * (np.asarray(std) / target.error) ** 2
    mask = blocked(points) if blocked is not None else np.zeros(len(points), dtype=bool)
    return Bands(points, values, inside, mask, cumulative, uncertainty)


def analyse(
    space: Space,
    predictors: Mapping[str, Predictor],
    targets: Mapping[str, Target],
    *,
    weights: Mapping[str, float] | None = None,
    spread: Mapping[str, float] | None = None,
    widen: float = 0.0,
    unique_extent: float = 0.2,
    blocked: Callable[[np.ndarray], np.ndarray] | None = None,
    resolution: int | None = None,
    noise: Mapping[str, float] | None = None,
) -> Analysis:
    """The verdict of the targets over the whole parameter box."""
    if not targets:
        raise ValueError("an analysis needs at least one target")
    points = space.mesh(resolution)
    bands = evaluate_bands(
        points,
        predictors,
        targets,
        weights=weights,
        spread=spread,
        widen=widen,
        blocked=blocked,
        noise=noise,
    )
    feasible = bands.feasible
    open_points = ~bands.blocked
    pool = feasible if feasible.any() else open_points
    if not pool.any():
        pool = np.ones(len(points), dtype=bool)
    index = np.flatnonzero(pool)[np.argmin(bands.expected[pool])]
    best_unit = points[index]
    best = space.from_unit(best_unit)[0]
    predicted = {name: float(v[index]) for name, v in bands.values.items()}
    parallel = _parallel_isolines(space, predictors, targets, best_unit)

    if not feasible.any():
        conflicts = [
            (a, b)
            for a, b in itertools.combinations(targets, 2)
            if not (bands.inside[a] & bands.inside[b] & open_points).any()
        ]
        unreachable = [n for n in targets if not (bands.inside[n] & open_points).any()]
        advice = _no_overlap_advice(
            conflicts, unreachable, bands, targets, open_points, noise or {}
        )
        return Analysis(
            "no_overlap",
            best,
            predicted,
            float(bands.cumulative[index]),
            0.0,
            {},
            conflicts,
            unreachable,
            parallel,
            advice,
        )

    lows = points[feasible].min(axis=0)
    highs = points[feasible].max(axis=0)
    extents = {
        name: (
            float(space.low[k] + lows[k] * space.span[k]),
            float(space.low[k] + highs[k] * space.span[k]),
        )
        for k, name in enumerate(space.names)
    }
    wide = [n for k, n in enumerate(space.names) if highs[k] - lows[k] > unique_extent]
    verdict = "ambiguous" if wide else "unique"
    advice = "" if not wide else _ambiguous_advice(space, targets, wide, parallel)
    return Analysis(
        verdict,
        best,
        predicted,
        float(bands.cumulative[index]),
        float(feasible.mean()),
        extents,
        [],
        [],
        parallel,
        advice,
    )


def _gradient(predictor: Predictor, x: np.ndarray, h: float = 1e-3) -> np.ndarray:
    grad = np.zeros(len(x))
    for k in range(len(x)):
        up, down = x.copy(), x.copy()
        up[k] = min(x[k] + h, 1.0)
        down[k] = max(x[k] - h, 0.0)
        grad[k] = (predictor(up[None])[0][0] - predictor(down[None])[0][0]) / (up[k] - down[k])
    return grad


def _parallel_isolines(space, predictors, targets, x) -> list[tuple[str, str, float]]:
    """Pairs of measures whose isolines meet at a shallow angle at ``x`` (unit cube)."""
    if space.dim < 2:
        return []
    grads = {}
    for name, target in targets.items():
        g = _gradient(predictors[name], x) / target.error
        if np.linalg.norm(g) > 0:
            grads[name] = g / np.linalg.norm(g)
    pairs = []
    for a, b in itertools.combinations(grads, 2):
        angle = math.degrees(math.acos(min(1.0, abs(float(grads[a] @ grads[b])))))
        if angle < PARALLEL_DEG:
            pairs.append((a, b, round(angle, 1)))
    return pairs


def _ambiguous_advice(space, targets, wide, parallel) -> str:
    names = list(targets)
    if len(names) < space.dim:
        return (
            f"{len(names)} measure(s) ({', '.join(names)}) cannot pin down {space.dim} "
            f"parameters ({', '.join(space.names)}): the feasible set stretches along "
            f"{', '.join(wide)}; add an independent measure, from a test sensitive to "
            f"{wide[0]} (chapter §1.7.1)"
        )
    if parallel:
        described = "; ".join(f"{a} and {b} ({angle:g} deg apart)" for a, b, angle in parallel)
        return (
            f"the isolines of {described} are nearly parallel at the best point, so the "
            f"overlap stretches along {', '.join(wide)}; add a measure whose isoline crosses "
            "them (one that is sensitive to a different combination of the parameters), "
            "or tighten the measurement errors"
        )
    return (
        f"the overlap is wide along {', '.join(wide)}: the measurement errors are large "
        "compared with how much the measures change; tighten them or add a measure"
    )


def _no_overlap_advice(conflicts, unreachable, bands, targets, open_points, noise) -> str:
    parts = []
    for name in unreachable:
        values = bands.values[name][open_points]
        scatter = noise.get(name, 0.0)
        if scatter > values.max() - values.min():
            remedy = (
                f"but the runs scatter by about +-{scatter:.3g} around that surface, more "
                "than it changes: repeat each set with more seeds (calibration.repeats) or "
                "use more particles before trusting this"
            )
        else:
            remedy = "widen the ranges or check the target"
        parts.append(
            f"{name} never reaches {targets[name].value:g} +- {targets[name].error:g} inside "
            f"the parameter ranges (it spans {values.min():.4g} to {values.max():.4g}): {remedy}"
        )
    reachable_conflicts = [c for c in conflicts if not set(c) & set(unreachable)]
    if reachable_conflicts:
        pairs = ", ".join(f"{a} vs {b}" for a, b in reachable_conflicts)
        parts.append(
            f"the bands of {pairs} do not meet: no parameter set satisfies both; the least "
            "cumulative error is given as a compromise"
        )
    if not parts:
        group = _smallest_disjoint_group(bands, targets, open_points)
        parts.append(
            "every two bands meet, but no parameter set lies in all of "
            f"{', '.join(group)} at once; the least cumulative error is given as a compromise"
        )
    noisy = [
        f"{name} (+-{noise[name]:.3g} against a band of +-{targets[name].error:g})"
        for name in targets
        if noise.get(name, 0.0) > 0.5 * targets[name].error
    ]
    if noisy:
        parts.append(
            "the runs scatter by a large part of the band for "
            + ", ".join(noisy)
            + ": repeat each set (calibration.repeats) and widen the bands by the spread "
            "(calibration.widen), or use more particles"
        )
    return "; ".join(parts)


def _smallest_disjoint_group(bands, targets, open_points) -> list[str]:
    """The fewest measures whose bands have no point in common."""
    names = list(targets)
    for size in range(3, len(names) + 1):
        for group in itertools.combinations(names, size):
            inside = open_points.copy()
            for name in group:
                inside &= bands.inside[name]
            if not inside.any():
                return list(group)
    return names
