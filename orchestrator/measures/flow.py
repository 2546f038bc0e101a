"""Mass flow rate, discharge time and whether material flowed, from a mass time series.

Chapter Table 1.2 (discharge and draw-down tests): the mass flow rate is measured over
the steady part of the discharge, and a stopwatch "time until empty" is unreliable
because the last particles trickle. Both measures are therefore taken relative to the
mass that finally discharged:

- the steady rate is the slope of a straight-line fit of the discharged mass against
  time, over the samples between ``steady[0]`` and ``steady[1]`` of the final
  discharged mass (default 20 % to 80 %: past the start-up, before the tail);
- the discharge time is the time at which ``completion`` (default 95 %) of the final
  discharged mass has passed.

A blocked opening (an arch) is an outcome, not a failure: when the caller found the
opening blocked at rest (material left above it, see ``masses.opening_blocked``) or
less than ``min_flow_fraction`` of the initial mass passed, ``flowed`` is False, the
rate is 0 and the discharge time is NaN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from orchestrator.errors import MeasureError

MIN_SAMPLES = 3


@dataclass(frozen=True)
class Discharge:
    flowed: bool
    discharged_kg: float
    discharged_fraction: float
    mass_flow_rate_kg_s: float
    discharge_time_s: float
    steady_window_s: tuple[float, float]


def discharge(
    time: np.ndarray,
    discharged: np.ndarray,
    initial_mass: float,
    *,
    steady: tuple[float, float] = (0.2, 0.8),
    completion: float = 0.95,
    min_flow_fraction: float = 0.01,
    blocked: bool = False,
) -> Discharge:
    """Flow measures from the cumulative mass that has passed the opening.

    ``time`` (s) starts when the opening opens; ``discharged`` (kg) is the mass that
    has passed it by then; ``initial_mass`` (kg) is what the container held.
    """
    t = np.asarray(time, dtype=float)
    m = np.asarray(discharged, dtype=float)
    if t.shape != m.shape or t.ndim != 1:
        raise MeasureError(f"time and mass must be 1-d of equal length, got {t.shape}, {m.shape}")
    if len(t) < MIN_SAMPLES:
        raise MeasureError(f"a flow measure needs at least {MIN_SAMPLES} samples, got {len(t)}")
    if np.any(np.diff(t) <= 0):
        raise MeasureError("the time series must be strictly increasing in time")
    if not 0.0 <= steady[0] < steady[1] <= 1.0:
        raise MeasureError(f"steady must satisfy 0 <= low < high <= 1, got {steady}")
    if not 0.0 < completion <= 1.0:
        raise MeasureError(f"completion must be in (0, 1], got {completion}")
    if initial_mass <= 0:
        raise MeasureError(f"initial_mass must be positive, got {initial_mass:g}")

    final = float(m[-1])
    fraction = final / initial_mass
    if blocked or fraction < min_flow_fraction:
        return Discharge(False, final, fraction, 0.0, math.nan, (math.nan, math.nan))
    start = crossing_time(t, m, steady[0] * final)
    end = crossing_time(t, m, steady[1] * final)
    window = (m >= steady[0] * final) & (m <= steady[1] * final)
    if window.sum() >= MIN_SAMPLES and np.ptp(t[window]) > 0:
        rate = float(np.polyfit(t[window], m[window], 1)[0])
    else:
        rate = (steady[1] - steady[0]) * final / max(end - start, np.finfo(float).tiny)
    return Discharge(
        flowed=True,
        discharged_kg=final,
        discharged_fraction=fraction,
        mass_flow_rate_kg_s=rate,
        discharge_time_s=crossing_time(t, m, completion * final),
        steady_window_s=(start, end),
    )


def crossing_time(time: np.ndarray, mass: np.ndarray, level: float) -> float:
    """The first time the series reaches ``level``, interpolated between samples."""
    reached = np.nonzero(mass >= level)[0]
    if len(reached) == 0:
        return math.nan
    k = int(reached[0])
    if k == 0:
        return float(time[0])
    m0, m1 = mass[k - 1], mass[k]
    share = (level - m0) / (m1 - m0) if m1 > m0 else 1.0
    return float(time[k - 1] + share * (time[k] - time[k - 1]))
