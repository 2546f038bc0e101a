"""The box of free parameters, and the unit cube the surrogates and meshes work in."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.stats import qmc

from orchestrator.errors import ConfigError


@dataclass(frozen=True)
class Space:
    names: tuple[str, ...]
    low: np.ndarray
    high: np.ndarray

    @classmethod
    def of(cls, bounds: Mapping[str, Sequence[float]]) -> Space:
        """From ``{"sliding_friction": (0.1, 0.9), ...}`` (or workflow ``Range`` objects)."""
        if not bounds:
            raise ConfigError("parameters: a calibration needs at least one free parameter")
        names, lows, highs = [], [], []
        for name, b in bounds.items():
            low, high = (b.low, b.high) if hasattr(b, "low") else b
            if not low < high:
                raise ConfigError(
                    f"parameters.{name}: low < high must hold, got low={low:g}, high={high:g}",
                    field=f"parameters.{name}",
                )
            names.append(name)
            lows.append(float(low))
            highs.append(float(high))
        return cls(tuple(names), np.array(lows), np.array(highs))

    @property
    def dim(self) -> int:
        return len(self.names)

    @property
    def span(self) -> np.ndarray:
        return self.high - self.low

    def to_unit(self, points: Sequence[Mapping[str, float]] | np.ndarray) -> np.ndarray:
        if not isinstance(points, np.ndarray):
            points = np.array([[p[n] for n in self.names] for p in points], dtype=float)
        return (np.atleast_2d(points) - self.low) / self.span

    def from_unit(self, unit: np.ndarray) -> list[dict[str, float]]:
        values = self.low + np.atleast_2d(unit) * self.span
        return [dict(zip(self.names, map(float, row), strict=True)) for row in values]

    def contains(self, point: Mapping[str, float]) -> bool:
        x = np.array([point[n] for n in self.names])
        return bool(np.all(x >= self.low - 1e-12) and np.all(x <= self.high + 1e-12))

    def mesh(self, resolution: int | None = None) -> np.ndarray:
        """Evaluation points in the unit cube: a full grid up to 3 dimensions, else Sobol."""
        if self.dim <= 3:
            n = resolution or {1: 401, 2: 121, 3: 41}[self.dim]
            axes = np.meshgrid(*[np.linspace(0.0, 1.0, n)] * self.dim, indexing="ij")
            return np.column_stack([a.ravel() for a in axes])
        return qmc.Sobol(self.dim, scramble=True, seed=0).random_base2(14)
