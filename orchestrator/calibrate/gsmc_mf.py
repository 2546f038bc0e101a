"""Multi-fidelity GSMC: many cheap runs steer a few faithful ones (issue 17).

GSMC (``gsmc.py``) on ``multifidelity.MultiFidelitySurface``s: the levels (rungs) are
named cheapest first, the last being the one the answer is for, each with a cost per
run. The answer, region and verdict are the faithful level's: ``analysis.analyse`` on
the multi-fidelity surfaces' top level.

Start: a scrambled Sobol design of ``2 initial_size(d)`` sets at the cheapest level,
with its first ``max(d + 1, initial_size(d) / 2)`` sets also at the faithful level
(nested, as the recursive co-kriging wants; a middle level gets a geometric share).

Each round the point comes from GSMC's acquisition on the faithful surfaces (noisy
expected improvement, ``acquire.propose``); its level is the one whose run there would
shrink the faithful mean's posterior variance at that point most per unit cost
(summed over measures in band half-widths: a level-``k`` run there removes
``c_k^2 / (v_k + s_k^2)``, with ``c_k`` the posterior covariance of the faithful mean
with level ``k``'s, ``v_k`` the latter's variance and ``s_k`` its scatter). The faithful
level is never starved: after ``FAITHFUL_EVERY`` proposals without it, the next runs
there.

The stop is GSMC's (probability >= ``confidence``, ``precision``, settled) on the
multi-fidelity surfaces, and in addition confirmed: some faithful run lies within
``confirm`` (unit box) of the answer. When the rest holds but no faithful run does, a
faithful run at the answer is asked. ``budget_cost`` counts cost in faithful-run
equivalents (each level's cost per run over the faithful one's).

Interface: ``ask()`` returns the parameter sets as GSMC's does and sets
``asked_levels``, the level name of each, in the same order; run each at its level
and ``tell(params, measures, level=name)`` (``cost=`` the run's measured cost, in the
unit of ``costs``, updates that level's cost per run to the mean measured).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from scipy.stats import qmc

from orchestrator.calibrate.base import MIN_RUNS, Calibrator
from orchestrator.calibrate.gsmc import GSMC, initial_size
from orchestrator.calibrate.multifidelity import MultiFidelitySurface
from orchestrator.calibrate.surrogate import noise_floor
from orchestrator.errors import ConfigError

#: Proposals in a row without a faithful run, after which the next one is faithful.
FAITHFUL_EVERY = 4
#: A faithful run this close to the answer (unit box) confirms it.
CONFIRM = 0.05


class MultiFidelityGSMC(GSMC):
    """``levels``: names, cheapest first; ``costs``: cost per run of each (any unit,
    e.g. particle-steps; a sequence parallel to ``levels`` or a mapping by name);
    ``budget_cost``: in faithful-run equivalents; ``restarts``: of each GP fit's
    optimiser. Other options as ``GSMC``'s (its run ``budget`` is not used)."""

    method = "gsmc_mf"

    def __init__(
        self,
        space,
        targets,
        *,
        levels: Sequence[str],
        costs: Sequence[float] | Mapping[str, float],
        budget_cost: float = 30.0,
        cheap_initial: int | None = None,
        faithful_initial: int | None = None,
        confirm: float = CONFIRM,
        restarts: int = 2,
        **options,
    ):
        levels = [str(name) for name in levels]
        if len(levels) < 2 or len(set(levels)) != len(levels):
            raise ConfigError(
                f"calibration.fidelities: at least two distinct level names, got {levels}",
                field="calibration.fidelities",
            )
        if isinstance(costs, Mapping):
            missing = [n for n in levels if n not in costs]
            if missing:
                raise ConfigError(
                    f"calibration.fidelities.{missing[0]}.cost: no cost for level "
                    f"{missing[0]!r}; levels: {', '.join(levels)}",
                    field=f"calibration.fidelities.{missing[0]}.cost",
                )
            costs = [costs[n] for n in levels]
        costs = [float(c) for c in costs]
        if len(costs) != len(levels) or not all(c > 0 and math.isfinite(c) for c in costs):
            raise ConfigError(
                f"calibration.fidelities: one positive cost per level, got {costs} for {levels}",
                field="calibration.fidelities",
            )
        if not budget_cost > 0:
            raise ConfigError(
                f"calibration.budget_cost: faithful-run equivalents > 0, got {budget_cost:g}",
                field="calibration.budget_cost",
            )
        super().__init__(space, targets, budget=10**9, **options)
        self.levels = levels
        self.budget_cost = float(budget_cost)
        self.confirm = confirm
        self.restarts = restarts
        self._costs = costs
        self.observation_levels: list[int] = []
        self.observation_costs: list[float | None] = []
        self.asked_levels: list[str] = []
        dim = self.space.dim
        top = faithful_initial or max(dim + 1, initial_size(dim) // 2)
        bottom = max(top, cheap_initial or 2 * initial_size(dim))
        share = np.geomspace(bottom, top, len(levels))
        self.initial_sizes = [round(float(s)) for s in share]
        self._since_faithful = 0

    # --- costs ---------------------------------------------------------------------------
    def cost_per_run(self, level: int) -> float:
        """The level's cost per run: the mean measured, else the one given."""
        measured = [
            c
            for c, k in zip(self.observation_costs, self.observation_levels, strict=True)
            if k == level and c is not None
        ]
        return float(np.mean(measured)) if measured else self._costs[level]

    def relative_costs(self) -> list[float]:
        """Each level's cost per run in faithful-run equivalents."""
        top = self.cost_per_run(len(self.levels) - 1)
        return [self.cost_per_run(k) / top for k in range(len(self.levels))]

    def runs_per_level(self) -> dict[str, int]:
        return {n: self.observation_levels.count(k) for k, n in enumerate(self.levels)}

    @property
    def spent_cost(self) -> float:
        """The cost told so far, in faithful-run equivalents."""
        relative = self.relative_costs()
        return float(sum(relative[k] for k in self.observation_levels))

    # --- tell / ask ----------------------------------------------------------------------
    def level_index(self, level: str) -> int:
        if level not in self.levels:
            raise ConfigError(
                f"tell: level={level!r} is not a level of this calibration; levels: "
                f"{', '.join(self.levels)}",
                field="level",
            )
        return self.levels.index(level)

    def tell(self, params, measures=None, *, failed=None, level=None, cost=None) -> None:
        """Record one run at ``level`` (a name of ``levels``; required). ``cost``: the
        run's measured cost, in the unit of ``costs``."""
        k = self.level_index(level)
        if cost is not None and not (math.isfinite(float(cost)) and float(cost) > 0):
            raise ConfigError(f"tell: cost={cost!r} must be a positive number", field="cost")
        Calibrator.tell(self, params, measures, failed=failed)
        self.observation_levels.append(k)
        self.observation_costs.append(None if cost is None else float(cost))
        x = self.space.to_unit([self.observations[-1].params])[0]
        for entry in self._pending:
            if entry[3] == k and entry[2] > 0 and np.allclose(entry[0], x, rtol=0, atol=1e-9):
                entry[2] -= 1
                break
        self._pending = [e for e in self._pending if e[2] > 0]

    def ask(self, n: int | None = None) -> list[dict[str, float]]:
        """The next sets to run, each ``repeats`` times, with ``asked_levels`` saying
        the level of each; the same again while some of their runs are untold; []
        when done."""
        if self._pending:
            return self._asked()
        if self.done:
            return self._asked()
        start = self._start_design()
        if start:
            return self._hold(start)
        if self.spent_cost >= self.budget_cost:
            self._stop_reason = (
                f"budget of {self.budget_cost:g} faithful-run equivalents spent "
                f"({self.spent_cost:.2f})"
            )
            return self._asked()
        analysis = self.analyse()
        row = self._round(analysis)
        answer = np.array(row["answer"])
        confirmed = self._confirmed(answer)
        row["confirmed"] = confirmed
        if self._settled(row) and confirmed:
            self._stop_reason = (
                f"the faithful answer has every measure inside its band with probability "
                f"{row['p_in_band']:.3f} >= {self.confidence:g}, its measures are known to "
                f"{row['precision']:.2f} <= {self.precision:g} of a band's half-width, over "
                f"the last round it moved {row['moved']:.3g} and the region's extents "
                f"{row['extents_moved']:.3g} of the unit box (< {self.settle:g}), and a "
                f"faithful run lies within {self.confirm:g} of it"
            )
            self.history.append(row)
            return self._asked()
        surfaces = self.surfaces()
        top = len(self.levels) - 1
        stopping = (
            row["p_in_band"] >= self.confidence
            and row["precision"] <= self.precision
            and row["moved"] < self.settle
        )
        if stopping and not confirmed:
            points, levels = answer[None], [top]
            row.update(mode="confirm", expected_improvement=0.0, repeats_proposed=0)
        else:
            points = self._propose(surfaces, answer, n or self.batch, row).points
            levels = [self.choose_level(x, surfaces) for x in points]
        row["levels_proposed"] = [self.levels[k] for k in levels]
        self.history.append(row)
        if not len(points):
            self._stop_reason = "no new point left to propose"
            return self._asked()
        return self._hold(list(zip(self.space.from_unit(points), levels, strict=True)))

    def loop_state(self) -> dict:
        """The rounds, and how many proposals in a row skipped the faithful level."""
        return {**super().loop_state(), "since_faithful": self._since_faithful}

    def restore_loop_state(self, state) -> None:
        super().restore_loop_state(state)
        self._since_faithful = int(state.get("since_faithful", 0))

    def choose_level(self, x_unit: np.ndarray, surfaces=None) -> int:
        """The level whose run at ``x_unit`` shrinks the faithful posterior variance
        most per unit cost (module docstring); the faithful one when it was skipped
        ``FAITHFUL_EVERY`` times in a row."""
        top = len(self.levels) - 1
        if self._since_faithful >= FAITHFUL_EVERY:
            self._since_faithful = 0
            return top
        gains = self.variance_reduction(x_unit, surfaces)
        relative = self.relative_costs()
        level = int(np.argmax([g / c for g, c in zip(gains, relative, strict=True)]))
        self._since_faithful = 0 if level == top else self._since_faithful + 1
        return level

    def variance_reduction(self, x_unit: np.ndarray, surfaces=None) -> list[float]:
        """Per level, how much one run of it at ``x_unit`` would shrink the faithful
        mean's posterior variance there, summed over measures in squared half-widths
        (``MultiFidelitySurface.variance_reduction``)."""
        surfaces = surfaces or self.surfaces()
        x = np.atleast_2d(x_unit)
        gains = np.zeros(len(self.levels))
        for name, target in self.targets.items():
            gains += surfaces[name].variance_reduction(x)[:, 0] / target.error**2
        return gains.tolist()

    def _confirmed(self, answer: np.ndarray) -> bool:
        top = len(self.levels) - 1
        faithful = [
            o.params
            for o, k in zip(self.observations, self.observation_levels, strict=True)
            if k == top and o.ok
        ]
        if not faithful:
            return False
        distance = np.linalg.norm(self.space.to_unit(faithful) - answer, axis=1)
        return bool(distance.min() <= self.confirm)

    def _start_design(self) -> list[tuple[dict[str, float], int]]:
        """The start's sets not yet told at their level (module docstring)."""
        size = self.initial_sizes[0]
        if getattr(self, "_started", False):
            return []
        unit = qmc.Sobol(self.space.dim, scramble=True, seed=self.seed).random(size)
        points = self.space.from_unit(unit)
        todo = []
        for k, count in enumerate(self.initial_sizes):
            told = {tuple(np.round(key, 12)) for key in self.grouped_at(k)}
            for p in points[:count]:
                if tuple(np.round([p[m] for m in self.space.names], 12)) not in told:
                    todo.append((p, k))
        if not todo:
            self._started = True
        return todo

    def _hold(self, asked: list[tuple[dict[str, float], int]]) -> list[dict[str, float]]:
        units = self.space.to_unit([p for p, _ in asked]) if asked else []
        self._pending = [[u, p, self.repeats, k] for u, (p, k) in zip(units, asked, strict=True)]
        return self._asked()

    def _asked(self) -> list[dict[str, float]]:
        self.asked_levels = [self.levels[e[3]] for e in self._pending]
        return [dict(e[1]) for e in self._pending]

    # --- what the observations say, per level ---------------------------------------------
    def at_level(self, level: int) -> Calibrator:
        """A plain calibrator holding only the level's observations (its tables)."""
        view = Calibrator(self.space, self.targets, seed=self.seed)
        view.observations = [
            o for o, k in zip(self.observations, self.observation_levels, strict=True) if k == level
        ]
        return view

    def grouped_at(self, level: int) -> dict[tuple, list]:
        return self.at_level(level).grouped()

    def grouped(self) -> dict[tuple, list]:
        """The faithful level's observations by parameter set (so the seed scatter,
        spread and tables inherited from ``Calibrator`` are the faithful level's)."""
        return self.grouped_at(len(self.levels) - 1)

    def surfaces(self) -> dict[str, MultiFidelitySurface]:
        """One multi-fidelity surface per targeted measure, each level floored by its
        own pooled repeat scatter; refitted only after a new tell."""
        cached = getattr(self, "_surfaces", None)
        if cached is not None and cached[0] == len(self.observations):
            return cached[1]
        views = [self.at_level(k) for k in range(len(self.levels))]
        surfaces = {}
        fitted = getattr(self, "_fitted", {})
        for name in self.targets:
            data, floors = [], []
            for level, view in zip(self.levels, views, strict=True):
                unit, values = view.measure_runs(name)
                if len(values) < MIN_RUNS:
                    raise ConfigError(
                        f"{name}: only {len(values)} complete run(s) at level {level!r}; a "
                        f"multi-fidelity calibration needs at least {MIN_RUNS} at every level"
                    )
                data.append((unit, values))
                floors.append(noise_floor(*view.repeat_scatter(name)))
            keys = [(u.tobytes(), v.tobytes(), f) for (u, v), f in zip(data, floors, strict=True)]
            reuse = None
            if name in fitted:
                before, old_keys = fitted[name]
                same = 0
                while same < len(keys) and keys[same] == old_keys[same]:
                    same += 1
                reuse = (before, same)
            surfaces[name] = MultiFidelitySurface(
                data, min_noise_stds=floors, seed=self.seed, restarts=self.restarts, reuse=reuse
            )
            fitted[name] = (surfaces[name], keys)
        self._fitted = fitted
        self._surfaces = (len(self.observations), surfaces)
        return surfaces

    # --- the stop and the result ---------------------------------------------------------
    def _round(self, analysis) -> dict:
        row = super()._round(analysis)
        row["cost"] = self.spent_cost
        row["runs_per_level"] = self.runs_per_level()
        return row

    @property
    def stop_reason(self) -> str | None:
        if self._stop_reason:
            return self._stop_reason
        return None

    def answer_runs(self) -> list:
        """The best observed set is chosen from the faithful rung's complete runs."""
        top = len(self.levels) - 1
        return [
            o
            for o, k in zip(self.observations, self.observation_levels, strict=True)
            if k == top and o.ok
        ]

    def result_extra(self) -> dict:
        runs = self.runs_per_level()
        relative = self.relative_costs()
        return {
            "levels": list(self.levels),
            "runs_per_level": runs,
            "cost_per_run": {n: self.cost_per_run(k) for k, n in enumerate(self.levels)},
            "cost_per_level": {n: runs[n] * relative[k] for k, n in enumerate(self.levels)},
            "cost": self.spent_cost,
            "budget_cost": self.budget_cost,
            "rho": {name: list(s.rho) for name, s in self.surfaces().items()},
            **super().result_extra(),
        }
