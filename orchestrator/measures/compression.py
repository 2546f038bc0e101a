"""Bulk stiffness from a confined compression curve (chapter §1.4.4, Table 1.2).

Stress is the piston force over the cylinder cross-section, strain the piston travel over
the settled bed height. The constrained modulus of each branch is the slope of a straight
line fitted to stress against strain where the stress lies between ``fit_from`` and
``fit_to`` of the peak; the same stress window on both branches, so the two moduli are
comparable (the unloading one is higher for a packing that was rearranged on loading).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from orchestrator.errors import MeasureError

MIN_FIT_POINTS = 3


@dataclass(frozen=True)
class CompressionCurve:
    bulk_stiffness_loading_pa: float | None
    bulk_stiffness_unloading_pa: float | None
    max_strain: float
    max_stress_pa: float
    residual_strain: float | None
    bed_height_m: float

    def as_measures(self) -> dict[str, float | None]:
        return dict(self.__dict__)


def compression_curve(
    travel: np.ndarray,
    force: np.ndarray,
    phase: np.ndarray,
    *,
    area: float,
    bed_height: float,
    fit_from: float = 0.3,
    fit_to: float = 0.9,
) -> CompressionCurve:
    """Moduli, peak and residual strain of a loading (phase > 0) / unloading (< 0) curve."""
    travel, force, phase = (np.asarray(a, dtype=float) for a in (travel, force, phase))
    if not (travel.shape == force.shape == phase.shape):
        raise MeasureError("travel, force and phase must have the same length")
    if area <= 0 or bed_height <= 0:
        raise MeasureError(f"area and bed height must be positive, got {area:g}, {bed_height:g}")
    loading, unloading = phase > 0, phase < 0
    if loading.sum() < MIN_FIT_POINTS:
        raise MeasureError(f"the loading branch has {int(loading.sum())} samples, too few")
    strain = travel / bed_height
    stress = force / area
    peak = float(stress[loading].max())
    if peak <= 0:
        raise MeasureError("the piston never carried a load: it did not reach the bed")
    residual = None
    if unloading.any():
        below = np.nonzero(unloading & (stress <= 0.01 * peak))[0]
        residual = float(strain[below[0]]) if len(below) else float(strain[unloading][-1])
    return CompressionCurve(
        bulk_stiffness_loading_pa=_modulus(strain, stress, loading, peak, fit_from, fit_to),
        bulk_stiffness_unloading_pa=_modulus(strain, stress, unloading, peak, fit_from, fit_to),
        max_strain=float(strain[loading].max()),
        max_stress_pa=peak,
        residual_strain=residual,
        bed_height_m=bed_height,
    )


def _modulus(strain, stress, branch, peak, fit_from, fit_to) -> float | None:
    window = branch & (stress >= fit_from * peak) & (stress <= fit_to * peak)
    if window.sum() < MIN_FIT_POINTS or np.ptp(strain[window]) == 0:
        return None
    return float(np.polyfit(strain[window], stress[window], 1)[0])
