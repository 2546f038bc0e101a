"""Gaussian-process response surfaces of one measure over the unit cube.

Matern 5/2 with one length scale per parameter plus a white-noise term, on standardised
outputs, with optimiser restarts: repeated seeds at a point inform the noise level, so a
noisy measure gives a smooth surface rather than one that threads every point.
"""

from __future__ import annotations

import warnings

import numpy as np
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel

#: Length scales (unit cube) below a tenth of the range are not identifiable from a
#: calibration's few runs: a GP allowed them threads every noisy point with wiggles.
MIN_LENGTH_SCALE = 0.1
#: Noise variance floor, as a share of the measure's variance over the runs.
MIN_NOISE = 1e-4


class Surface:
    """A fitted surface: ``predict(unit_points) -> (mean, std)`` in the measure's units."""

    def __init__(self, x_unit: np.ndarray, y: np.ndarray, *, seed: int = 0, restarts: int = 2):
        x_unit = np.atleast_2d(np.asarray(x_unit, dtype=float))
        y = np.asarray(y, dtype=float)
        if len(y) < 2:
            raise ValueError(f"a surface needs at least 2 points, got {len(y)}")
        self.mean_ = float(y.mean())
        self.scale_ = float(y.std()) or 1.0
        dim = x_unit.shape[1]
        kernel = ConstantKernel(1.0, (1e-2, 1e2)) * Matern(
            length_scale=np.full(dim, 0.3), length_scale_bounds=(MIN_LENGTH_SCALE, 1e2), nu=2.5
        ) + WhiteKernel(1e-3, (MIN_NOISE, 1.0))
        self.model = GaussianProcessRegressor(
            kernel=kernel, normalize_y=False, n_restarts_optimizer=restarts, random_state=seed
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            self.model.fit(x_unit, (y - self.mean_) / self.scale_)

    def predict(self, x_unit: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        mean, std = self.model.predict(np.atleast_2d(x_unit), return_std=True)
        return self.mean_ + self.scale_ * mean, self.scale_ * std

    @property
    def noise_std(self) -> float:
        """The fitted white-noise standard deviation, in the measure's units."""
        level = self.model.kernel_.k2.noise_level
        return float(np.sqrt(level) * self.scale_)


def believed(surface: Surface, x_unit: np.ndarray, y: np.ndarray) -> Surface:
    """The surface conditioned on extra points with its hyperparameters kept fixed (the
    "kriging believer" of a batch: the posterior shrinks where a proposal already is)."""
    clone = Surface.__new__(Surface)
    clone.mean_, clone.scale_ = surface.mean_, surface.scale_
    model = GaussianProcessRegressor(kernel=surface.model.kernel_, optimizer=None)
    x_all = np.vstack([surface.model.X_train_, np.atleast_2d(x_unit)])
    y_all = np.concatenate([surface.model.y_train_, (np.asarray(y) - clone.mean_) / clone.scale_])
    clone.model = model.fit(x_all, y_all)
    return clone
