"""Angles of plane free surfaces in box rigs: shear angles and ridge heaps.

Chapter §1.6.1 and Table 1.2: an angle is measured on the part of the slope that is
straight, on several cross sections, and averaged. In a box rig the free surface
varies along x and is uniform along the depth y, so the cross sections are slices
across y. In each slice the surface profile is the highest particle of every x-bin (the
profile of ``orchestrator.measures.aor``). Walking along the profile from the toe of a
face towards its crest, the face is the run of points after the last one below
``toe_fraction`` of the face height and before the first one above ``1 - crest_fraction``
of it: the spread toe, the rounded crest and the flat fill surface that a failure
plane runs into are left out. A straight line fitted to that run gives the angle,
``atan(|slope|)``.

- ``face_angle``: one face per slice, e.g. the failure surface left in a shear box or
  beside the opening of a draw-down test's upper box;
- ``ridge_angle``: a heap with a crest and two flanks per slice, e.g. the heap poured
  into a draw-down test's lower box.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from orchestrator.errors import MeasureError
from orchestrator.io.frame import ParticleFrame

# One surface-profile algorithm for conical and ridge heaps alike.
from orchestrator.measures.aor import _surface_profile as surface_profile

MIN_POINTS = 3


@dataclass(frozen=True)
class SlopeAngle:
    """Mean and spread of the angles of every face in every slice (deg)."""

    angle_deg: float
    std_deg: float
    face_angles_deg: tuple[float, ...]
    height_m: float


def straight_part_angle(
    u: np.ndarray, height: np.ndarray, crest_fraction: float, toe_fraction: float
) -> float | None:
    """The angle (deg) of a face's straight part; ``u`` runs from the toe to the crest.

    None when the straight part has fewer than three points.
    """
    if len(height) < MIN_POINTS:
        return None
    face_height = float(height.max())
    crest = int(np.argmax(height >= (1.0 - crest_fraction) * face_height))
    below_toe = np.nonzero(height[:crest] < toe_fraction * face_height)[0]
    start = int(below_toe[-1]) + 1 if len(below_toe) else 0
    u_face, h_face = u[start:crest], height[start:crest]
    if len(u_face) < MIN_POINTS or np.ptp(u_face) <= 0:
        return None
    gradient = np.polyfit(u_face, h_face, 1)[0]
    return math.degrees(math.atan(abs(gradient)))


def face_angle(
    frame: ParticleFrame,
    faces: list[tuple[float, float]],
    y_range: tuple[float, float],
    base_z: float,
    *,
    ceiling_z: float = math.inf,
    slices: int = 3,
    bin_width: float | None = None,
    crest_fraction: float = 0.15,
    toe_fraction: float = 0.15,
) -> SlopeAngle:
    """The angle of free surfaces, each rising from ``toe_x`` towards ``back_x``.

    ``faces`` lists ``(toe_x, back_x)`` pairs (both sides of a draw-down slot, say); the
    angle is averaged over every face in every y slice that has a straight part. Only
    particles between a face's x values with centres between ``base_z`` and
    ``ceiling_z`` count; heights are measured from ``base_z``.
    """
    angles, height = [], 0.0
    for toe_x, back_x in faces:

        def toe_first(u, h, reverse=toe_x > back_x):
            return [(u[::-1], h[::-1])] if reverse else [(u, h)]

        x_range = (min(toe_x, back_x), max(toe_x, back_x))
        bounds = (x_range, y_range, (base_z, ceiling_z))
        found, top = _face_angles(
            frame, bounds, slices, bin_width, (crest_fraction, toe_fraction), toe_first
        )
        angles += found
        height = max(height, top)
    return _summary(angles, height, faces)


def ridge_angle(
    frame: ParticleFrame,
    x_range: tuple[float, float],
    y_range: tuple[float, float],
    base_z: float,
    *,
    ceiling_z: float = math.inf,
    slices: int = 3,
    bin_width: float | None = None,
    crest_fraction: float = 0.2,
    toe_fraction: float = 0.2,
) -> SlopeAngle:
    """The angle of both flanks of a ridge heap over ``x_range``, averaged over y slices.

    Only particles with centres between ``base_z`` and ``ceiling_z`` count; heights are
    measured from ``base_z``.
    """

    def flanks(u, h):
        crest = int(np.argmax(h))
        return [(u[: crest + 1], h[: crest + 1]), (u[crest:][::-1], h[crest:][::-1])]

    bounds = (x_range, y_range, (base_z, ceiling_z))
    fractions = (crest_fraction, toe_fraction)
    angles, height = _face_angles(frame, bounds, slices, bin_width, fractions, flanks)
    return _summary(angles, height, [x_range])


def _face_angles(frame, bounds, slices, bin_width, fractions, split) -> tuple[list[float], float]:
    """The angles of the faces ``split`` finds in each slice's profile, and the top height."""
    (x_lo, x_hi), (y_lo, y_hi), (base_z, ceiling_z) = bounds
    crest, toe = fractions
    if slices < 1:
        raise MeasureError(f"slices must be >= 1, got {slices}")
    if not (0 <= crest < 1 and 0 <= toe < 1 and crest + toe < 1):
        raise MeasureError(
            "crest_fraction and toe_fraction must be in [0, 1) with a sum below 1, "
            f"got {crest}, {toe}"
        )
    if len(frame) == 0:
        raise MeasureError("a slope needs particles, the frame is empty")
    x, y, z = frame.positions.T
    width = 2.0 * float(np.median(frame.radii)) if bin_width is None else bin_width
    top = z + frame.radii - base_z
    inside = (x >= x_lo) & (x <= x_hi) & (z >= base_z) & (z <= ceiling_z)
    edges = np.linspace(y_lo, y_hi, slices + 1)
    angles = []
    for k in range(slices):
        in_slice = inside & (y >= edges[k]) & (y <= edges[k + 1])
        u, h = surface_profile(x[in_slice] - x_lo, top[in_slice], width)
        if len(u) == 0:
            continue
        for u_face, h_face in split(u + x_lo, h):
            angle = straight_part_angle(u_face, h_face, crest, toe)
            if angle is not None:
                angles.append(angle)
    return angles, float(top[inside].max()) if inside.any() else 0.0


def _summary(angles: list[float], height: float, x_ranges) -> SlopeAngle:
    if not angles:
        where = ", ".join(f"x = {min(a, b):.4g} to {max(a, b):.4g} m" for a, b in x_ranges)
        raise MeasureError(
            f"no slope to fit over {where}: the particles there form no straight face"
        )
    values = np.asarray(angles, dtype=float)
    return SlopeAngle(
        angle_deg=float(values.mean()),
        std_deg=float(values.std(ddof=1)) if len(values) > 1 else 0.0,
        face_angles_deg=tuple(float(a) for a in values),
        height_m=height,
    )
