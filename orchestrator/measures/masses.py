"""Masses and particle counts in the regions of a test rig.

The masses of chapter Table 1.2 (remaining mass in a shear box, masses in the upper and
lower boxes of a draw-down test) are sums over the particles whose centres lie in a
region. Every particle is given to the first region that holds it, so the counts add up
and the particles in none of them (escaped, stuck in a wall) are counted apart: the
mass balance of a run is ``inserted = sum of counts + outside + deleted``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from orchestrator.io.frame import ParticleFrame
from orchestrator.measures.density import particle_masses


@dataclass(frozen=True)
class Box:
    """An axis-aligned box ``[x0, x1] x [y0, y1] x [z0, z1]`` in metres."""

    x: tuple[float, float]
    y: tuple[float, float]
    z: tuple[float, float]

    def __post_init__(self):
        for name in ("x", "y", "z"):
            low, high = getattr(self, name)
            if not low < high:
                raise ValueError(f"Box.{name}: need low < high, got ({low:g}, {high:g})")

    def contains(self, positions: np.ndarray) -> np.ndarray:
        """Which of the points (n, 3) lie inside the box (bounds included)."""
        p = np.asarray(positions, dtype=float)
        inside = np.ones(len(p), dtype=bool)
        for k, (low, high) in enumerate((self.x, self.y, self.z)):
            inside &= (p[:, k] >= low) & (p[:, k] <= high)
        return inside


@dataclass(frozen=True)
class RegionTally:
    """Mass (kg) and particle count per region, and the count of particles in none."""

    masses_kg: dict[str, float]
    counts: dict[str, int]
    outside: int

    @property
    def total_count(self) -> int:
        return sum(self.counts.values()) + self.outside


def tally_regions(frame: ParticleFrame, regions: dict[str, Box]) -> RegionTally:
    """Mass and count of the particles in each region, first region first."""
    masses = particle_masses(frame)
    free = np.ones(len(frame), dtype=bool)
    mass_of, count_of = {}, {}
    for name, box in regions.items():
        chosen = free & box.contains(frame.positions)
        free &= ~chosen
        mass_of[name] = float(masses[chosen].sum())
        count_of[name] = int(chosen.sum())
    return RegionTally(masses_kg=mass_of, counts=count_of, outside=int(free.sum()))


def opening_blocked(frame: ParticleFrame, above: Box, below: Box) -> bool:
    """Whether an arch bridges an opening: material rests above it and none just below.

    At rest nothing stays above an open hole unless it is bridged (``above``: the space
    over the opening, kept a particle diameter clear of its edges) or unless the heap
    below has grown up into the opening (``below``: the space just under it), which
    is a full receiver, not an arch.
    """
    positions = frame.positions
    return bool(above.contains(positions).any() and not below.contains(positions).any())
