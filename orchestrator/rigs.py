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
