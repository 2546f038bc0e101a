"""Direct shear: peak and residual stress state per normal stress, and the yield locus.

Follows the translational (Jenike) shear test of chapter Table 1.2 and ASTM D3080: shear
stress against shear displacement at a held normal load. Both stresses are read at the
shear plane, and the normal stress there is not constant: with the upper half fixed, the
upper walls' friction adds to the lid load as the sample is sheared (measured: 1.5-2.5x
the lid stress by the end of a 15 % travel). So a peak is a *stress state*, the shear
and normal stress at the same displacement, taken where the mobilised friction
``tau / sigma`` (both smoothed over a short displacement window: single contacts make the
curves jagged) is largest; the residual state is the mean of both over the last third of
the travel; the dilatancy is the rise of the lid. A Mohr-Coulomb line
``tau = c + sigma tan(phi)`` through the states of three or more normal stresses gives the
internal friction angle and the (apparent) cohesion; for a material without cohesion the
line is fitted through the origin (see ``yield_locus``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from orchestrator.errors import MeasureError

#: Share of the travel at the start where the lid servo still settles on the new load.
START_FRACTION = 0.1
#: Share of the travel at the end over which the residual state is averaged.
RESIDUAL_FRACTION = 1.0 / 3.0


@dataclass(frozen=True)
class ShearTest:
    peak_shear_stress_pa: float
    #: the normal stress at the peak (the same displacement)
    normal_stress_pa: float
    residual_shear_stress_pa: float
    residual_normal_stress_pa: float
    dilatancy_m: float
    peak_displacement_m: float


@dataclass(frozen=True)
class YieldLocus:
    friction_angle_deg: float
    cohesion_pa: float


def _moving_mean(values: np.ndarray, window: int) -> np.ndarray:
    return np.convolve(values, np.ones(window) / window, mode="valid")


def shear_test(
    displacement: np.ndarray,
    shear_stress: np.ndarray,
    normal_stress: np.ndarray,
    lid_height: np.ndarray,
    *,
    smoothing: float,
) -> ShearTest:
    """Peak and residual stress states of one shear curve (see module); ``smoothing`` is
    the window of the moving mean, in metres of displacement."""
    s, tau, sigma, lid = (
        np.asarray(a, dtype=float) for a in (displacement, shear_stress, normal_stress, lid_height)
    )
    if not (s.shape == tau.shape == sigma.shape == lid.shape) or len(s) < 4:
        raise MeasureError("a shear curve needs at least 4 samples of equal-length columns")
    travel = s[-1] - s[0]
    if travel <= 0:
        raise MeasureError("the shear displacement does not increase")
    window = min(max(1, round(smoothing / (travel / (len(s) - 1)))), len(s) // 2)
    s_smooth, tau_smooth, sigma_smooth = (_moving_mean(a, window) for a in (s, tau, sigma))
    loaded = s_smooth >= s[0] + START_FRACTION * travel
    if not loaded.any():
        raise MeasureError(
            f"the smoothing window ({window} samples) is longer than the loaded travel "
            f"({1 - START_FRACTION:.0%} of {travel:g} m)"
        )
    if (sigma_smooth[loaded] <= 0).any():
        raise MeasureError(
            f"the normal stress at the shear plane falls to {sigma_smooth[loaded].min():g} Pa "
            "during the shear; it must stay positive (did the lid lose the sample?)"
        )
    mobilised = np.where(loaded, tau_smooth / np.where(loaded, sigma_smooth, 1.0), -np.inf)
    k = int(np.argmax(mobilised))
    residual = s >= s[-1] - RESIDUAL_FRACTION * travel
    return ShearTest(
        peak_shear_stress_pa=float(tau_smooth[k]),
        normal_stress_pa=float(sigma_smooth[k]),
        residual_shear_stress_pa=float(tau[residual].mean()),
        residual_normal_stress_pa=float(sigma[residual].mean()),
        dilatancy_m=float(lid[-1] - lid[0]),
        peak_displacement_m=float(s_smooth[k] - s[0]),
    )


def yield_locus(
    normal_stress: Sequence[float], shear_stress: Sequence[float], *, through_origin: bool = False
) -> YieldLocus:
    """The least-squares Mohr-Coulomb line through (normal, shear) stress pairs.

    ``through_origin``: the line of a cohesionless material, ``tau = sigma tan(phi)``
    (cohesion 0). Three cells of a few hundred particles scatter by a few per cent each;
    a free intercept turns that into 3-7 deg of seed scatter in the slope, the line
    through the origin into 1-2.5 deg (bench/README.md, "Grades of every experiment").
    """
    sigma = np.asarray(normal_stress, dtype=float)
    tau = np.asarray(shear_stress, dtype=float)
    least = 1 if through_origin else 2
    if len(sigma) < least or len(sigma) != len(tau):
        raise MeasureError(
            f"a yield locus needs at least {'one' if through_origin else 'two'} "
            "(normal, shear) stress pairs"
        )
    if through_origin:
        if (sigma <= 0).any():
            raise MeasureError(
                f"the normal stresses of a yield locus through the origin must be positive, "
                f"got {sigma.min():g} Pa"
            )
        slope, intercept = float(sigma @ tau / (sigma @ sigma)), 0.0
    else:
        if np.ptp(sigma) <= 0:
            raise MeasureError("the normal stresses of a yield locus must differ")
        slope, intercept = np.polyfit(sigma, tau, 1)
    return YieldLocus(
        friction_angle_deg=math.degrees(math.atan(slope)), cohesion_pa=float(intercept)
    )
