"""Sliding onset on a slowly tilted plane (chapter §1.5.7, inclined wall test).

A body that slides without rolling starts to move when the tilt reaches the wall friction
angle ``atan(mu_w)``. Past it, the body accelerates by ``g sin(theta - theta_c) / cos
theta_c``, and at a constant tilt rate its displacement grows as ``(theta - theta_c)^3``:
``cbrt(displacement)`` is a straight line in the tilt that crosses zero at the onset.
Fitting that line between two displacement levels (above the sub-micron elastic creep of
the tangential spring, below a clear slide) gives the onset free of the lag that any
displacement threshold has; the threshold crossing is reported too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from orchestrator.errors import MeasureError

MIN_FIT_POINTS = 3


@dataclass(frozen=True)
class SlidingOnset:
    slid: bool
    onset_deg: float | None
    threshold_deg: float | None


def sliding_onset(
    tilt_deg: np.ndarray, displacement: np.ndarray, *, fit_from: float, fit_to: float
) -> SlidingOnset:
    """The tilt at which the displacement along the slope starts to grow (see module)."""
    tilt = np.asarray(tilt_deg, dtype=float)
    moved = np.asarray(displacement, dtype=float)
    if tilt.shape != moved.shape or tilt.ndim != 1:
        raise MeasureError("tilt and displacement must be 1-d arrays of the same length")
    if not 0 < fit_from < fit_to:
        raise MeasureError(f"need 0 < fit_from < fit_to, got {fit_from:g}, {fit_to:g}")
    above = np.nonzero(moved >= fit_from)[0]
    if len(above) == 0:
        return SlidingOnset(slid=False, onset_deg=None, threshold_deg=None)
    first = int(above[0])
    if first == 0:
        threshold = float(tilt[0])
    else:
        m0, m1 = moved[first - 1], moved[first]
        threshold = float(
            tilt[first - 1] + (tilt[first] - tilt[first - 1]) * (fit_from - m0) / (m1 - m0)
        )
    window = np.arange(first, len(moved))
    window = window[moved[window] <= fit_to]
    if len(window) < MIN_FIT_POINTS:
        return SlidingOnset(slid=True, onset_deg=threshold, threshold_deg=threshold)
    slope, intercept = np.polyfit(tilt[window], np.cbrt(moved[window]), 1)
    onset = -intercept / slope if slope > 0 else threshold
    return SlidingOnset(slid=True, onset_deg=float(min(onset, threshold)), threshold_deg=threshold)
