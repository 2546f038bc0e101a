"""Bands, the region where they hold, the answer and an honest verdict (chapter §1.7).

Judged in probability (``region.py``): for every point, the probability that every
measure's noise-free mean is inside its band, from the surfaces' posterior of the mean.
The band's half-width is the target's error, plus ``widen`` times the repeat spread
when set. The answer is the most probable point (ties broken by the least expected
cumulative error ``sum_i w_i E[((y_i - t_i) / e_i)^2]``), with that probability
reported; the region is where the probability reaches ``level`` (0.5 by default).
Beside it, ``not_excluded`` is where no band is excluded (every measure's mean within
``EXCLUDE_Z`` posterior standard deviations of its band): the parameters the runs cannot
yet rule out. Where the surfaces are uncertain it is wider than the region, which holds
only points whose every band is likely; a truth far from the runs can lie outside the
region and inside ``not_excluded``.

Verdicts follow from the region: ``unique`` when it spans at most ``unique_extent`` of
every parameter's range; ``ambiguous`` when it is wider (one measure over two
parameters always is: its band is a strip along an isoline, chapter Figure 1.3), or when
no point reaches the level but the surfaces are too uncertain to exclude the bands'
meeting (some point has every measure's mean within ``EXCLUDE_Z`` posterior standard
deviations of its band: runs that scatter more than the bands, too few to average it
out); and ``no_overlap`` when even that is excluded everywhere, with the conflicting
pairs named and the least-error compromise given.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from orchestrator.calibrate import advice as says
from orchestrator.calibrate.region import BASE_SAMPLES, InBand, Predictor, Region, locate, region_of
from orchestrator.calibrate.space import Space
from orchestrator.workflow.targets import Target

#: A band is excluded where the surface's mean lies more than this many posterior
#: standard deviations beyond it; the bands "do not meet" when no point has none excluded.
EXCLUDE_Z = 2.0

__all__ = ["EXCLUDE_Z", "Analysis", "Bands", "Predictor", "analyse", "evaluate_bands"]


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
    probability: float = 0.0  # that the answer has every measure in its band
    expected_error: float = 0.0
    region: Region | None = None
    #: the posterior std of each measure's noise-free mean at the answer
    uncertainty: dict[str, float] = field(default_factory=dict)
    #: each band's half-width (the target's error, widened when asked)
    half_widths: dict[str, float] = field(default_factory=dict)
    #: where no band is excluded (module docstring); empty when every point is excluded
    not_excluded: Region | None = None

    @property
    def precision(self) -> float:
        """How well the answer's measures are known: the largest posterior std of a
        measure's mean at the answer as a share of its band's half-width (inf if unknown)."""
        shares = [
            u / self.half_widths[n] for n, u in self.uncertainty.items() if n in self.half_widths
        ]
        return max(shares) if shares else float("inf")

    def to_json(self) -> dict:
        return {
            "verdict": self.verdict,
            "parameters": self.best,
            "predicted": self.predicted,
            "predicted_std": self.uncertainty,
            "probability_in_band": self.probability,
            "cumulative_error": self.cumulative_error,
            "expected_cumulative_error": self.expected_error,
            "feasible_fraction": self.feasible_fraction,
            "feasible_extent": {k: list(v) for k, v in self.extents.items()},
            "region": self.region.to_json() if self.region is not None else None,
            "not_excluded": (
                {
                    "z": EXCLUDE_Z,
                    "extent": {k: list(v) for k, v in self.not_excluded.extents.items()},
                    "fraction": self.not_excluded.fraction,
                }
                if self.not_excluded is not None
                else None
            ),
            "conflicts": [list(c) for c in self.conflicts],
            "unreachable": self.unreachable,
            "nearly_parallel": [
                {"measures": [a, b], "angle_deg": angle} for a, b, angle in self.parallel
            ],
            "advice": self.advice,
        }


@dataclass
class Bands:
    """Surfaces and in-band masks on some unit-cube points (for figures)."""

    points: np.ndarray
    values: dict[str, np.ndarray]
    inside: dict[str, np.ndarray]  # each measure in its band with probability >= level
    blocked: np.ndarray
    cumulative: np.ndarray  # of the posterior mean
    probability: np.ndarray  # every measure in its band
    level: float = 0.5

    @property
    def feasible(self) -> np.ndarray:
        return self.probability >= self.level


def evaluate_bands(points: np.ndarray, inband: InBand, level: float = 0.5) -> Bands:
    probe = inband.probe(points)
    cumulative = np.zeros(len(points))
    for name, target in inband.targets.items():
        w = inband.weights.get(name, 1.0)
        cumulative += w * ((probe.mean[name] - target.value) / target.error) ** 2
    blocked = inband.blocked(points) if inband.blocked is not None else np.zeros(len(points), bool)
    inside = {n: p >= level for n, p in probe.per_measure.items()}
    return Bands(points, probe.mean, inside, blocked, cumulative, probe.probability, level)


def make_inband(
    predictors: Mapping[str, Predictor],
    targets: Mapping[str, Target],
    *,
    weights: Mapping[str, float] | None = None,
    spread: Mapping[str, float] | None = None,
    widen: float = 0.0,
    blocked: Callable[[np.ndarray], np.ndarray] | None = None,
) -> InBand:
    spread = spread or {}
    widths = {n: t.error + widen * spread.get(n, 0.0) for n, t in targets.items()}
    return InBand(predictors, targets, dict(weights or {}), widths, blocked)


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
    level: float = 0.5,
    samples: int = BASE_SAMPLES,
    seed: int = 0,
    scatter: Mapping[str, float] | None = None,
) -> Analysis:
    """The verdict of the targets over the whole parameter box. ``predictors`` give the
    posterior of each measure's noise-free mean (``Surface.predict_mean``); ``scatter``
    each measure's run-to-run standard deviation, for the advice."""
    if not targets:
        raise ValueError("an analysis needs at least one target")
    scatter = scatter or {}
    inband = make_inband(
        predictors, targets, weights=weights, spread=spread, widen=widen, blocked=blocked
    )
    found = locate(inband, space.dim, level=level, samples=samples, seed=seed)
    region = region_of(space, found, level, inband)
    plausible = region_of(space, found, level, inband, inside=found.samples.plausible(z=EXCLUDE_Z))
    best = space.from_unit(found.answer)[0]
    cumulative = sum(
        (weights or {}).get(n, 1.0) * ((found.mean[n] - t.value) / t.error) ** 2
        for n, t in targets.items()
    )
    parallel = says.parallel_isolines(space, predictors, targets, found.answer)
    noisy = says.scatter_advice(targets, scatter)
    common = {
        "best": best,
        "predicted": found.mean,
        "cumulative_error": float(cumulative),
        "parallel": parallel,
        "probability": found.probability,
        "expected_error": found.expected,
        "region": region,
        "uncertainty": found.std,
        "half_widths": dict(inband.widths),
        "not_excluded": plausible,
    }

    def joined(*parts: str) -> str:
        return "; ".join(p for p in parts if p)

    if not region.empty:
        spans = region.spans()
        wide = [n for n in space.names if spans[n] > unique_extent]
        verdict = "ambiguous" if wide else "unique"
        told = "" if not wide else says.ambiguous_advice(space, targets, wide, parallel)
        return Analysis(
            verdict,
            feasible_fraction=region.fraction,
            extents=dict(region.extents),
            advice=joined(told, noisy),
            **common,
        )
    if not plausible.empty:
        return Analysis(
            "ambiguous",
            feasible_fraction=0.0,
            extents=dict(plausible.extents),
            advice=joined(says.uncertain_advice(found.probability, level), noisy),
            **common,
        )
    probe = found.samples
    open_points = (
        ~blocked(probe.points) if blocked is not None else np.ones(len(probe.points), bool)
    )
    ok = {n: probe.plausible(n, z=EXCLUDE_Z) for n in targets}
    conflicts = [(a, b) for a, b in itertools.combinations(targets, 2) if not (ok[a] & ok[b]).any()]
    unreachable = [n for n in targets if not ok[n].any()]
    told = says.no_overlap_advice(conflicts, unreachable, probe, targets, open_points, scatter)
    return Analysis(
        "no_overlap",
        feasible_fraction=0.0,
        extents={},
        conflicts=conflicts,
        unreachable=unreachable,
        advice=joined(told, noisy),
        **common,
    )
