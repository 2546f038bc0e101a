"""What to tell the user when a calibration is not ``unique``: parallel isolines, too
few measures, bands that do not meet, and runs that scatter more than the bands."""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping

import numpy as np

from orchestrator.calibrate.region import Predictor, Probe
from orchestrator.workflow.targets import Target

#: Isolines closer than this (degrees between the gradients) are "nearly parallel".
PARALLEL_DEG = 20.0
#: The two-sided normal quantile of the repeats estimate (95 %).
Z = 1.96
#: More repeats per set than this are not worth it: a larger deck scatters less.
MAX_REPEATS = 16


def repeats_needed(scatter: float, error: float, z: float = Z) -> int:
    """Repeats per set whose mean is known to within the band at 95 %:
    ``n >= (z sigma / e)^2`` (sigma the seed scatter, e the band's half-width)."""
    if error <= 0:
        return 1
    return max(1, math.ceil((z * scatter / error) ** 2))


def scatter_advice(targets: Mapping[str, Target], scatter: Mapping[str, float]) -> str:
    """Said whenever a measure's seed scatter exceeds its band's half-width."""
    parts = []
    for name, target in targets.items():
        sigma = scatter.get(name, 0.0)
        if sigma <= target.error:
            continue
        n = repeats_needed(sigma, target.error)
        remedy = (
            f"about {n} repeats per set (calibration.repeats: n >= (1.96 sigma / e)^2) "
            "would resolve it"
        )
        if n > MAX_REPEATS:
            remedy = (
                f"{n} repeats per set would be needed (n >= (1.96 sigma / e)^2): use a "
                "larger or more faithful deck (calibration grade: scatter at most half "
                "the band) instead"
            )
        parts.append(
            f"{name} scatters by +-{sigma:.3g} between seeds, more than its band "
            f"+-{target.error:g}: {remedy}"
        )
    return "; ".join(parts)


def gradient(predictor: Predictor, x: np.ndarray, h: float = 1e-3) -> np.ndarray:
    grad = np.zeros(len(x))
    for k in range(len(x)):
        up, down = x.copy(), x.copy()
        up[k] = min(x[k] + h, 1.0)
        down[k] = max(x[k] - h, 0.0)
        grad[k] = (predictor(up[None])[0][0] - predictor(down[None])[0][0]) / (up[k] - down[k])
    return grad


def parallel_isolines(space, predictors, targets, x) -> list[tuple[str, str, float]]:
    """Pairs of measures whose isolines meet at a shallow angle at ``x`` (unit cube)."""
    if space.dim < 2:
        return []
    grads = {}
    for name, target in targets.items():
        g = gradient(predictors[name], x) / target.error
        if np.linalg.norm(g) > 0:
            grads[name] = g / np.linalg.norm(g)
    pairs = []
    for a, b in itertools.combinations(grads, 2):
        angle = math.degrees(math.acos(min(1.0, abs(float(grads[a] @ grads[b])))))
        if angle < PARALLEL_DEG:
            pairs.append((a, b, round(angle, 1)))
    return pairs


def ambiguous_advice(space, targets, wide, parallel) -> str:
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


def uncertain_advice(best: float, level: float) -> str:
    return (
        f"no point is in every band with probability >= {level:g} (the best reaches "
        f"{best:.2f}): the surfaces are too uncertain to place the region, whose extents "
        "here are those of the points not excluded; add runs or repeats"
    )


def no_overlap_advice(conflicts, unreachable, probe: Probe, targets, open_points, noise) -> str:
    parts = []
    for name in unreachable:
        values = probe.mean[name][open_points]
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
        parts.append(
            "every two bands meet, but no parameter set lies in all of "
            f"{', '.join(targets)} at once; the least cumulative error is given as a compromise"
        )
    return "; ".join(parts)
