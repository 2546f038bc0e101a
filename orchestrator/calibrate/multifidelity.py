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

The hyperparameters (each level's kernel, noise and mean, and ``rho_k``) come from
that recursive fit; the posterior is then the joint one of Kennedy & O'Hagan's model
given every level's runs at once: ``y_k`` is a sum of the levels' independent terms
scaled by the ``rho``s, so a faithful run informs the shared cheap term too. (The
recursive posterior, ``rho_k^2 var_{k-1} + var_delta_k``, lets no faithful run shrink
the cheap term: with scattered cheap runs the faithful mean then stays less certain
than a faithful-only GP would make it, and a precision stop comes later than
single-fidelity GSMC's: bench/README.md, multi-fidelity.) Each level keeps its own
noise term, floored (``surrogate.noise_floor``) by that level's own pooled repeat
scatter, so scattered cheap runs neither pass their noise to the faithful level nor
borrow its precision.

``MultiFidelitySurface`` has the interface of ``Surface`` for the top level
(``predict``, ``predict_mean``, ``noise_std``, and ``believed`` for a batch), so the one
judge (``analysis.analyse``) and the acquisition (``acquire.propose``) take it as they
take a single-fidelity surface.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.linalg import solve_triangular

from orchestrator.calibrate.surrogate import Surface

#: Prior standard deviation of each level's scale factor about 1.
RHO_PRIOR_STD = 1.0
#: The shortest length scale of a discrepancy (unit cube): a level's few runs cannot
#: tell short wiggles of what it adds from its scatter.
DISCREPANCY_MIN_LENGTH_SCALE = 0.3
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
        self._condition(levels)

    @property
    def levels(self) -> int:
        return len(self.surfaces)

    @property
    def rho(self) -> tuple[float, ...]:
        """The fitted scale factor of each level above the cheapest (``rho_1 ...``)."""
        return tuple(self.rhos)

    # --- the joint posterior -------------------------------------------------------------
    def _scale(self, low: int, level: int) -> float:
        """How level ``low``'s term enters level ``level``: ``rho_{low+1} ... rho_level``."""
        return float(np.prod(self.rhos[low:level])) if low <= level else 0.0

    def _prior_mean(self, level: int) -> float:
        return sum(self._scale(k, level) * self.surfaces[k].mean_ for k in range(level + 1))

    def _covariance(self, xa: np.ndarray, la: int, xb: np.ndarray, lb: int) -> np.ndarray:
        """The prior covariance of level ``la``'s noise-free mean at ``xa`` with level
        ``lb``'s at ``xb``: the shared terms of the recursion."""
        total = np.zeros((len(xa), len(xb)))
        for k in range(min(la, lb) + 1):
            surface = self.surfaces[k]
            signal = surface.model.kernel_.k1
            total += self._scale(k, la) * self._scale(k, lb) * surface.scale_**2 * signal(xa, xb)
        return total

    def _prior_variance(self, x: np.ndarray, level: int) -> np.ndarray:
        total = np.zeros(len(x))
        for k in range(level + 1):
            surface = self.surfaces[k]
            total += (
                self._scale(k, level) ** 2 * surface.scale_**2 * surface.model.kernel_.k1.diag(x)
            )
        return total

    def _condition(self, data: Sequence[tuple[np.ndarray, np.ndarray]]) -> None:
        """The posterior given every level's runs at once, with the fitted
        hyperparameters (module docstring): a faithful run informs the shared term too."""
        self._data = [(np.atleast_2d(np.asarray(x, float)), np.asarray(y, float)) for x, y in data]
        blocks = [
            [self._covariance(xa, a, xb, b) for b, (xb, _) in enumerate(self._data)]
            for a, (xa, _) in enumerate(self._data)
        ]
        covariance = np.block(blocks)
        noise = np.concatenate(
            [np.full(len(y), self.level_noise_std(k) ** 2) for k, (_, y) in enumerate(self._data)]
        )
        covariance[np.diag_indices_from(covariance)] += noise + 1e-10 * np.mean(np.diag(covariance))
        self._cholesky = np.linalg.cholesky(covariance)
        residual = np.concatenate([y - self._prior_mean(k) for k, (_, y) in enumerate(self._data)])
        self._alpha = _solve_cholesky(self._cholesky, residual)

    def _cross(self, x: np.ndarray, level: int) -> np.ndarray:
        """Prior covariance of level ``level`` at ``x`` with every run: (runs, points)."""
        return np.vstack(
            [self._covariance(xb, b, x, level) for b, (xb, _) in enumerate(self._data)]
        )

    def predict_mean_level(self, x_unit: np.ndarray, level: int = -1):
        """The posterior of level ``level``'s noise-free mean: its mean and std."""
        level = range(self.levels)[level]
        x = np.atleast_2d(np.asarray(x_unit, float))
        cross = self._cross(x, level)
        mean = self._prior_mean(level) + cross.T @ self._alpha
        reduced = solve_triangular(self._cholesky, cross, lower=True)
        var = self._prior_variance(x, level) - np.sum(reduced**2, axis=0)
        return mean, np.sqrt(np.maximum(var, 0.0))

    def variance_reduction(self, x_unit: np.ndarray) -> np.ndarray:
        """Per level, how much one run of it at each of ``x_unit`` would shrink the top
        level's posterior variance there: ``cov(top, y_k)^2 / (var(y_k) + s_k^2)``, the
        posterior covariances at the point: (levels, points)."""
        x = np.atleast_2d(np.asarray(x_unit, float))
        top = self.levels - 1
        top_reduced = solve_triangular(self._cholesky, self._cross(x, top), lower=True)
        out = np.zeros((self.levels, len(x)))
        for k in range(self.levels):
            reduced = solve_triangular(self._cholesky, self._cross(x, k), lower=True)
            shared = np.diag(self._covariance(x, top, x, k)) - np.sum(top_reduced * reduced, axis=0)
            var = self._prior_variance(x, k) - np.sum(reduced**2, axis=0)
            out[k] = shared**2 / (np.maximum(var, 0.0) + self.level_noise_std(k) ** 2 + 1e-300)
        return out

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
        """``delta_level`` at ``x_unit`` (mean, std) as fitted on the level's residuals:
        what the level adds beyond ``rho`` times the one below (level 0's is its whole
        surface)."""
        return self.surfaces[range(self.levels)[level]].predict_mean(x_unit)

    def _recursive_mean(self, x_unit: np.ndarray) -> np.ndarray:
        """The fitted levels' mean by the recursion alone (what the next level's fit
        regresses on, before the joint posterior exists)."""
        mean = self.surfaces[0].predict_mean(x_unit)[0]
        for k in range(1, self.levels):
            mean = self.rhos[k - 1] * mean + self.surfaces[k].predict_mean(x_unit)[0]
        return mean

    def believed(self, x_unit: np.ndarray, y: np.ndarray) -> MultiFidelitySurface:
        """Conditioned on extra top-level values with every hyperparameter kept (the
        kriging believer of a batch)."""
        clone = MultiFidelitySurface.__new__(MultiFidelitySurface)
        clone.surfaces, clone.rhos = self.surfaces, self.rhos
        data = list(self._data)
        x_top, y_top = data[-1]
        data[-1] = (np.vstack([x_top, np.atleast_2d(x_unit)]), np.concatenate([y_top, np.ravel(y)]))
        clone._condition(data)
        return clone


def _solve_cholesky(lower: np.ndarray, b: np.ndarray) -> np.ndarray:
    return solve_triangular(lower.T, solve_triangular(lower, b, lower=True), lower=False)


def _fit_level(below: MultiFidelitySurface, x, y, floor, seed, restarts):
    """``rho`` and ``delta``'s surface of one level above ``below`` (module docstring)."""
    x = np.atleast_2d(np.asarray(x, float))
    y = np.asarray(y, float)
    m = below._recursive_mean(x)
    regressors = np.column_stack([np.ones_like(m), m])
    smooth = {"min_length_scale": DISCREPANCY_MIN_LENGTH_SCALE}
    rho = _generalised_rho(regressors, y, np.eye(len(y)) * max(np.var(y), 1e-12))
    delta = None
    for k in range(ROUNDS):
        last = k == ROUNDS - 1
        delta = Surface(
            x,
            y - rho * m,
            seed=seed,
            restarts=restarts if last else 0,
            min_noise_std=floor,
            **smooth,
        )
        if last:
            break
        covariance = delta.scale_**2 * delta.model.kernel_(x)
        updated = _generalised_rho(regressors, y, covariance)
        if abs(updated - rho) < 1e-3 * max(1.0, abs(rho)):
            rho = updated
            delta = Surface(
                x, y - rho * m, seed=seed, restarts=restarts, min_noise_std=floor, **smooth
            )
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
