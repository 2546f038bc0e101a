"""Direct shear: peak and residual shear stress per normal stress, and the yield locus.

Follows the translational (Jenike) shear test of chapter Table 1.2 and ASTM D3080: shear
stress against shear displacement at a held normal stress; the peak is the maximum of
the curve smoothed over a short displacement window (single contacts make it jagged),
the residual the mean over the last quarter of the travel, the dilatancy the rise of the
lid. A Mohr-Coulomb line ``tau = c + sigma tan(phi)`` fitted through the peaks of three
or more normal stresses gives the internal friction angle and the (apparent) cohesion.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from orchestrator.errors import MeasureError

#: Share of the travel at the start where the lid servo still settles on the new load.
START_FRACTION = 0.1
RESIDUAL_FRACTION = 0.25


@dataclass(frozen=True)
class ShearTest:
    peak_shear_stress_pa: float
    normal_stress_pa: float
    residual_shear_stress_pa: float
    dilatancy_m: float
    peak_displacement_m: float


@dataclass(frozen=True)
class YieldLocus:
    friction_angle_deg: float
    cohesion_pa: float


def shear_test(
    displacement: np.ndarray,
    shear_stress: np.ndarray,
    normal_stress: np.ndarray,
    lid_height: np.ndarray,
    *,
    smoothing: float,
) -> ShearTest:
    """Peak, residual and normal stress of one shear curve (see module)."""
    s, tau, sigma, lid = (
        np.asarray(a, dtype=float) for a in (displacement, shear_stress, normal_stress, lid_height)
    )
    if not (s.shape == tau.shape == sigma.shape == lid.shape) or len(s) < 4:
        raise MeasureError("a shear curve needs at least 4 samples of equal-length columns")
    travel = s[-1] - s[0]
    if travel <= 0:
        raise MeasureError("the shear displacement does not increase")
    window = min(max(1, round(smoothing / (travel / (len(s) - 1)))), len(s) // 2)
    smooth = np.convolve(tau, np.ones(window) / window, mode="valid")
    k = int(np.argmax(smooth)) + (window - 1) // 2
    loaded = s >= s[0] + START_FRACTION * travel
    residual = s >= s[-1] - RESIDUAL_FRACTION * travel
    return ShearTest(
        peak_shear_stress_pa=float(smooth.max()),
        normal_stress_pa=float(sigma[loaded].mean()),
        residual_shear_stress_pa=float(tau[residual].mean()),
        dilatancy_m=float(lid[-1] - lid[0]),
        peak_displacement_m=float(s[k] - s[0]),
    )


def yield_locus(normal_stress: Sequence[float], shear_stress: Sequence[float]) -> YieldLocus:
    """The least-squares Mohr-Coulomb line through (normal, shear) stress pairs."""
    sigma = np.asarray(normal_stress, dtype=float)
    tau = np.asarray(shear_stress, dtype=float)
    if len(sigma) < 2 or len(sigma) != len(tau):
        raise MeasureError("a yield locus needs at least two (normal, shear) stress pairs")
    if np.ptp(sigma) <= 0:
        raise MeasureError("the normal stresses of a yield locus must differ")
    slope, intercept = np.polyfit(sigma, tau, 1)
    return YieldLocus(
        friction_angle_deg=math.degrees(math.atan(slope)), cohesion_pa=float(intercept)
    )
