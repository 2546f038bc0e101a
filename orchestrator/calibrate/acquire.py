"""GSMC's acquisition: where the next runs teach the most, knowing noise and failures.

Noisy expected improvement on the cumulative error ``C = sum_i w_i ((y_i - t_i) / e_i)^2``
sampled from the posterior of each measure's noise-free mean (its scatter excluded), over
the least posterior-mean ``C`` of the sets run so far. The candidates include those sets:
where the scatter leaves the mean there uncertain, repeating one can be worth most, and
it is chosen then; where the runs are exact, the mean there is known and a repeat gains
nothing. A GP classifier of success multiplies the score, so failing regions are
avoided. When the improvement is flat (zero everywhere, as once the best point is known
well), the loop explores where it is least certain whether a point is in every band,
times the probability of success: never an arbitrary candidate.

While the verdict is ``ambiguous`` the region is a strip or a wide patch, and the best
point alone does not say where it ends: ``map_region`` of a batch's points are then
chosen by that same membership uncertainty (the region's undecided edge, as in
level-set estimation), the rest by the improvement. Without them the runs pile up at
the answer, and the region ends where the runs end rather than where the bands do.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from scipy.stats import norm, qmc

from orchestrator.calibrate.surrogate import Surface, believed
from orchestrator.workflow.targets import Target

CANDIDATES = 2048
SAMPLES = 256
#: Proposals closer than this (unit cube) to a run or to each other are not made, but
#: for an exact repeat of a set already run.
MIN_DISTANCE = 0.02
#: An improvement below this share of the best value counts as flat.
FLAT = 1e-9
#: Sets already run are repeat candidates only when some measure's fitted scatter is at
#: least this share of its band: with exact runs a repeat teaches nothing.
REPEAT_NOISE = 0.1


@dataclass
class Proposal:
    points: np.ndarray  # unit cube
    improvement: float  # the first proposal's expected improvement
    mode: str  # "ei", "lcb" or "explore"; "+map" when some points map the region
    repeats: int  # how many of the points repeat a set already run


def candidates(
    observed: np.ndarray,
    centre: np.ndarray,
    rng: np.random.Generator,
    dim: int,
    repeats: bool = True,
) -> np.ndarray:
    """A Sobol cloud, a local cloud around ``centre`` (the current answer), and, when
    ``repeats``, the sets already run."""
    cloud = qmc.Sobol(dim, scramble=True, seed=rng).random(CANDIDATES)
    local = np.clip(centre + rng.normal(0.0, 0.05, (CANDIDATES // 4, dim)), 0.0, 1.0)
    fresh = np.vstack([cloud, local])
    if len(observed):
        distance = np.min(np.linalg.norm(fresh[:, None] - observed[None], axis=2), axis=1)
        fresh = fresh[distance > MIN_DISTANCE]
    if not repeats or not len(observed):
        return fresh
    return np.vstack([fresh, np.unique(observed, axis=0)])


def posterior_samples(surfaces, targets, weights, points, rng) -> np.ndarray:
    """Samples of the noise-free cumulative error: shape (SAMPLES, len(points))."""
    total = np.zeros((SAMPLES, len(points)))
    for name, target in targets.items():
        mean, std = surfaces[name].predict_mean(points)
        draws = mean + std * rng.standard_normal((SAMPLES, len(points)))
        total += weights.get(name, 1.0) * ((draws - target.value) / target.error) ** 2
    return total


def uncertainty(surfaces, targets, points) -> np.ndarray:
    """How uncertain it is whether ``points`` are in every band: the standard deviation
    ``sqrt(P (1 - P))`` of that membership, plus a small share of ``tanh`` of the means'
    uncertainty in bands, ``sqrt(sum_i (u_i / e_i)^2)``, so that where membership is
    certain everywhere the least known points still come first. Both saturate: a point
    far off, whose surfaces are wildly uncertain, is worth no more than one that is
    merely unknown, and the success probability decides between them."""
    p = np.ones(len(points))
    total = np.zeros(len(points))
    for name, target in targets.items():
        mean, std = surfaces[name].predict_mean(points)
        std = np.maximum(std, 1e-12)
        p *= norm.cdf((target.value + target.error - mean) / std) - norm.cdf(
            (target.value - target.error - mean) / std
        )
        total += (std / target.error) ** 2
    return np.sqrt(p * (1.0 - p)) + 0.05 * np.tanh(np.sqrt(total))


def success_probability(x: np.ndarray, ok: np.ndarray, points: np.ndarray) -> np.ndarray:
    """A GP classifier's probability that a run at ``points`` completes. Its latent
    amplitude is fitted (without it the probabilities stay near 0.5, even deep inside a
    region where every run failed, and the classifier has hardly any effect)."""
    if ok.all() or not ok.any():
        return np.ones(len(points))
    from sklearn.gaussian_process import GaussianProcessClassifier
    from sklearn.gaussian_process.kernels import ConstantKernel, Matern

    kernel = ConstantKernel(4.0, (1e-2, 1e3)) * Matern(0.2, (0.02, 10.0), nu=2.5)
    classifier = GaussianProcessClassifier(kernel, random_state=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        classifier.fit(x, ok)
    return classifier.predict_proba(points)[:, list(classifier.classes_).index(True)]


def propose(
    surfaces: Mapping[str, Surface],
    targets: Mapping[str, Target],
    weights: Mapping[str, float],
    *,
    observed: np.ndarray,
    ok: np.ndarray,
    complete: np.ndarray,
    centre: np.ndarray,
    q: int,
    rng: np.random.Generator,
    acquisition: str = "ei",
    kappa: float = 2.0,
    map_region: int = 0,
) -> Proposal:
    """``q`` proposals by the kriging believer: each is added to the surfaces at its
    predicted mean before the next is chosen. ``observed``: every run's point (unit);
    ``ok``: which completed; ``complete``: the points with complete runs;
    ``map_region``: how many of the ``q`` (the last) map the region's edge."""
    dim = observed.shape[1]
    noisy = any(surfaces[n].noise_std >= REPEAT_NOISE * t.error for n, t in targets.items())
    points = candidates(observed, centre, rng, dim, repeats=noisy)
    success = success_probability(observed, ok, points)
    known = np.unique(observed, axis=0)
    best = _best_mean(surfaces, targets, weights, complete)
    chosen: list[np.ndarray] = []
    improvement, mode = 0.0, acquisition
    surfaces = dict(surfaces)
    for k in range(q):
        if chosen:
            far = np.min(np.linalg.norm(points[:, None] - np.array(chosen)[None], axis=2), axis=1)
            keep = far > MIN_DISTANCE
            points, success = points[keep], success[keep]
        if not len(points):
            break
        samples = posterior_samples(surfaces, targets, weights, points, rng)
        ei = np.maximum(best - samples, 0.0).mean(axis=0)
        if acquisition == "lcb":
            score = -(samples.mean(axis=0) - kappa * samples.std(axis=0))
            score = score - score.min()
        else:
            score = ei
        score = score * success
        if k == 0:
            improvement = float(ei.max())
            if score.max() <= FLAT * max(best, 1.0):
                mode = "explore"
        if mode == "explore" or k >= q - map_region:
            score = uncertainty(surfaces, targets, points) * success
        x = points[int(np.argmax(score))]
        chosen.append(x)
        surfaces = {
            name: believed(s, x[None], s.predict(x[None])[0]) for name, s in surfaces.items()
        }
    picked = np.array(chosen) if chosen else np.empty((0, dim))
    repeats = sum(1 for x in picked if np.any(np.all(np.isclose(known, x), axis=1)))
    if map_region and mode != "explore":
        mode += "+map"
    return Proposal(picked, improvement, mode, repeats)


def _best_mean(surfaces, targets, weights, complete: np.ndarray) -> float:
    """Least posterior-mean cumulative error over the sets run (noise-robust)."""
    total = np.zeros(len(complete))
    for name, target in targets.items():
        mean, _ = surfaces[name].predict_mean(complete)
        total += weights.get(name, 1.0) * ((mean - target.value) / target.error) ** 2
    return float(total.min()) if len(total) else np.inf
