"""GSMC: a Gaussian-process surrogate loop (chapter §1.9, Richter et al. 2019).

A space-filling Sobol start, one GP per measure (``surrogate.Surface``), and in every
round a batch of proposals that maximise an acquisition on the normalised cumulative
error ``C = sum_i w_i ((y_i - t_i) / e_i)^2``, sampled from the per-measure posteriors:
expected improvement over the best point so far (default) or a lower confidence bound.
A batch is built by the kriging believer: each proposal is added to the surfaces at its
predicted value before the next is chosen. Failed runs train a GP classifier of success
whose probability multiplies the acquisition, so the loop learns to avoid them; a run
that did not flow is a valid result of its own kind. The loop stops when the best
observed point has every measure inside its band and the largest expected improvement
is below ``improvement_tol``, or when the budget is spent.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping

import numpy as np
from scipy.stats import norm, qmc

from orchestrator.calibrate.base import Calibrator, Result
from orchestrator.calibrate.surrogate import believed
from orchestrator.errors import ConfigError

CANDIDATES = 2048
SAMPLES = 256
#: Proposals closer than this (unit cube) to a run or to each other are not made.
MIN_DISTANCE = 0.02


def initial_size(dim: int) -> int:
    """Sobol start: the power of two at or above ``2 (d + 1)`` (8 points for 2 parameters)."""
    return 2 ** math.ceil(math.log2(2 * (dim + 1)))


class GSMC(Calibrator):
    method = "gsmc"

    def __init__(
        self,
        space,
        targets,
        *,
        budget: int = 40,
        batch: int = 1,
        initial: int | None = None,
        acquisition: str = "ei",
        kappa: float = 2.0,
        improvement_tol: float = 0.05,
        seed: int = 0,
        **options,
    ):
        super().__init__(space, targets, seed=seed, **options)
        if acquisition not in ("ei", "lcb"):
            raise ConfigError(
                f"calibration.acquisition: {acquisition!r} is not known; use 'ei' or 'lcb'",
                field="calibration.acquisition",
            )
        if batch < 1 or budget < 2:
            raise ConfigError(
                f"calibration: batch >= 1 and budget >= 2 must hold, got batch={batch}, "
                f"budget={budget}",
                field="calibration.budget",
            )
        self.budget = budget
        self.batch = batch
        self.initial = min(initial or initial_size(self.space.dim), budget)
        self.acquisition = acquisition
        self.kappa = kappa
        self.improvement_tol = improvement_tol
        self.history: list[dict] = []
        self._pending: list[dict[str, float]] = []
        self._stop_reason: str | None = None

    # --- ask ---------------------------------------------------------------------------
    def ask(self, n: int | None = None) -> list[dict[str, float]]:
        """The next ``n`` (default ``batch``) distinct proposals; [] when the loop is done."""
        if self.done:
            return []
        told = self.runs
        if told < self.initial:
            start = qmc.Sobol(self.space.dim, scramble=True, seed=self.seed).random(self.initial)
            proposals = self.space.from_unit(start[told:])[: n or self.initial - told]
            return proposals
        q = min(n or self.batch, self.budget - told)
        proposals = self._propose(q)
        improvement = self.history[-1]["expected_improvement"]
        if self._best_in_band() and improvement < self.improvement_tol:
            self._stop_reason = (
                "every measure is inside its band at the best point and the expected "
                f"improvement {improvement:.3g} is below {self.improvement_tol:g}"
            )
            return []
        if not proposals:
            self._stop_reason = "no new point left to propose"
        return proposals

    def _propose(self, q: int) -> list[dict[str, float]]:
        surfaces = self.surfaces()
        observed = self.space.to_unit([o.params for o in self.observations])
        candidates = self._candidates(observed)
        success = self._success_probability(candidates)
        chosen: list[np.ndarray] = []
        best_value = self._best_cumulative(surfaces)
        improvement = 0.0
        for _ in range(q):
            if len(chosen):
                far = np.min(
                    np.linalg.norm(candidates[:, None] - np.array(chosen)[None], axis=2), axis=1
                )
                keep = far > MIN_DISTANCE
                candidates, success = candidates[keep], success[keep]
            if not len(candidates):
                break
            score, ei = self._score(surfaces, candidates, best_value)
            k = int(np.argmax(score * success))
            if not chosen:
                improvement = float(ei[k])
            x = candidates[k]
            chosen.append(x)
            surfaces = {
                name: believed(s, x[None], s.predict(x[None])[0]) for name, s in surfaces.items()
            }
        self.history.append(
            {
                "runs": self.runs,
                "best_cumulative_error": best_value,
                "expected_improvement": improvement,
                "p_in_band": self._p_in_band_best(),
            }
        )
        return self.space.from_unit(np.array(chosen)) if chosen else []

    def _candidates(self, observed: np.ndarray) -> np.ndarray:
        rng = np.random.default_rng(self.seed + self.runs)
        cloud = qmc.Sobol(self.space.dim, scramble=True, seed=rng).random(CANDIDATES)
        best = self.space.to_unit([self._best_observation().params])[0]
        local = np.clip(best + rng.normal(0.0, 0.05, (CANDIDATES // 4, self.space.dim)), 0, 1)
        candidates = np.vstack([cloud, local])
        distance = np.min(np.linalg.norm(candidates[:, None] - observed[None], axis=2), axis=1)
        return candidates[distance > MIN_DISTANCE]

    def _posterior_samples(self, surfaces, points) -> np.ndarray:
        """Samples of the cumulative error at ``points``: shape (SAMPLES, len(points))."""
        rng = np.random.default_rng(self.seed)
        total = np.zeros((SAMPLES, len(points)))
        for name, target in self.targets.items():
            mean, std = surfaces[name].predict(points)
            draws = mean + std * rng.standard_normal((SAMPLES, len(points)))
            total += self.weights.get(name, 1.0) * ((draws - target.value) / target.error) ** 2
        return total

    def _score(self, surfaces, points, best_value):
        samples = self._posterior_samples(surfaces, points)
        ei = np.maximum(best_value - samples, 0.0).mean(axis=0)
        if self.acquisition == "ei":
            return ei, ei
        lcb = samples.mean(axis=0) - self.kappa * samples.std(axis=0)
        return -lcb, ei

    def _success_probability(self, points: np.ndarray) -> np.ndarray:
        labels = np.array([o.ok for o in self.observations])
        if labels.all() or not labels.any():
            return np.ones(len(points))
        from sklearn.gaussian_process import GaussianProcessClassifier
        from sklearn.gaussian_process.kernels import Matern

        x = self.space.to_unit([o.params for o in self.observations])
        classifier = GaussianProcessClassifier(Matern(0.2, (0.02, 10.0), nu=2.5), random_state=0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            classifier.fit(x, labels)
        return classifier.predict_proba(points)[:, list(classifier.classes_).index(True)]

    # --- state -------------------------------------------------------------------------
    def _best_observation(self):
        complete = [o for o in self.observations if o.ok]
        if not complete:
            return self.observations[0]
        return min(complete, key=lambda o: self._cumulative(o.measures))

    def _cumulative(self, measures: Mapping[str, float]) -> float:
        return sum(
            self.weights.get(n, 1.0) * ((float(measures[n]) - t.value) / t.error) ** 2
            for n, t in self.targets.items()
        )

    def _best_cumulative(self, surfaces) -> float:
        """Least surrogate-mean cumulative error over the completed points (noise-robust)."""
        complete = [o for o in self.observations if o.ok]
        x = self.space.to_unit([o.params for o in complete])
        total = np.zeros(len(x))
        for name, target in self.targets.items():
            mean, _ = surfaces[name].predict(x)
            total += self.weights.get(name, 1.0) * ((mean - target.value) / target.error) ** 2
        return float(total.min())

    def _best_in_band(self) -> bool:
        best = self._best_observation()
        return best.ok and all(
            abs(float(best.measures[n]) - t.value) <= t.error for n, t in self.targets.items()
        )

    def _p_in_band_best(self) -> float:
        surfaces = self.surfaces()
        x = self.space.to_unit([self._best_observation().params])
        p = 1.0
        for name, t in self.targets.items():
            mean, std = surfaces[name].predict(x)
            s = max(float(std[0]), 1e-12)
            p *= float(
                norm.cdf((t.value + t.error - mean[0]) / s)
                - norm.cdf((t.value - t.error - mean[0]) / s)
            )
        return p

    @property
    def done(self) -> bool:
        return self.stop_reason is not None

    @property
    def stop_reason(self) -> str | None:
        if self._stop_reason:
            return self._stop_reason
        if self.runs >= self.budget:
            return f"budget of {self.budget} runs spent"
        return None

    def result(self) -> Result:
        analysis = self.analyse()
        best = self._best_observation()
        return Result(
            method=self.method,
            analysis=analysis,
            runs=self.runs,
            failed=self.failures,
            stop_reason=self.stop_reason or "stopped by the caller",
            extra={
                "best_observed": {"parameters": best.params, "measures": best.measures},
                "history": self.history,
            },
        )
