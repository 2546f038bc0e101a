"""Multi-fidelity surfaces: many cheap runs steer a few faithful ones (issue 17).

Le Gratiet's recursive autoregressive co-kriging (Kennedy & O'Hagan 2000; Le Gratiet &
Garnier 2014). Level 0 is a ``Surface`` on the cheapest runs; level ``k`` is

    y_k(x) = rho_k m_{k-1}(x) + delta_k(x)

with ``m_{k-1}`` the posterior mean of the noise-free level below and ``delta_k`` a
``Surface`` on the level-``k`` runs' residuals ``y_k - rho_k m_{k-1}``. ``rho_k`` and
``delta_k``'s hyperparameters are fitted jointly by coordinate ascent of the likelihood:
for fixed hyperparameters, ``rho_k`` and ``delta_k``'s mean follow by generalised least
squares on the regressors ``[1, m_{k-1}]``; for fixed ``rho_k``, ``delta_k`` is refitted
by maximum likelihood; a few rounds. A weak normal prior on ``rho_k`` (about 1, std
``RHO_PRIOR_STD``) keeps a fit on d + 1 faithful runs from an arbitrary slope.

The posterior of the level-``k`` noise-free mean is normal with variance
``rho_k^2 var_{k-1}(x) + var_delta_k(x)``. Each level keeps its own noise term, floored
(``surrogate.noise_floor``) by that level's own pooled repeat scatter, so scattered
cheap runs neither pass their noise to the faithful level nor borrow its precision.

``MultiFidelitySurface`` has the interface of ``Surface`` for the top level
(``predict``, ``predict_mean``, ``noise_std``, and ``believed`` for a batch), so the one
judge (``analysis.analyse``) and the acquisition (``acquire.propose``) take it as they
take a single-fidelity surface.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from orchestrator.calibrate.surrogate import Surface, believed

#: Prior standard deviation of each level's scale factor about 1.
RHO_PRIOR_STD = 1.0
#: Rounds of the rho / hyperparameter coordinate ascent.
ROUNDS = 3


class MultiFidelitySurface:
    """One measure over levels, cheapest first. ``levels``: per level the unit-cube
    points and values of its runs (each run one observation); ``min_noise_stds``: each
    level's least run-to-run scatter (measure units)."""

    def __init__(
        self,
        levels: Sequence[tuple[np.ndarray, np.ndarray]],
        *,
        min_noise_stds: Sequence[float] | None = None,
        seed: int = 0,
        restarts: int = 2,
        reuse: tuple[MultiFidelitySurface, int] | None = None,
    ):
        """``reuse``: (an earlier surface, how many of its lowest levels were fitted to
        the same data and floors): those are kept, not refitted (a fit is deterministic,
        so the result is the same, sooner)."""
        if not levels:
            raise ValueError("a multi-fidelity surface needs at least one level")
        floors = list(min_noise_stds or [0.0] * len(levels))
        if len(floors) != len(levels):
            raise ValueError(f"{len(levels)} levels but {len(floors)} noise floors")
        kept = min(reuse[1], len(levels)) if reuse is not None else 0
        if kept:
            self.surfaces = list(reuse[0].surfaces[:kept])
            self.rhos = list(reuse[0].rhos[: kept - 1])
        else:
            x0, y0 = levels[0]
            self.surfaces = [Surface(x0, y0, seed=seed, restarts=restarts, min_noise_std=floors[0])]
            self.rhos = []
        for (x, y), floor in zip(
            levels[len(self.surfaces) :], floors[len(self.surfaces) :], strict=True
        ):
            rho, delta = _fit_level(self, x, y, floor, seed, restarts)
            self.rhos.append(rho)
            self.surfaces.append(delta)

    @classmethod
    def _of(cls, surfaces: list[Surface], rhos: list[float]) -> MultiFidelitySurface:
        clone = cls.__new__(cls)
        clone.surfaces, clone.rhos = surfaces, rhos
        return clone

    @property
    def levels(self) -> int:
        return len(self.surfaces)

    @property
    def rho(self) -> tuple[float, ...]:
        """The fitted scale factor of each level above the cheapest (``rho_1 ...``)."""
        return tuple(self.rhos)

    def predict_mean_level(self, x_unit: np.ndarray, level: int = -1):
        """The posterior of level ``level``'s noise-free mean: its mean and std."""
        level = range(self.levels)[level]
        mean, std = self.surfaces[0].predict_mean(x_unit)
        var = np.square(std)
        for k in range(1, level + 1):
            d_mean, d_std = self.surfaces[k].predict_mean(x_unit)
            rho = self.rhos[k - 1]
            mean = rho * mean + d_mean
            var = rho**2 * var + np.square(d_std)
        return mean, np.sqrt(var)

    def predict_mean(self, x_unit: np.ndarray):
        """The posterior of the top level's noise-free mean: its mean and std."""
        return self.predict_mean_level(x_unit, -1)

    def predict(self, x_unit: np.ndarray):
        """A new top-level run at ``x_unit``: mean and std (its scatter included)."""
        mean, std = self.predict_mean(x_unit)
        return mean, np.sqrt(np.square(std) + self.noise_std**2)

    @property
    def noise_std(self) -> float:
        """The top level's fitted run-to-run scatter, in the measure's units."""
        return self.surfaces[-1].noise_std

    def level_noise_std(self, level: int) -> float:
        return self.surfaces[level].noise_std

    def discrepancy(self, x_unit: np.ndarray, level: int = -1):
        """``delta_level`` at ``x_unit`` (mean, std): what the level adds beyond
        ``rho`` times the one below (level 0's discrepancy is its whole surface)."""
        return self.surfaces[range(self.levels)[level]].predict_mean(x_unit)

    def believed(self, x_unit: np.ndarray, y: np.ndarray) -> MultiFidelitySurface:
        """Conditioned on extra top-level values with every hyperparameter kept (the
        kriging believer of a batch)."""
        x_unit = np.atleast_2d(x_unit)
        below = self._of(self.surfaces[:-1], self.rhos[:-1])
        residual = np.asarray(y, float)
        if self.levels > 1:
            residual = residual - self.rhos[-1] * below.predict_mean(x_unit)[0]
        top = believed(self.surfaces[-1], x_unit, residual)
        return self._of([*self.surfaces[:-1], top], list(self.rhos))


def _fit_level(below: MultiFidelitySurface, x, y, floor, seed, restarts):
    """``rho`` and ``delta``'s surface of one level above ``below`` (module docstring)."""
    x = np.atleast_2d(np.asarray(x, float))
    y = np.asarray(y, float)
    m = below.predict_mean(x)[0]
    regressors = np.column_stack([np.ones_like(m), m])
    rho = _generalised_rho(regressors, y, np.eye(len(y)) * max(np.var(y), 1e-12))
    delta = None
    for k in range(ROUNDS):
        last = k == ROUNDS - 1
        delta = Surface(
            x, y - rho * m, seed=seed, restarts=restarts if last else 0, min_noise_std=floor
        )
        if last:
            break
        covariance = delta.scale_**2 * delta.model.kernel_(x)
        updated = _generalised_rho(regressors, y, covariance)
        if abs(updated - rho) < 1e-3 * max(1.0, abs(rho)):
            rho = updated
            delta = Surface(x, y - rho * m, seed=seed, restarts=restarts, min_noise_std=floor)
            break
        rho = updated
    return rho, delta


def _generalised_rho(regressors: np.ndarray, y: np.ndarray, covariance: np.ndarray) -> float:
    """The generalised-least-squares slope on ``m`` under ``covariance``, with the
    prior ``rho ~ N(1, RHO_PRIOR_STD^2)`` (the intercept is free)."""
    solve = np.linalg.solve(covariance + 1e-10 * np.trace(covariance) * np.eye(len(y)), regressors)
    normal = regressors.T @ solve
    rhs = solve.T @ y
    normal[1, 1] += 1.0 / RHO_PRIOR_STD**2
    rhs[1] += 1.0 / RHO_PRIOR_STD**2
    return float(np.linalg.solve(normal, rhs)[1])
