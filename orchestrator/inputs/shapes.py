"""Particle shapes: the multi-sphere clump library and the geometry of a clump.

Chapter §1.5.1: the shape is the first choice a modeller makes, and every other parameter
is recalibrated when it changes; §1.5.1.3 recommends spheres with rolling resistance or
simple multi-sphere particles of three spheres in a pyramid without it.

A clump is a rigid union of spheres given in units of its size class's radius: the
library clumps are built of equal spheres of radius 1 whose neighbours overlap by
``overlap`` of a diameter (centre distance ``2 (1 - overlap)``); a user clump lists its
centres and radii. The geometry here (volume, centroid, extent) sizes rigs and checks the
particles-across rule; the engine computes the mass and inertia it integrates with.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np

#: The clumps of the library, in the order of their sphere count.
LIBRARY_CLUMPS = ("pair", "tri_pyramid", "tetra")
SHAPES = ("sphere", *LIBRARY_CLUMPS, "custom")
#: Overlap of neighbouring spheres in a library clump, as a fraction of their diameter.
DEFAULT_OVERLAP = 0.5
#: Columns per axis of the quadrature of a clump's volume (relative error ~1e-4).
VOLUME_RESOLUTION = 400


@dataclass(frozen=True)
class Clump:
    """A clump of unit size: sphere centres about its volume centroid, and their radii."""

    centers: np.ndarray  # (n, 3)
    radii: np.ndarray  # (n,)
    #: Volume of the union of the spheres (overlaps counted once).
    volume: float
    #: Radius of the sphere about the centroid that holds the whole clump: its extent.
    bounding_radius: float

    @property
    def spheres(self) -> int:
        return len(self.radii)

    @property
    def sphere_volume_sum(self) -> float:
        """Sum of the sphere volumes, overlaps counted as often as they are covered."""
        return float(np.sum(4.0 / 3.0 * math.pi * self.radii**3))

    def scaled(self, radius: float) -> list[tuple[float, float, float, float]]:
        """``(x, y, z, r)`` of every sphere for a size class of ``radius`` (m)."""
        return [
            (*(float(v) for v in center * radius), float(r * radius))
            for center, r in zip(self.centers, self.radii, strict=True)
        ]


def library_centers(shape: str, overlap: float) -> np.ndarray:
    """Unit-sphere centres of a library clump whose neighbours overlap by ``overlap``.

    ``pair``: two spheres on a line; ``tri_pyramid``: three spheres on the corners of an
    equilateral triangle (the flat pyramid of §1.5.1.3); ``tetra``: four on the corners of
    a regular tetrahedron. Every pair of neighbours is ``2 (1 - overlap)`` apart.
    """
    spacing = 2.0 * (1.0 - overlap)
    if shape == "pair":
        corners = np.array([[-0.5, 0.0, 0.0], [0.5, 0.0, 0.0]])
    elif shape == "tri_pyramid":
        angles = np.array([90.0, 210.0, 330.0]) * math.pi / 180.0
        corners = np.column_stack([np.cos(angles), np.sin(angles), np.zeros(3)]) / math.sqrt(3)
    elif shape == "tetra":
        corners = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]]) / math.sqrt(8)
    else:
        raise ValueError(f"unknown library clump {shape!r}; known: {', '.join(LIBRARY_CLUMPS)}")
    return corners * spacing


@cache
def clump_geometry(
    centers: tuple[tuple[float, float, float], ...],
    radii: tuple[float, ...],
    symmetric: bool = False,
) -> Clump:
    """The :class:`Clump` of spheres at ``centers`` with ``radii``, recentred on its centroid.

    ``symmetric``: the centres are already about the centroid (the library clumps), so
    the quadrature's small centroid error is not applied.
    """
    c = np.asarray(centers, dtype=float).reshape(-1, 3)
    r = np.asarray(radii, dtype=float)
    volume, centroid = union_volume_and_centroid(c, r)
    if not symmetric:
        c = np.round(c - centroid, 12)
    bounding = float(np.max(np.linalg.norm(c, axis=1) + r))
    return Clump(centers=c, radii=r, volume=volume, bounding_radius=bounding)


def library_clump(shape: str, overlap: float = DEFAULT_OVERLAP) -> Clump:
    centers = library_centers(shape, overlap)
    return clump_geometry(tuple(map(tuple, centers)), (1.0,) * len(centers), symmetric=True)


def union_volume_and_centroid(
    centers: np.ndarray, radii: np.ndarray, resolution: int = VOLUME_RESOLUTION
) -> tuple[float, np.ndarray]:
    """Volume and centroid of a union of spheres.

    A midpoint rule over vertical columns on an x-y grid; along each column the union of
    the spheres' chords is exact, so overlaps count once.
    """
    lo = np.min(centers[:, :2] - radii[:, None], axis=0)
    hi = np.max(centers[:, :2] + radii[:, None], axis=0)
    step = (hi - lo) / resolution
    axes = [lo[k] + step[k] * (np.arange(resolution) + 0.5) for k in range(2)]
    gx, gy = (a.ravel() for a in np.meshgrid(*axes, indexing="ij"))
    half2 = radii**2 - (gx[:, None] - centers[:, 0]) ** 2 - (gy[:, None] - centers[:, 1]) ** 2
    inside = half2 > 0
    half = np.sqrt(np.where(inside, half2, 0.0))
    starts = np.where(inside, centers[:, 2] - half, np.inf)
    ends = np.where(inside, centers[:, 2] + half, -np.inf)
    order = np.argsort(starts, axis=1)
    starts = np.take_along_axis(starts, order, axis=1)
    ends = np.take_along_axis(ends, order, axis=1)
    covered = np.full(len(gx), -np.inf)
    length = np.zeros(len(gx))
    z_moment = np.zeros(len(gx))
    for k in range(starts.shape[1]):
        begin = np.maximum(starts[:, k], covered)
        added = ends[:, k] > begin
        segment_begin = np.where(added, begin, 0.0)
        segment_end = np.where(added, ends[:, k], 0.0)
        length += segment_end - segment_begin
        z_moment += 0.5 * (segment_end**2 - segment_begin**2)
        covered = np.maximum(covered, ends[:, k])
    area = step[0] * step[1]
    volume = float(length.sum() * area)
    centroid = np.array(
        [
            (gx * length).sum() * area / volume,
            (gy * length).sum() * area / volume,
            z_moment.sum() * area / volume,
        ]
    )
    return volume, centroid


def disconnected_sphere(centers: np.ndarray, radii: np.ndarray) -> int | None:
    """The index of a sphere that is not joined to the first through overlaps, if any."""
    gap = np.linalg.norm(centers[:, None] - centers[None, :], axis=2) - radii[:, None] - radii
    touching = gap <= 1e-9
    reached = {0}
    frontier = [0]
    while frontier:
        i = frontier.pop()
        for j in np.flatnonzero(touching[i]):
            if int(j) not in reached:
                reached.add(int(j))
                frontier.append(int(j))
    missing = sorted(set(range(len(radii))) - reached)
    return missing[0] if missing else None


def clump_sphere_masses(masses: np.ndarray, radii: np.ndarray, material) -> np.ndarray:
    """Each sphere's share of its clump's mass, from the masses LIGGGHTS dumps for clumps.

    Under ``fix multisphere`` every sphere carries its whole clump's mass (the contact
    model uses it), so the ``mass`` column of a dump counts each clump once per sphere.
    A sphere's clump (size class) is the one whose clump mass its mass matches; the
    clump's mass is then split over its spheres in proportion to their volumes, exactly
    ``1/n`` for the equal spheres of the library clumps.
    """
    clump = material.clump
    class_radii = np.array([c.radius for c in material.size_classes])
    clump_masses = material.density * clump.volume * class_radii**3
    ratio = np.maximum(masses, 1e-300)[:, None] / clump_masses[None, :]
    size_class = np.argmin(np.abs(np.log(ratio)), axis=1)
    unit_radius_cubes = np.sum(clump.radii**3)
    return masses * radii**3 / (class_radii[size_class] ** 3 * unit_radius_cubes)
