"""Angle of repose of a conical heap from particle positions.

Implements the rule of chapter §1.6.1: measure the angle on the part of the slope that
is straight, on several cross sections, and average. The heap surface in each of
``sectors`` azimuthal sectors is the highest particle of every radial bin; a straight
line is fitted to the outer slope from the crest down to the toe, leaving out the top
``crest_fraction`` and the bottom ``toe_fraction`` of the heap height (the rounded crest
and the spread toe are not the angle).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from orchestrator.errors import MeasureError
from orchestrator.io.frame import ParticleFrame

MIN_PARTICLES = 30


@dataclass(frozen=True)
class AngleOfRepose:
    aor_deg: float
    aor_std_deg: float
    heap_height_m: float
    heap_radius_m: float
    heap_formed: bool
    sector_angles_deg: tuple[float, ...]

    def as_measures(self) -> dict[str, float | bool]:
        return {
            "aor_deg": self.aor_deg,
            "aor_std_deg": self.aor_std_deg,
            "heap_height_m": self.heap_height_m,
            "heap_radius_m": self.heap_radius_m,
            "heap_formed": self.heap_formed,
        }


def angle_of_repose(
    frame: ParticleFrame,
    *,
    sectors: int = 8,
    bin_width: float | None = None,
    crest_fraction: float = 0.2,
    toe_fraction: float = 0.2,
    min_heap_height_diameters: float = 3.0,
) -> AngleOfRepose:
    """The mean and spread over sectors of the straight-slope angle of a heap.

    ``bin_width`` defaults to one median particle diameter. A pile lower than
    ``min_heap_height_diameters`` particle diameters is no heap (spheres that rolled into
    a layer): it is reported with ``heap_formed=False`` and the small angle of its
    whole outer profile. Fewer than 30 particles is an error.
    """
    n = len(frame)
    if n < MIN_PARTICLES:
        raise MeasureError(
            f"angle of repose needs at least {MIN_PARTICLES} particles, the frame has {n}"
        )
    if sectors < 1:
        raise MeasureError(f"sectors must be >= 1, got {sectors}")
    if not (
        0 <= crest_fraction < 1 and 0 <= toe_fraction < 1 and crest_fraction + toe_fraction < 1
    ):
        raise MeasureError(
            "crest_fraction and toe_fraction must be in [0, 1) with a sum below 1, "
            f"got {crest_fraction}, {toe_fraction}"
        )
    diameter = 2.0 * float(np.median(frame.radii))
    width = diameter if bin_width is None else bin_width
    top = frame.positions[:, 2] + frame.radii
    height = top - float(np.min(frame.positions[:, 2] - frame.radii))
    heap_height = float(height.max())

    crest = height >= 0.5 * heap_height
    center = frame.positions[crest, :2].mean(axis=0)
    offset = frame.positions[:, :2] - center
    rho = np.hypot(offset[:, 0], offset[:, 1])
    sector = (
        np.floor((np.arctan2(offset[:, 1], offset[:, 0]) + math.pi) / (2 * math.pi) * sectors)
        .astype(int)
        .clip(0, sectors - 1)
    )

    formed = heap_height >= min_heap_height_diameters * diameter
    upper = (1.0 - crest_fraction) * heap_height
    lower = toe_fraction * heap_height
    angles, radii = [], []
    for k in range(sectors):
        r_k, h_k = _surface_profile(rho[sector == k], height[sector == k], width)
        if len(r_k) < 2:
            continue
        slope_r, slope_h = _outer_slope(r_k, h_k, lower if formed else -np.inf)
        if formed:
            keep = (slope_h <= upper) & (slope_h >= lower)
            slope_r, slope_h = slope_r[keep], slope_h[keep]
        if len(slope_r) >= 2 and np.ptp(slope_r) > 0:
            gradient = np.polyfit(slope_r, slope_h, 1)[0]
            angles.append(math.degrees(math.atan(max(-gradient, 0.0))))
        layered = r_k[h_k >= 1.5 * diameter]
        radii.append(float(layered.max()) + width / 2 if len(layered) else 0.0)

    if not angles:
        raise MeasureError(
            f"no sector of the {n}-particle frame has a slope to fit; "
            "the particles do not form a pile that can be measured"
        )
    values = np.asarray(angles)
    return AngleOfRepose(
        aor_deg=float(values.mean()),
        aor_std_deg=float(values.std(ddof=1)) if len(values) > 1 else 0.0,
        heap_height_m=heap_height,
        heap_radius_m=float(np.mean(radii)),
        heap_formed=bool(formed),
        sector_angles_deg=tuple(float(a) for a in values),
    )


def _surface_profile(rho: np.ndarray, height: np.ndarray, width: float):
    """The highest particle of every radial bin, sorted outward: (radius, height)."""
    if len(rho) == 0:
        return np.empty(0), np.empty(0)
    bins = np.floor(rho / width).astype(int)
    order = np.lexsort((-height, bins))
    first = np.ones(len(order), dtype=bool)
    first[1:] = bins[order][1:] != bins[order][:-1]
    chosen = order[first]
    return rho[chosen], height[chosen]


def _outer_slope(r: np.ndarray, h: np.ndarray, toe_level: float):
    """The profile from its highest point outward, up to the first point below the toe."""
    start = int(np.argmax(h))
    end = len(r)
    below = np.nonzero(h[start:] < toe_level)[0]
    if len(below):
        end = start + int(below[0])
    return r[start:end], h[start:end]
