"""GSMC: a Gaussian-process surrogate loop (chapter §1.9, Richter et al. 2019).

A space-filling Sobol start, one GP per measure (``surrogate.Surface``, every run one
observation), and in every round a batch of proposals (``acquire.propose``: noisy
expected improvement on the cumulative error, repeats of a set allowed, failures
learned by a classifier, exploration by uncertainty when the improvement is flat).

Each proposed set is run ``repeats`` times: it stays asked (``ask`` returns it again,
unchanged) until that many runs of it have been told, so ``ask`` is idempotent until
told. ``budget`` counts runs, repeats included.

The loop stops when the answer's probability of having every measure inside its band
(``analysis``) reaches ``confidence``, the answer is known to ``precision`` (every
measure's posterior std of the mean there at most that share of its band's half-width)
and the region has stopped moving (over the last round the answer moved less than
``settle`` of the unit box, and no extent by more), or when the budget is spent.

Why ``precision``: under scatter as large as the band, the probability reaches 0.9 after
10-16 runs with the answer anywhere in the band (median 0.03 of the box from the truth
on bench/noise.py's problems); asking that the answer's measures be known to a quarter
of a band spends 20-30 runs there and halves that distance. Without scatter the
posterior is tight at once, and the stop comes as early as before.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.stats import qmc

from orchestrator.calibrate import acquire
from orchestrator.calibrate.base import Calibrator, Result
from orchestrator.calibrate.objective import cumulative_error
from orchestrator.errors import ConfigError


def initial_size(dim: int) -> int:
    """Sobol start: the power of two at or above ``2 (d + 1)`` (8 points for 2 parameters)."""
    return 2 ** math.ceil(math.log2(2 * (dim + 1)))


class GSMC(Calibrator):
    """``improvement_tol`` is accepted for old workflows and no longer used: the stop is
    in probability (``confidence``)."""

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
        repeats: int = 1,
        confidence: float = 0.9,
        precision: float = 0.25,
        settle: float = 0.02,
        map_region: bool = True,
        seed: int = 0,
        **options,
    ):
        super().__init__(space, targets, seed=seed, **options)
        if acquisition not in ("ei", "lcb"):
            raise ConfigError(
                f"calibration.acquisition: {acquisition!r} is not known; use 'ei' or 'lcb'",
                field="calibration.acquisition",
            )
        if batch < 1 or budget < 2 or repeats < 1:
            raise ConfigError(
                f"calibration: batch >= 1, repeats >= 1 and budget >= 2 must hold, got "
                f"batch={batch}, repeats={repeats}, budget={budget}",
                field="calibration.budget",
            )
        if not 0.0 < confidence < 1.0:
            raise ConfigError(
                f"calibration.confidence: 0 < confidence < 1 must hold, got {confidence:g}",
                field="calibration.confidence",
            )
        if precision <= 0.0:
            raise ConfigError(
                f"calibration.precision: a share of the band's half-width > 0, got {precision:g}",
                field="calibration.precision",
            )
        self.budget = budget
        self.batch = batch
        self.repeats = repeats
        self.initial = max(1, min(initial or initial_size(self.space.dim), budget // repeats))
        self.acquisition = acquisition
        self.kappa = kappa
        self.improvement_tol = improvement_tol
        self.confidence = confidence
        self.precision = precision
        self.settle = settle
        self.map_region = map_region
        self.history: list[dict] = []
        self._pending: list[list] = []  # [unit point, params, runs still to tell]
        self._stop_reason: str | None = None

    # --- tell / ask ----------------------------------------------------------------------
    def tell(self, params, measures=None, *, failed=None) -> None:
        super().tell(params, measures, failed=failed)
        x = self.space.to_unit([self.observations[-1].params])[0]
        for entry in self._pending:
            if entry[2] > 0 and np.allclose(entry[0], x, rtol=0.0, atol=1e-9):
                entry[2] -= 1
                break
        self._pending = [e for e in self._pending if e[2] > 0]

    def ask(self, n: int | None = None) -> list[dict[str, float]]:
        """The next ``n`` (default ``batch``) distinct sets to run, each ``repeats`` times;
        the same sets again while some of their runs are untold; [] when done."""
        if self._pending:
            return [dict(e[1]) for e in self._pending]
        if self.done:
            return []
        if len(self.grouped()) < self.initial:
            start = qmc.Sobol(self.space.dim, scramble=True, seed=self.seed).random(self.initial)
            told = {tuple(np.round(k, 12)) for k in self.grouped()}
            fresh = [
                p
                for p in self.space.from_unit(start)
                if tuple(np.round([p[m] for m in self.space.names], 12)) not in told
            ]
            return self._hold(fresh[: n or len(fresh)])
        q = min(n or self.batch, (self.budget - self.runs) // self.repeats)
        if q < 1:
            self._stop_reason = (
                f"budget of {self.budget} runs spent ({self.budget - self.runs} left, "
                f"fewer than the {self.repeats} repeats of a set)"
            )
            return []
        analysis = self.analyse()
        row = self._round(analysis)
        if self._settled(row):
            self._stop_reason = (
                f"the answer has every measure inside its band with probability "
                f"{row['p_in_band']:.3f} >= {self.confidence:g}, its measures are known to "
                f"{row['precision']:.2f} <= {self.precision:g} of a band's half-width, and "
                f"over the last round it moved {row['moved']:.3g} and the region's extents "
                f"{row['extents_moved']:.3g} of the unit box (< {self.settle:g})"
            )
            self.history.append(row)
            return []
        proposal = self._propose(self.surfaces(), self.space.to_unit([analysis.best])[0], q, row)
        self.history.append(row)
        if not len(proposal.points):
            self._stop_reason = "no new point left to propose"
            return []
        return self._hold(self.space.from_unit(proposal.points))

    def _propose(self, surfaces, centre: np.ndarray, q: int, row: dict) -> acquire.Proposal:
        """The acquisition's ``q`` points around ``centre`` given every run so far; what it
        chose and why goes into the round's history ``row``."""
        observed = self.space.to_unit([o.params for o in self.observations])
        ok = np.array([o.ok for o in self.observations])
        proposal = acquire.propose(
            surfaces,
            self.targets,
            self.weights,
            observed=observed,
            ok=ok,
            complete=observed[ok],
            centre=centre,
            q=q,
            rng=np.random.default_rng([self.seed, self.runs]),
            acquisition=self.acquisition,
            kappa=self.kappa,
            map_region=self._mapping(q, row),
        )
        row.update(
            expected_improvement=proposal.improvement,
            mode=proposal.mode,
            repeats_proposed=proposal.repeats,
        )
        return proposal

    def loop_state(self) -> dict:
        """The rounds so far: the stop compares each round with the one before."""
        return {"history": self.history}

    def restore_loop_state(self, state) -> None:
        """The rounds, and the reason it stopped when one is given (a saved result)."""
        self.history = [dict(row) for row in state.get("history", [])]
        self._stop_reason = state.get("stop_reason") or self._stop_reason

    def _mapping(self, q: int, row: dict) -> int:
        """How many of ``q`` proposals map the region (``acquire``): half while the
        verdict is ambiguous (with one proposal a round, every other round), else none;
        none at all with ``map_region=False`` (the benchmarks' baseline)."""
        if not self.map_region or row.get("verdict") != "ambiguous":
            return 0
        return (q + len(self.history) % 2) // 2

    def _hold(self, points: list[dict[str, float]]) -> list[dict[str, float]]:
        units = self.space.to_unit(points) if points else []
        self._pending = [[u, p, self.repeats] for u, p in zip(units, points, strict=True)]
        return [dict(p) for p in points]

    # --- the stop ------------------------------------------------------------------------
    def _round(self, analysis) -> dict:
        region = analysis.region
        return {
            "runs": self.runs,
            "answer": self.space.to_unit([analysis.best])[0].tolist(),
            "p_in_band": analysis.probability,
            "precision": analysis.precision,
            "verdict": analysis.verdict,
            "extents": {k: list(v) for k, v in region.extents.items()},
            "best_cumulative_error": analysis.cumulative_error,
            "expected_improvement": 0.0,
            "moved": math.inf,
            "extents_moved": math.inf,
        }

    def _settled(self, row: dict) -> bool:
        if self.history:
            previous = self.history[-1]
            row["moved"] = float(
                np.max(np.abs(np.array(row["answer"]) - np.array(previous["answer"])))
            )
            row["extents_moved"] = self._extents_moved(previous["extents"], row["extents"])
        return (
            row["p_in_band"] >= self.confidence
            and row["precision"] <= self.precision
            and row["moved"] < self.settle
            and row["extents_moved"] < self.settle
        )

    def _extents_moved(self, before: dict, after: dict) -> float:
        if not before or not after:
            return math.inf
        moved = 0.0
        for k, name in enumerate(self.space.names):
            change = np.abs(np.array(after[name]) - np.array(before[name])) / self.space.span[k]
            moved = max(moved, float(change.max()))
        return moved

    @property
    def done(self) -> bool:
        return not self._pending and self.stop_reason is not None

    @property
    def stop_reason(self) -> str | None:
        if self._stop_reason:
            return self._stop_reason
        if self.runs >= self.budget:
            return f"budget of {self.budget} runs spent"
        return None

    def answer_runs(self) -> list:
        """The runs the best observed set is chosen from: every complete one."""
        return [o for o in self.observations if o.ok]

    def result(self) -> Result:
        analysis = self.analyse()
        best = min(
            self.answer_runs(),
            key=lambda o: cumulative_error(o.measures, self.targets, self.weights),
        )
        reason = self.stop_reason or "stopped by the caller"
        if not self._stop_reason:
            reason += f" (the answer is in every band with probability {analysis.probability:.3f})"
        return Result(
            method=self.method,
            analysis=analysis,
            runs=self.runs,
            failed=self.failures,
            stop_reason=reason,
            extra={
                "best_observed": {"parameters": best.params, "measures": best.measures},
                "history": self.history,
                "repeats": self.repeats,
                "confidence": self.confidence,
                "precision": self.precision,
                **self.result_extra(),
            },
        )
