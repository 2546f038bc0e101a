"""Designs: the parameter sets a sweep runs (full factorial, Latin hypercube, Sobol).

Pure functions from parameter bounds to lists of ``{parameter: value}``; they know
nothing about decks, engines or the ledger. Values are rounded to 12 significant
digits (a level prints as 0.3, not 0.30000000000000004) unless that would merge levels.
"""

from __future__ import annotations

import itertools
import logging
import math
import warnings
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from orchestrator.seeds import rng

if TYPE_CHECKING:
    from orchestrator.inputs.parameters import Range
    from orchestrator.workflow.configs import DesignConfig

log = logging.getLogger(__name__)

Bounds = Mapping[str, tuple[float, float]]
ParameterSet = dict[str, float]


def _clean(value: float, low: float | None = None, high: float | None = None) -> float:
    value = float(f"{float(value):.12g}")
    if low is not None and high is not None:
        value = min(max(value, low), high)
    return value


def levels_of(bounds: tuple[float, float], count: int) -> list[float]:
    """``count`` evenly spaced values from low to high inclusive; one level is the middle."""
    low, high = bounds
    exact = [(low + high) / 2.0] if count == 1 else list(np.linspace(low, high, count))
    rounded = [_clean(v, low, high) for v in exact]
    if len(set(rounded)) == len(rounded):
        return rounded
    return [min(max(float(v), low), high) for v in exact]  # a range too narrow to round


def full_factorial(
    levels: Mapping[str, int | Sequence[float]], bounds: Bounds
) -> list[ParameterSet]:
    """Every combination of the levels; an int is a number of levels across the bounds.

    The first parameter varies slowest, so the sets come out in a readable order.
    """
    names = list(levels)
    axes = []
    for name in names:
        spec = levels[name]
        if isinstance(spec, int):
            axes.append(levels_of(bounds[name], spec))
        else:
            axes.append([_clean(v) for v in spec])
    return [dict(zip(names, combo, strict=True)) for combo in itertools.product(*axes)]


def latin_hypercube(bounds: Bounds, n: int, seed: int) -> list[ParameterSet]:
    """``n`` points of a Latin hypercube over the bounds (scipy.stats.qmc)."""
    from scipy.stats import qmc

    sampler = qmc.LatinHypercube(d=len(bounds), rng=rng(seed))
    return _scaled(sampler.random(n), bounds)


def sobol(bounds: Bounds, n: int, seed: int) -> list[ParameterSet]:
    """The first ``n`` points of a scrambled Sobol sequence over the bounds.

    Sobol points are balanced only for powers of two; other ``n`` are allowed and logged.
    """
    from scipy.stats import qmc

    sampler = qmc.Sobol(d=len(bounds), scramble=True, rng=rng(seed))
    if n & (n - 1) == 0:
        unit = sampler.random_base2(int(math.log2(n)))
    else:
        log.info("sobol: n=%d is not a power of two; the points are not balanced", n)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            unit = sampler.random(n)
    return _scaled(unit, bounds)


def _scaled(unit: np.ndarray, bounds: Bounds) -> list[ParameterSet]:
    names = list(bounds)
    lows = np.array([bounds[k][0] for k in names])
    highs = np.array([bounds[k][1] for k in names])
    points = lows + unit * (highs - lows)
    return [{k: _clean(v, *bounds[k]) for k, v in zip(names, row, strict=True)} for row in points]


def parameter_sets(design: DesignConfig | None, ranges: Mapping[str, Range]) -> list[ParameterSet]:
    """The parameter sets of a workflow's design; no design is the one workflow point."""
    if design is None:
        return [{}]
    bounds = {name: (r.low, r.high) for name, r in ranges.items()}
    if design.kind == "full_factorial":
        return full_factorial(design.levels or {}, bounds)
    names = design.parameters or list(ranges)
    chosen = {name: bounds[name] for name in names}
    sample = latin_hypercube if design.kind == "lhs" else sobol
    return sample(chosen, design.n or 0, design.seed)


def repeat_seeds(base: int, repeats: int) -> list[int]:
    """The engine seeds of ``repeats`` repetitions: ``base``, ``base + 1``, ..."""
    return [base + k for k in range(repeats)]
