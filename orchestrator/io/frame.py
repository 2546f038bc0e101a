"""The particle frame: the arrays every measure works on."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ParticleFrame:
    """One snapshot of the particles; SI units, arrays of equal length."""

    ids: np.ndarray
    types: np.ndarray
    positions: np.ndarray  # (n, 3), m
    radii: np.ndarray  # (n,), m
    velocities: np.ndarray | None = None  # (n, 3), m/s
    masses: np.ndarray | None = None  # (n,), kg
    timestep: int | None = None
    #: the multi-sphere body each sphere belongs to, when the dump names it
    clump_ids: np.ndarray | None = None  # (n,)

    def __post_init__(self):
        n = len(self.ids)
        if self.positions.shape != (n, 3):
            raise ValueError(f"positions must have shape ({n}, 3), got {self.positions.shape}")
        for name in ("types", "radii", "masses", "clump_ids"):
            value = getattr(self, name)
            if value is not None and value.shape != (n,):
                raise ValueError(f"{name} must have shape ({n},), got {value.shape}")
        if self.velocities is not None and self.velocities.shape != (n, 3):
            raise ValueError(f"velocities must have shape ({n}, 3), got {self.velocities.shape}")

    def __len__(self) -> int:
        return len(self.ids)

    @classmethod
    def from_arrays(cls, positions, radii, **extra) -> ParticleFrame:
        """A frame from positions and radii alone (synthetic data in tests and tools)."""
        positions = np.asarray(positions, dtype=float)
        n = len(positions)
        radii = np.broadcast_to(np.asarray(radii, dtype=float), (n,)).copy()
        return cls(
            ids=extra.pop("ids", np.arange(1, n + 1)),
            types=extra.pop("types", np.ones(n, dtype=int)),
            positions=positions,
            radii=radii,
            **extra,
        )
