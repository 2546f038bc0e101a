"""Triangle meshes of the test rigs, written as ASCII STL (LIGGGHTS reads ASCII only)."""

from __future__ import annotations

import io

import numpy as np
import stl
from stl import mesh as stl_mesh


def open_cylinder(radius: float, height: float, segments: int = 64) -> np.ndarray:
    """Triangles (n, 3, 3) of an open tube on the z axis from z = 0 to ``height``."""
    theta = np.linspace(0.0, 2.0 * np.pi, segments + 1)
    x, y = radius * np.cos(theta), radius * np.sin(theta)
    triangles = []
    for i in range(segments):
        a0, b0 = (x[i], y[i], 0.0), (x[i + 1], y[i + 1], 0.0)
        a1, b1 = (x[i], y[i], height), (x[i + 1], y[i + 1], height)
        triangles.append((a0, b0, b1))
        triangles.append((a0, b1, a1))
    return np.asarray(triangles, dtype=float)


def stl_text(triangles: np.ndarray, name: str = "rig") -> str:
    """ASCII STL of ``triangles``; binary STL crashes the engine's mesh reader."""
    body = stl_mesh.Mesh(np.zeros(len(triangles), dtype=stl_mesh.Mesh.dtype))
    body.vectors[:] = triangles
    body.update_normals()
    buffer = io.BytesIO()
    body.save(name, fh=buffer, mode=stl.Mode.ASCII, update_normals=False)
    return buffer.getvalue().decode("ascii")
