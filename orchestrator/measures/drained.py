"""Drained angle of repose of the crater left in a cylinder emptied through its base.

Implements the cone (hourglass) test of chapter Table 1.2: in the lab only the height of
the material against the transparent cylinder wall can be seen, so the angle follows
from the height at the wall and the height at the orifice edge, assuming a straight
slope between them. Here both heights are read on each of ``sectors`` azimuthal
sectors (§1.6.1: several cross sections, averaged):

- at the wall: the surface of the ring ``band`` wide inside ``wall_gap`` from the wall,
  the mean of the highest particle tops in azimuthal bins one diameter long (and of
  their distances from the axis). The layer in contact with the wall is left out: wall
  friction holds it up in columns one particle thick that stand well above the bulk
  slope (seen in the smoke runs: 26-30 mm at the wall against 13-18 mm one layer in),
  and the slope of the bulk is the measure;
- at the orifice: the surface of the ring ``band`` wide outside the orifice edge, the
  same way; where an azimuthal bin holds no particle the slope ends on the bare base,
  height 0 at the orifice edge.

The sector angle is ``atan((h_wall - h_orifice) / (r_wall - r_orifice))``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from orchestrator.errors import MeasureError
from orchestrator.io.frame import ParticleFrame


@dataclass(frozen=True)
class DrainedAngle:
    drained_aor_deg: float
    drained_aor_std_deg: float
    wall_height_m: float
    orifice_height_m: float
    sector_angles_deg: tuple[float, ...]


def drained_angle(
    frame: ParticleFrame,
    *,
    wall_radius: float,
    orifice_radius: float,
    base_z: float = 0.0,
    center: tuple[float, float] = (0.0, 0.0),
    sectors: int = 8,
    band: float | None = None,
    wall_gap: float | None = None,
) -> DrainedAngle:
    """Mean and spread over sectors of the straight-slope angle from wall to orifice.

    Only particles with centres above the base count. ``band`` and ``wall_gap`` default
    to one median particle diameter. A sector with no particle at the wall has no angle;
    when no sector has one the cylinder is empty, which is an error.
    """
    if not 0.0 < orifice_radius < wall_radius:
        raise MeasureError(
            f"need 0 < orifice_radius < wall_radius, got {orifice_radius:g}, {wall_radius:g}"
        )
    if sectors < 1:
        raise MeasureError(f"sectors must be >= 1, got {sectors}")
    above = frame.positions[:, 2] > base_z
    if not above.any():
        raise MeasureError("no particle is left above the base: the cylinder drained empty")
    positions, radii = frame.positions[above], frame.radii[above]
    diameter = 2.0 * float(np.median(radii))
    width = diameter if band is None else band
    gap = diameter if wall_gap is None else wall_gap
    offset = positions[:, :2] - np.asarray(center, dtype=float)
    rho = np.hypot(offset[:, 0], offset[:, 1])
    phi = np.arctan2(offset[:, 1], offset[:, 0]) + math.pi
    top = positions[:, 2] + radii - base_z
    wall = band_surface(rho, phi, top, wall_radius - gap - width, wall_radius - gap, diameter)
    edge = band_surface(rho, phi, top, orifice_radius, orifice_radius + width, diameter)
    bare = np.isnan(edge[2])
    edge[1][bare], edge[2][bare] = orifice_radius, 0.0
    angles, wall_heights, orifice_heights = [], [], []
    for k in range(sectors):
        in_wall = _in_sector(wall[0], k, sectors) & np.isfinite(wall[2])
        if not in_wall.any():
            continue
        in_edge = _in_sector(edge[0], k, sectors)
        if not in_edge.any():  # more sectors than orifice bins: the whole orifice ring
            in_edge = np.ones(len(edge[0]), dtype=bool)
        h_wall, r_wall = wall[2][in_wall].mean(), wall[1][in_wall].mean()
        h_edge, r_edge = edge[2][in_edge].mean(), edge[1][in_edge].mean()
        run = max(r_wall - r_edge, width / 2)
        angles.append(math.degrees(math.atan2(h_wall - h_edge, run)))
        wall_heights.append(h_wall)
        orifice_heights.append(h_edge)
    if not angles:
        raise MeasureError("no particle rests against the cylinder wall: no slope to measure")
    values = np.asarray(angles)
    return DrainedAngle(
        drained_aor_deg=float(values.mean()),
        drained_aor_std_deg=float(values.std(ddof=1)) if len(values) > 1 else 0.0,
        wall_height_m=float(np.mean(wall_heights)),
        orifice_height_m=float(np.mean(orifice_heights)),
        sector_angles_deg=tuple(float(a) for a in values),
    )


def band_surface(
    rho: np.ndarray, phi: np.ndarray, top: np.ndarray, low: float, high: float, arc: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The surface of the ring ``low <= rho < high``: in azimuthal bins about ``arc``
    long at the ring's middle, the highest particle top and its distance from the axis.

    Returns (bin centre angle in [0, 2 pi), rho, height); empty bins hold NaN.
    """
    middle = 0.5 * (low + high)
    bins = max(1, int(2.0 * math.pi * middle / arc))
    width = 2.0 * math.pi / bins
    centre = (np.arange(bins) + 0.5) * width
    r_top, h_top = np.full(bins, np.nan), np.full(bins, np.nan)
    inside = (rho >= low) & (rho < high)
    index = np.clip((phi[inside] / width).astype(int), 0, bins - 1)
    for b in np.unique(index):
        chosen = np.nonzero(inside)[0][index == b]
        best = chosen[np.argmax(top[chosen])]
        r_top[b], h_top[b] = rho[best], top[best]
    return centre, r_top, h_top


def _in_sector(angle: np.ndarray, k: int, sectors: int) -> np.ndarray:
    size = 2.0 * math.pi / sectors
    return (angle >= k * size) & (angle < (k + 1) * size)
