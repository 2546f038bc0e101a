"""The probability that a point is in every band, and the region where it is likely.

For a point ``x`` of the unit box, measure ``i``'s surface gives the posterior of its
noise-free mean, normal with mean ``m_i(x)`` and standard deviation ``u_i(x)`` (the
scatter of a single run taken out). The point is in band ``i`` with probability
``Phi((t_i + b_i - m_i) / u_i) - Phi((t_i - b_i - m_i) / u_i)`` (``b_i`` the band's
half-width), and, the measures taken as independent, in every band with the product.
The region at a level is where that probability exceeds it.

It is computed on the continuous surfaces, not on a grid: a scrambled Sobol cloud, the
expected cumulative error minimised from its best points (so a region narrower than
the cloud's spacing is still found), then rounds of samples jittered around the
region's extreme and edge points at a shrinking scale. Extents and verdict so do not
depend on how many samples were drawn (to about 0.005 of the box).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize
from scipy.stats import norm, qmc

from orchestrator.calibrate.space import Space
from orchestrator.workflow.targets import Target

#: ``unit points -> (mean, std of the mean)`` of one measure's surface, noise excluded.
Predictor = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]

#: Sobol samples of the first cloud, by default (a power of two).
BASE_SAMPLES = 4096
#: Refinement rounds, each at half the previous jitter scale.
ROUNDS = 7
#: Points jittered per seed point and round.
JITTER = 12
#: Seed points of a refinement round.
SEEDS = 48
#: Probabilities within this of the largest count as equal (the answer tie-break).
TIE = 1e-3


@dataclass
class Probe:
    """What the surfaces say at some unit points."""

    points: np.ndarray
    probability: np.ndarray  # in every band
    per_measure: dict[str, np.ndarray]  # in each band
    mean: dict[str, np.ndarray]
    std: dict[str, np.ndarray]  # posterior std of each measure's noise-free mean
    expected: np.ndarray  # expected cumulative error, sum_i w_i E[((y_i - t_i) / e_i)^2]
    #: how many posterior standard deviations each measure's mean lies beyond its band
    beyond: dict[str, np.ndarray]

    def join(self, other: Probe) -> Probe:
        def cat(a: dict, b: dict) -> dict:
            return {k: np.concatenate([v, b[k]]) for k, v in a.items()}

        return Probe(
            np.vstack([self.points, other.points]),
            np.concatenate([self.probability, other.probability]),
            cat(self.per_measure, other.per_measure),
            cat(self.mean, other.mean),
            cat(self.std, other.std),
            np.concatenate([self.expected, other.expected]),
            cat(self.beyond, other.beyond),
        )

    def plausible(self, name: str | None = None, z: float = 2.0) -> np.ndarray:
        """Where the band (of ``name``, or of every measure) is not excluded: the mean
        lies within ``z`` posterior standard deviations of it."""
        names = [name] if name else list(self.beyond)
        mask = np.ones(len(self.points), bool)
        for n in names:
            mask &= self.beyond[n] <= z
        return mask


@dataclass
class InBand:
    """``probe(points)``: the in-band probabilities the surfaces give (module docstring)."""

    predictors: Mapping[str, Predictor]
    targets: Mapping[str, Target]
    weights: Mapping[str, float] = field(default_factory=dict)
    widths: Mapping[str, float] = field(default_factory=dict)  # half-widths; default: errors
    blocked: Callable[[np.ndarray], np.ndarray] | None = None

    def probe(self, points: np.ndarray) -> Probe:
        points = np.atleast_2d(points)
        total = np.ones(len(points))
        expected = np.zeros(len(points))
        per, means, stds, beyond = {}, {}, {}, {}
        for name, target in self.targets.items():
            mean, std = self.predictors[name](points)
            mean, std = np.asarray(mean, float), np.maximum(np.asarray(std, float), 1e-12)
            half = self.widths.get(name, target.error)
            p = norm.cdf((target.value + half - mean) / std) - norm.cdf(
                (target.value - half - mean) / std
            )
            per[name], means[name], stds[name] = p, mean, std
            beyond[name] = (np.abs(mean - target.value) - half) / std
            total = total * p
            w = self.weights.get(name, 1.0)
            expected += w * (((mean - target.value) ** 2 + std**2) / target.error**2)
        if self.blocked is not None:
            total = np.where(self.blocked(points), 0.0, total)
        if self.blocked is not None:
            closed = self.blocked(points)
            beyond = {n: np.where(closed, np.inf, b) for n, b in beyond.items()}
        return Probe(points, total, per, means, stds, expected, beyond)

    def __call__(self, points: np.ndarray) -> np.ndarray:
        return self.probe(points).probability


@dataclass
class Region:
    """Where every measure's noise-free mean is in its band with probability >= ``level``.

    ``extents``: per parameter (its own units) the smallest and largest value inside;
    empty when no point reaches the level. ``fraction``: the share of the box inside.
    """

    space: Space
    level: float
    extents: dict[str, tuple[float, float]]
    fraction: float
    best_probability: float
    inband: InBand | None = None

    @property
    def empty(self) -> bool:
        return not self.extents

    def probability(self, params: Mapping[str, float]) -> float:
        """The probability that ``params`` has every measure inside its band."""
        if self.inband is None:
            raise ValueError("this region was read from a file: it has no surfaces")
        return float(self.inband(self.space.to_unit([params]))[0])

    def contains(self, params: Mapping[str, float]) -> bool:
        return self.probability(params) >= self.level

    def spans(self) -> dict[str, float]:
        """Each extent as a share of its parameter's range."""
        out = {}
        for k, name in enumerate(self.space.names):
            if name in self.extents:
                low, high = self.extents[name]
                out[name] = (high - low) / self.space.span[k]
        return out

    def to_json(self) -> dict:
        return {
            "level": self.level,
            "extent": {k: list(v) for k, v in self.extents.items()},
            "fraction": self.fraction,
            "best_probability": self.best_probability,
        }


@dataclass
class Located:
    """The answer (unit point), its probe values, and the samples that found it."""

    answer: np.ndarray
    probability: float
    expected: float
    mean: dict[str, float]
    std: dict[str, float]
    samples: Probe
    base: int  # how many of the samples are the first Sobol cloud

    def inside(self, level: float) -> np.ndarray:
        return self.samples.probability >= level


def locate(inband: InBand, dim: int, *, level: float, samples: int = BASE_SAMPLES, seed: int = 0):
    """Sample the box, refine near the region's edge, and choose the answer: the most
    probable point, ties (within ``TIE``) broken by the least expected cumulative error."""
    rng = np.random.default_rng([seed, 7])
    cloud = qmc.Sobol(dim, scramble=True, seed=rng).random(samples)
    probe = inband.probe(cloud)
    probe = probe.join(inband.probe(_minimise_expected(inband, probe)))
    scale = 0.5 * samples ** (-1.0 / dim)
    for _ in range(ROUNDS):
        seeds = _seeds(probe, level)
        jitter = seeds[:, None, :] + scale * rng.standard_normal((len(seeds), JITTER, dim))
        probe = probe.join(inband.probe(np.clip(jitter.reshape(-1, dim), 0.0, 1.0)))
        scale /= 2.0
    best = probe.probability.max()
    ties = np.flatnonzero(probe.probability >= best - TIE)
    k = ties[np.argmin(probe.expected[ties])]
    return Located(
        probe.points[k],
        float(probe.probability[k]),
        float(probe.expected[k]),
        {n: float(v[k]) for n, v in probe.mean.items()},
        {n: float(v[k]) for n, v in probe.std.items()},
        probe,
        samples,
    )


def _minimise_expected(inband: InBand, probe: Probe, starts: int = 4) -> np.ndarray:
    """Local minima of the expected cumulative error from the cloud's best points: a
    smooth guide to a region too narrow for any sample to fall in."""
    dim = probe.points.shape[1]
    found = []
    for x0 in probe.points[np.argsort(probe.expected)[:starts]]:
        done = minimize(
            lambda x: float(inband.probe(x[None]).expected[0]),
            x0,
            method="L-BFGS-B",
            bounds=[(0.0, 1.0)] * dim,
            options={"maxiter": 60},
        )
        found.append(np.clip(done.x, 0.0, 1.0))
    return np.array(found)


def _seeds(probe: Probe, level: float) -> np.ndarray:
    """Points to jitter around: the region's extreme points in every direction and a
    sample of its edge; while no point reaches ``level``, the most probable and least
    erroneous points."""
    inside = np.flatnonzero(probe.probability >= level)
    picks = list(np.argsort(-probe.probability)[:4]) + list(np.argsort(probe.expected)[:4])
    if len(inside):
        pts = probe.points[inside]
        for k in range(pts.shape[1]):
            order = np.argsort(pts[:, k])
            picks += list(inside[order[:4]]) + list(inside[order[-4:]])
        # the edge: inside points whose probability is nearest the level
        near = inside[np.argsort(probe.probability[inside])[: SEEDS // 2]]
        picks += list(near)
    else:
        picks += list(np.argsort(-probe.probability)[4 : SEEDS // 2])
    return probe.points[np.unique(picks)[:SEEDS]]


def region_of(
    space: Space, located: Located, level: float, inband: InBand, inside: np.ndarray | None = None
) -> Region:
    """The region at ``level`` (or of the samples ``inside``, when given)."""
    if inside is None:
        inside = located.inside(level)
    base = inside[: located.base]
    if not inside.any():
        return Region(space, level, {}, 0.0, float(located.samples.probability.max()), inband)
    pts = located.samples.points[inside]
    lows, highs = pts.min(axis=0), pts.max(axis=0)
    extents = {
        n: (
            float(space.low[k] + lows[k] * space.span[k]),
            float(space.low[k] + highs[k] * space.span[k]),
        )
        for k, n in enumerate(space.names)
    }
    return Region(space, level, extents, float(base.mean()), float(located.probability), inband)
