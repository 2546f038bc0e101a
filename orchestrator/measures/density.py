"""Bulk density and packing fraction of a filled container.

Implements the filled-container procedure of chapter §1.5.3: a container of known volume
is filled, struck off level with its rim and weighed; the bulk density is the mass of the
particles inside divided by the container volume. A particle counts as inside when its
centre is (the weighing counts whole particles, those sticking out above the rim by less
than a radius included). The packing fraction is the solid volume over the same volume.

``core_packing_fraction`` samples an inner box away from the walls, floor and top, where
the wall effect of a small container does not thin the packing: the fraction of a regular
grid of points in the box that lies inside some sphere (the solid volume cut exactly by
the box, up to the grid spacing).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from orchestrator.errors import MeasureError
from orchestrator.io.frame import ParticleFrame

#: (xlo, xhi, ylo, yhi, zlo, zhi) in m
Box = tuple[float, float, float, float, float, float]


@dataclass(frozen=True)
class ContainerFill:
    bulk_density_kg_m3: float
    packing_fraction: float
    mass_kg: float
    particles: int


def box_volume(box: Box) -> float:
    xlo, xhi, ylo, yhi, zlo, zhi = box
    return max(xhi - xlo, 0.0) * max(yhi - ylo, 0.0) * max(zhi - zlo, 0.0)


def inside_box(frame: ParticleFrame, box: Box) -> np.ndarray:
    """Mask of the particles whose centres lie inside ``box`` (faces included)."""
    lo = np.asarray(box[0::2])
    hi = np.asarray(box[1::2])
    return np.all((frame.positions >= lo) & (frame.positions <= hi), axis=1)


def sphere_volumes(frame: ParticleFrame) -> np.ndarray:
    return 4.0 / 3.0 * np.pi * frame.radii**3


def particle_masses(frame: ParticleFrame, density: float | None = None) -> np.ndarray:
    """Masses from the frame, or from ``density`` when the dump carried none."""
    if frame.masses is not None:
        return frame.masses
    if density is None:
        raise MeasureError("the frame has no masses; give the particle density")
    return density * sphere_volumes(frame)


def container_fill(
    frame: ParticleFrame, container: Box, *, density: float | None = None
) -> ContainerFill:
    """Bulk density and packing fraction of the particles inside ``container``."""
    volume = box_volume(container)
    if volume <= 0:
        raise MeasureError(f"the container {container} has no volume")
    inside = inside_box(frame, container)
    if not inside.any():
        raise MeasureError(f"no particle centre lies inside the container {container}")
    mass = float(particle_masses(frame, density)[inside].sum())
    solid = float(sphere_volumes(frame)[inside].sum())
    return ContainerFill(
        bulk_density_kg_m3=mass / volume,
        packing_fraction=solid / volume,
        mass_kg=mass,
        particles=int(inside.sum()),
    )


def core_packing_fraction(
    frame: ParticleFrame, core: Box, *, points: int = 2**16, neighbours: int = 8
) -> float:
    """Solid fraction in an inner sampling box: the share of ``points`` scrambled Sobol
    points (fixed seed) in the box that lie inside a sphere.

    A point is solid when it lies inside one of its ``neighbours`` nearest sphere centres
    (enough for any moderate size ratio). Why Sobol and not a regular grid: a grid aliases
    with ordered packings (12 points per diameter read a simple cubic lattice 0.8 % high,
    2^16 Sobol points 0.05 %) and cost six times more points for that.
    """
    from scipy.spatial import cKDTree
    from scipy.stats import qmc

    if box_volume(core) <= 0:
        raise MeasureError(f"the sampling box {core} has no volume")
    if len(frame) == 0:
        return 0.0
    low, high = np.array(core[0::2]), np.array(core[1::2])
    samples = low + qmc.Sobol(3, scramble=True, seed=0).random(points) * (high - low)
    tree = cKDTree(frame.positions)
    largest = float(np.max(frame.radii))
    nearest, index = tree.query(samples, k=1, distance_upper_bound=largest)
    found = np.isfinite(nearest)
    solid = np.zeros(len(samples), dtype=bool)
    solid[found] = nearest[found] < frame.radii[index[found]]
    # Only a point outside its nearest sphere but within the largest radius of a centre
    # can lie in a farther, larger sphere: ask those (none when the spheres are alike).
    unsure = found & ~solid
    if unsure.any() and float(np.min(frame.radii)) < largest:
        k = min(neighbours, len(frame))
        distance, near = tree.query(samples[unsure], k=k, distance_upper_bound=largest)
        distance = distance.reshape(-1, k)
        near = near.reshape(-1, k)
        hit = np.isfinite(distance)
        radii = np.where(hit, frame.radii[np.where(hit, near, 0)], 0.0)
        solid[unsure] = np.any(hit & (distance < radii), axis=1)
    return float(solid.mean())


def inset(box: Box, sides: float, bottom: float, top: float) -> Box:
    """``box`` shrunk by ``sides`` on its four walls, ``bottom`` and ``top`` vertically."""
    xlo, xhi, ylo, yhi, zlo, zhi = box
    return (xlo + sides, xhi - sides, ylo + sides, yhi - sides, zlo + bottom, zhi - top)
