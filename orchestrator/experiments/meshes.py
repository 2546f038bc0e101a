"""Triangle meshes of the test rigs, written as ASCII STL (LIGGGHTS reads ASCII only)."""

from __future__ import annotations

import io

import numpy as np
import stl
from stl import mesh as stl_mesh


def open_cylinder(radius: float, height: float, segments: int = 64) -> np.ndarray:
    """Triangles (n, 3, 3) of an open tube on the z axis from z = 0 to ``height``."""
    return frustum(radius, radius, 0.0, height, segments)


def frustum(
    radius_bottom: float,
    radius_top: float,
    z_bottom: float,
    z_top: float,
    segments: int = 64,
) -> np.ndarray:
    """The open side surface of a cone frustum on the z axis (a funnel, or a tube when
    both radii are equal), as triangles (n, 3, 3)."""
    theta = np.linspace(0.0, 2.0 * np.pi, segments + 1)
    cos, sin = np.cos(theta), np.sin(theta)
    triangles = []
    for i in range(segments):
        a0 = (radius_bottom * cos[i], radius_bottom * sin[i], z_bottom)
        b0 = (radius_bottom * cos[i + 1], radius_bottom * sin[i + 1], z_bottom)
        a1 = (radius_top * cos[i], radius_top * sin[i], z_top)
        b1 = (radius_top * cos[i + 1], radius_top * sin[i + 1], z_top)
        triangles.append((a0, b0, b1))
        triangles.append((a0, b1, a1))
    return np.asarray(triangles, dtype=float)


def annulus(radius_inner: float, radius_outer: float, z: float, segments: int = 64) -> np.ndarray:
    """A flat ring in the plane ``z`` (a base with a central orifice); a disk when
    ``radius_inner`` is 0 (a fan of triangles, no degenerate ones)."""
    theta = np.linspace(0.0, 2.0 * np.pi, segments + 1)
    cos, sin = np.cos(theta), np.sin(theta)
    triangles = []
    for i in range(segments):
        a_out = (radius_outer * cos[i], radius_outer * sin[i], z)
        b_out = (radius_outer * cos[i + 1], radius_outer * sin[i + 1], z)
        if radius_inner == 0.0:
            triangles.append(((0.0, 0.0, z), a_out, b_out))
            continue
        a_in = (radius_inner * cos[i], radius_inner * sin[i], z)
        b_in = (radius_inner * cos[i + 1], radius_inner * sin[i + 1], z)
        triangles.append((a_in, a_out, b_out))
        triangles.append((a_in, b_out, b_in))
    return np.asarray(triangles, dtype=float)


def closed_drum(radius: float, length: float, segments: int = 64) -> np.ndarray:
    """A closed cylinder (tube plus two flat end walls) centred at the origin with its
    axis along y, so that a side view (x-z) looks at its cross-section."""
    half = length / 2.0
    along_z = np.concatenate(
        [
            frustum(radius, radius, -half, half, segments),
            annulus(0.0, radius, -half, segments),
            annulus(0.0, radius, half, segments),
        ]
    )
    return z_axis_to_y(along_z)


def z_axis_to_y(triangles: np.ndarray) -> np.ndarray:
    """Rotate by -90 degrees about x: the z axis becomes the y axis, (x, y, z) -> (x, z, -y)."""
    x, y, z = triangles[..., 0], triangles[..., 1], triangles[..., 2]
    return np.stack([x, z, -y], axis=-1)


def translated(triangles: np.ndarray, offset: tuple[float, float, float]) -> np.ndarray:
    return np.asarray(triangles, dtype=float) + np.asarray(offset, dtype=float)


def stl_text(triangles: np.ndarray, name: str = "rig") -> str:
    """ASCII STL of ``triangles``; binary STL crashes the engine's mesh reader."""
    body = stl_mesh.Mesh(np.zeros(len(triangles), dtype=stl_mesh.Mesh.dtype))
    body.vectors[:] = triangles
    body.update_normals()
    buffer = io.BytesIO()
    body.save(name, fh=buffer, mode=stl.Mode.ASCII, update_normals=False)
    return buffer.getvalue().decode("ascii")


def slotted_plate(
    x_min: float,
    x_max: float,
    y_min: float,
    y_max: float,
    slot_min: float,
    slot_max: float,
    z: float,
) -> np.ndarray:
    """A horizontal plate at ``z`` with a slot ``slot_min < x < slot_max`` across its depth.

    The middle plate of a draw-down test; the slot's cover (the trapdoor) is
    ``plate(slot_min, slot_max, y_min, y_max, z)``.
    """
    if not x_min < slot_min < slot_max < x_max:
        raise ValueError(
            f"the slot must lie inside the plate: need {x_min:g} < {slot_min:g} < "
            f"{slot_max:g} < {x_max:g}"
        )
    return np.concatenate(
        [
            plate(x_min, slot_min, y_min, y_max, z),
            plate(slot_max, x_max, y_min, y_max, z),
        ]
    )


def _square_ring(half_width: float, segments: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit directions and their distances to a centred square of half-width ``half_width``.

    ``segments`` is a multiple of 8 so that the square's corners are vertices and every
    outer edge lies on one side of the square.
    """
    if segments < 8 or segments % 8:
        raise ValueError(f"segments must be a positive multiple of 8, got {segments}")
    theta = np.linspace(0.0, 2.0 * np.pi, segments + 1)
    directions = np.column_stack([np.cos(theta), np.sin(theta)])
    reach = half_width / np.max(np.abs(directions), axis=1)
    return directions, reach


def plate_with_hole(half_width: float, hole_radius: float, z: float = 0.0, segments: int = 64):
    """A square plate centred on the z axis at height ``z`` with a circular hole in its middle.

    The flat bottom of a discharge bin; the cover of the hole (the shutter) is
    ``annulus(0.0, hole_radius, z, segments)``.
    """
    if not 0.0 < hole_radius < half_width:
        raise ValueError(
            f"the hole must fit inside the plate: need 0 < {hole_radius:g} < {half_width:g}"
        )
    directions, reach = _square_ring(half_width, segments)
    inner = np.column_stack([hole_radius * directions, np.full(len(directions), z)])
    outer = np.column_stack([reach[:, None] * directions, np.full(len(directions), z)])
    triangles = []
    for i in range(segments):
        triangles.append((inner[i], outer[i], outer[i + 1]))
        triangles.append((inner[i], outer[i + 1], inner[i + 1]))
    return np.asarray(triangles)


def box_sides(x_lo: float, x_hi: float, y_lo: float, y_hi: float, z_lo: float, z_hi: float):
    """The four vertical walls (no floor, no lid) of a rectangular box, as triangles."""
    corners = [(x_lo, y_lo), (x_hi, y_lo), (x_hi, y_hi), (x_lo, y_hi)]
    triangles = []
    for (xa, ya), (xb, yb) in zip(corners, corners[1:] + corners[:1], strict=True):
        triangles += _quad((xa, ya, z_lo), (xb, yb, z_lo), (xb, yb, z_hi), (xa, ya, z_hi))
    return np.asarray(triangles, dtype=float)


def rectangular_frame(inner: tuple[float, float, float, float], margin: float, z: float):
    """A flat frame at ``z`` around the rectangle ``inner`` = (x_lo, x_hi, y_lo, y_hi),
    ``margin`` wide: the flange of a shear box half; ``margin`` 0 gives nothing, and an
    ``inner`` of zero size gives a plate."""
    x_lo, x_hi, y_lo, y_hi = inner
    outer = (x_lo - margin, x_hi + margin, y_lo - margin, y_hi + margin)
    rings = [
        [(x_lo, y_lo), (x_hi, y_lo), (x_hi, y_hi), (x_lo, y_hi)],
        [(outer[0], outer[2]), (outer[1], outer[2]), (outer[1], outer[3]), (outer[0], outer[3])],
    ]
    triangles = []
    for k in range(4):
        a, b = rings[0][k], rings[0][(k + 1) % 4]
        c, d = rings[1][(k + 1) % 4], rings[1][k]
        triangles += _quad((*a, z), (*b, z), (*c, z), (*d, z))
    return np.asarray(triangles, dtype=float)


def plate(x_lo: float, x_hi: float, y_lo: float, y_hi: float, z: float) -> np.ndarray:
    """A horizontal rectangular plate at ``z`` (a floor or a lid), as two triangles."""
    return np.asarray(_quad((x_lo, y_lo, z), (x_hi, y_lo, z), (x_hi, y_hi, z), (x_lo, y_hi, z)))


def _quad(a, b, c, d) -> list:
    """Two triangles of the planar quadrilateral a-b-c-d."""
    return [(a, b, c), (a, c, d)]


def cone(radius: float, z_apex: float, z_base: float, segments: int = 64) -> np.ndarray:
    """The side surface of a cone on the z axis, apex at ``z_apex`` and base circle of
    ``radius`` at ``z_base``: a fan of triangles with no degenerate one at the apex."""
    theta = np.linspace(0.0, 2.0 * np.pi, segments + 1)
    x, y = radius * np.cos(theta), radius * np.sin(theta)
    apex = (0.0, 0.0, z_apex)
    return np.asarray(
        [(apex, (x[i], y[i], z_base), (x[i + 1], y[i + 1], z_base)) for i in range(segments)],
        dtype=float,
    )
