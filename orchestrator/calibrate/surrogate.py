"""Gaussian-process response surfaces of one measure over the unit cube.

Matern 5/2 with one length scale per parameter plus a white-noise term, on standardised
outputs, with optimiser restarts. Every run is one observation (repeated seeds at a
point are not averaged first), so repeats inform the noise term; given the scatter the
repeats measured, the noise term may not fall below its lower 95 % confidence bound
(``noise_floor``), so a few lucky points cannot make a noisy measure look exact.

The length scales are fitted at their maximum a posteriori, under a log-normal prior
(``LENGTH_SCALE_PRIOR``). By maximum likelihood alone, a calibration's runs (many
replicates near the answer, a few distinct points elsewhere) are often fitted best by
wiggles along one parameter and a length scale at its upper bound along the other: the
surface then says the measure ignores a parameter that the runs far from the answer
show it answers to. In the staged gravel run (bench/README.md) that put the lifting
cylinder's angle at the truth at 25.3 +- 1.0 deg where the truth reads 31.3 +- 0.4.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.optimize import minimize
from scipy.stats import chi2
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel

#: Length scales (unit cube) below a tenth of the range are not identifiable from a
#: calibration's few runs: a GP allowed them threads every noisy point with wiggles.
MIN_LENGTH_SCALE = 0.1
#: Noise variance floor, as a share of the measure's variance over the runs.
MIN_NOISE = 1e-4
#: Log-normal prior of every length scale (unit cube): its median and the standard
#: deviation of its logarithm, so 95 % of the prior lies between 0.25 and 4. On the
#: staged gravel run's runs (bench/surface_prior.py) medians 0.5-2 all predict the
#: truth's independent replicates within 1.4 standard errors where maximum likelihood is
#: 5.7 off; a median of 1 shrinks a nearly linear measure's region least.
LENGTH_SCALE_PRIOR = (1.0, 0.7)


def _map_optimizer(kernel, median: float, log_sd: float):
    """An optimiser for ``GaussianProcessRegressor`` that minimises the negative log
    marginal likelihood plus the log-normal prior of the kernel's length scales (its
    hyperparameters are optimised in log space, so the prior is a quadratic there)."""
    mask = np.concatenate(
        [
            np.full(h.n_elements, h.name.endswith("length_scale"))
            for h in kernel.hyperparameters
            if not h.fixed
        ]
    )
    centre = np.log(median)

    def optimise(objective, theta0, bounds):
        def penalised(theta):
            value, gradient = objective(theta, eval_gradient=True)
            offset = np.where(mask, theta - centre, 0.0)
            return value + 0.5 * np.sum(offset**2) / log_sd**2, gradient + offset / log_sd**2

        result = minimize(penalised, theta0, jac=True, method="L-BFGS-B", bounds=bounds)
        return result.x, result.fun

    return optimise


def noise_floor(scatter: float, dof: int) -> float:
    """The lower 95 % confidence bound of a standard deviation measured as ``scatter``
    with ``dof`` degrees of freedom (pooled repeats): the least noise a fit may claim."""
    if dof < 1 or scatter <= 0:
        return 0.0
    return float(scatter * np.sqrt(chi2.ppf(0.05, dof) / dof))


class Surface:
    """A fitted surface: ``predict(unit_points) -> (mean, std)`` in the measure's units,
    ``std`` that of a new run; ``predict_mean`` gives the std of the noise-free mean.
    ``min_noise_std``: the least run-to-run scatter to fit (measure units);
    ``min_length_scale``: the shortest length scale allowed (unit cube);
    ``length_scale_prior``: (median, log-sd) of the length scales, None for maximum
    likelihood."""

    def __init__(
        self,
        x_unit: np.ndarray,
        y: np.ndarray,
        *,
        seed: int = 0,
        restarts: int = 2,
        min_noise_std: float = 0.0,
        min_length_scale: float = MIN_LENGTH_SCALE,
        length_scale_prior: tuple[float, float] | None = LENGTH_SCALE_PRIOR,
    ):
        x_unit = np.atleast_2d(np.asarray(x_unit, dtype=float))
        y = np.asarray(y, dtype=float)
        if len(y) < 2:
            raise ValueError(f"a surface needs at least 2 points, got {len(y)}")
        self.mean_ = float(y.mean())
        self.scale_ = float(y.std()) or 1.0
        dim = x_unit.shape[1]
        low = max(MIN_NOISE, (min_noise_std / self.scale_) ** 2)
        high = max(1.0, 4.0 * low)
        kernel = ConstantKernel(1.0, (1e-2, 1e2)) * Matern(
            length_scale=np.full(dim, 0.3), length_scale_bounds=(min_length_scale, 1e2), nu=2.5
        ) + WhiteKernel(max(1e-3, 1.5 * low), (low, high))
        self.model = GaussianProcessRegressor(
            kernel=kernel,
            optimizer=(
                _map_optimizer(kernel, *length_scale_prior)
                if length_scale_prior
                else "fmin_l_bfgs_b"
            ),
            normalize_y=False,
            n_restarts_optimizer=restarts,
            random_state=seed,
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            self.model.fit(x_unit, (y - self.mean_) / self.scale_)

    def predict(self, x_unit: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        mean, std = self.model.predict(np.atleast_2d(x_unit), return_std=True)
        return self.mean_ + self.scale_ * mean, self.scale_ * std

    def predict_mean(self, x_unit: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The posterior of the noise-free mean: its mean and standard deviation."""
        mean, std = self.predict(x_unit)
        return mean, np.sqrt(np.maximum(np.square(std) - self.noise_std**2, 0.0))

    @property
    def noise_std(self) -> float:
        """The fitted white-noise standard deviation, in the measure's units."""
        level = self.model.kernel_.k2.noise_level
        return float(np.sqrt(level) * self.scale_)


def believed(surface: Surface, x_unit: np.ndarray, y: np.ndarray) -> Surface:
    """The surface conditioned on extra points with its hyperparameters kept fixed (the
    "kriging believer" of a batch: the posterior shrinks where a proposal already is).
    A surface of another kind (``multifidelity.MultiFidelitySurface``) does it itself."""
    if not isinstance(surface, Surface):
        return surface.believed(x_unit, y)
    clone = Surface.__new__(Surface)
    clone.mean_, clone.scale_ = surface.mean_, surface.scale_
    model = GaussianProcessRegressor(kernel=surface.model.kernel_, optimizer=None)
    x_all = np.vstack([surface.model.X_train_, np.atleast_2d(x_unit)])
    y_all = np.concatenate([surface.model.y_train_, (np.asarray(y) - clone.mean_) / clone.scale_])
    clone.model = model.fit(x_all, y_all)
    return clone
