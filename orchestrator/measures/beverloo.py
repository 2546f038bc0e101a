"""Fit of the Beverloo law to discharge rates measured at several orifice sizes.

Beverloo, Leniger and van de Velde (1961): the mass flow rate out of a flat-bottomed bin
through a circular orifice of diameter ``D0`` does not depend on the fill height and is

    W = C rho_b sqrt(g) (D0 - k d)^(5/2)

with the bulk density ``rho_b``, the particle diameter ``d``, a discharge coefficient
``C`` (0.55-0.65 for spheres) and ``k`` (1-3) for the empty annulus at the orifice rim.
``W^(2/5)`` is linear in ``D0``; that line gives the start of a least-squares fit of
``C`` and ``k`` on ``W`` itself. Left free, the exponent is expected near 2.5; it is
fitted together with its own ``k`` and needs four or more orifices (NaN below that).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import curve_fit

from orchestrator.errors import MeasureError

GRAVITY = 9.81
EXPONENT = 2.5


@dataclass(frozen=True)
class BeverlooFit:
    discharge_coefficient: float  # C
    annulus_k: float  # k
    residuals_kg_s: tuple[float, ...]  # measured - fitted, per orifice
    free_exponent: float  # n of W = A (D0 - k' d)^n
    free_exponent_std: float
    free_annulus_k: float  # k'


def beverloo_rate(orifice, coefficient, k, bulk_density, diameter, exponent=EXPONENT):
    """``C rho_b sqrt(g) (D0 - k d)^n`` in kg/s (0 where the orifice is below ``k d``)."""
    gap = np.clip(np.asarray(orifice, dtype=float) - k * diameter, 0.0, None)
    return coefficient * bulk_density * math.sqrt(GRAVITY) * gap**exponent


def fit_beverloo(
    orifice: np.ndarray, rate: np.ndarray, bulk_density: float, diameter: float
) -> BeverlooFit:
    """``C`` and ``k`` at the exponent 5/2, and the exponent when it is left free."""
    d0 = np.asarray(orifice, dtype=float)
    w = np.asarray(rate, dtype=float)
    if d0.shape != w.shape or len(d0) < 3:
        raise MeasureError(f"the Beverloo fit needs 3 or more (orifice, rate) pairs, got {len(d0)}")
    if np.any(w <= 0):
        raise MeasureError("the Beverloo fit needs positive rates; leave arched orifices out")
    scale = bulk_density * math.sqrt(GRAVITY)
    slope, intercept = np.polyfit(d0, (w / scale) ** (1 / EXPONENT), 1)
    start = (slope**EXPONENT, -intercept / (slope * diameter))

    def model(x, coefficient, k):
        return beverloo_rate(x, coefficient, k, bulk_density, diameter)

    (coefficient, k), _ = curve_fit(model, d0, w, p0=start, maxfev=20000)

    def free(x, coefficient, k, exponent):
        return beverloo_rate(x, coefficient, k, bulk_density, diameter, exponent)

    k_free = exponent = spread = math.nan
    if len(d0) >= 4:
        (_, k_free, exponent), cov = curve_fit(
            free, d0, w, p0=(coefficient, k, EXPONENT), maxfev=20000
        )
        spread = math.sqrt(cov[2, 2]) if np.all(np.isfinite(cov)) else math.nan
    return BeverlooFit(
        discharge_coefficient=float(coefficient),
        annulus_k=float(k),
        residuals_kg_s=tuple(float(r) for r in w - model(d0, coefficient, k)),
        free_exponent=float(exponent),
        free_exponent_std=spread,
        free_annulus_k=float(k_free),
    )
