"""The ask/tell shape every calibrator shares, and the observations it learns from."""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from orchestrator.calibrate.analysis import Analysis, analyse
from orchestrator.calibrate.region import Region
from orchestrator.calibrate.space import Space
from orchestrator.calibrate.surrogate import Surface, noise_floor
from orchestrator.errors import ConfigError
from orchestrator.workflow.targets import Target

log = logging.getLogger(__name__)

#: A measure that, when False, marks a point where the test did not flow (arching).
FLOW_MEASURE = "flowed"
#: The failure kind of a run told with a NaN, infinite or non-numeric targeted measure.
INVALID_MEASURE = "invalid_measure"
#: Complete runs a surface needs.
MIN_RUNS = 2


@dataclass(frozen=True)
class Observation:
    params: dict[str, float]
    measures: dict[str, Any] | None = None
    failed: str | None = None  # the failure kind, when the run failed

    @property
    def ok(self) -> bool:
        return self.failed is None and self.measures is not None


@dataclass
class Result:
    """What a calibration found; ``analysis`` holds the verdict and the feasible extents."""

    method: str
    analysis: Analysis
    runs: int
    failed: int
    stop_reason: str
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def verdict(self) -> str:
        return self.analysis.verdict

    @property
    def parameters(self) -> dict[str, float]:
        return self.analysis.best

    @property
    def probability(self) -> float:
        """That the answer has every measure's noise-free mean inside its band."""
        return self.analysis.probability

    @property
    def region(self) -> Region:
        """``contains(params)``, ``probability(params)``, ``extents``, ``level``."""
        return self.analysis.region

    def to_json(self) -> dict[str, Any]:
        return {
            "method": self.method,
            **self.analysis.to_json(),
            "runs": self.runs,
            "failed_runs": self.failed,
            "stop_reason": self.stop_reason,
            **self.extra,
        }


class Calibrator:
    """Ask for parameter sets, tell what they measured (or how they failed), get a result.

    ``level``: the in-band probability that defines the region (``calibration.
    region_level``). Every told run is one observation: repeats of a set enter the
    surfaces one by one, and their pooled scatter floors each surface's noise term.
    """

    method = "calibrator"

    def __init__(
        self,
        space: Space | Mapping,
        targets: Mapping[str, Target],
        *,
        weights: Mapping[str, float] | None = None,
        widen: float = 0.0,
        unique_extent: float = 0.2,
        level: float = 0.5,
        seed: int = 0,
    ):
        self.space = space if isinstance(space, Space) else Space.of(space)
        if not targets:
            raise ConfigError("targets: a calibration needs at least one target")
        if not 0.0 < level < 1.0:
            raise ConfigError(
                f"calibration.region_level: 0 < level < 1 must hold, got {level:g}",
                field="calibration.region_level",
            )
        self.targets = dict(targets)
        self.weights = dict(weights or {})
        self.widen = widen
        self.unique_extent = unique_extent
        self.level = level
        self.seed = seed
        self.observations: list[Observation] = []

    # --- telling ---------------------------------------------------------------------
    def tell(
        self,
        params: Mapping[str, float],
        measures: Mapping[str, Any] | None = None,
        *,
        failed: str | None = None,
    ) -> None:
        """Record one run. A targeted measure that is NaN, infinite or not a number makes
        the run a failure of kind ``invalid_measure``; a missing one, or a point outside
        the box, is refused with a ConfigError."""
        if (measures is None) == (failed is None):
            raise ConfigError("tell: give the measures or failed=<kind>, exactly one")
        point = self._checked_point(params)
        if measures is not None:
            missing = [m for m in self.targets if m not in measures]
            if missing:
                raise ConfigError(
                    f"tell: measures lack targeted {', '.join(missing)}; "
                    f"got {', '.join(measures) or 'none'}",
                    field="measures",
                )
            invalid = [m for m in self.targets if not _finite(measures[m])]
            if invalid:
                log.warning(
                    "tell: %s not a finite number at %s; told as a failed run",
                    ", ".join(f"{m}={measures[m]!r}" for m in invalid),
                    point,
                )
                measures, failed = None, INVALID_MEASURE
        self.observations.append(
            Observation(point, dict(measures) if measures is not None else None, failed)
        )

    def _checked_point(self, params: Mapping[str, float]) -> dict[str, float]:
        absent = [n for n in self.space.names if n not in params]
        if absent:
            raise ConfigError(
                f"tell: params lack free parameter(s) {', '.join(absent)}; "
                f"got {', '.join(params) or 'none'}",
                field="params",
            )
        point = {}
        for k, name in enumerate(self.space.names):
            value = params[name]
            low, high = self.space.low[k], self.space.high[k]
            slack = 1e-9 * (high - low)
            if not _finite(value) or not low - slack <= float(value) <= high + slack:
                raise ConfigError(
                    f"tell: {name}={value!r} is outside its range [{low:g}, {high:g}]",
                    field=f"params.{name}",
                )
            point[name] = float(value)
        return point

    # --- what the observations say ----------------------------------------------------
    def grouped(self) -> dict[tuple, list[Observation]]:
        """Observations by parameter set (repeats share a key)."""
        groups: dict[tuple, list[Observation]] = {}
        for obs in self.observations:
            key = tuple(obs.params[n] for n in self.space.names)
            groups.setdefault(key, []).append(obs)
        return groups

    def _values(self, group: list[Observation], name: str) -> list[float]:
        return [
            float(o.measures[name])
            for o in group
            if o.ok and bool(o.measures.get(FLOW_MEASURE, True))
        ]

    def measure_table(self, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Unit-cube points, mean and repeat std of one measure over the complete runs
        (points where the test did not flow are left out of flow-dependent fits)."""
        xs, means, stds = [], [], []
        for key, group in self.grouped().items():
            values = self._values(group, name)
            if values:
                xs.append(key)
                means.append(np.mean(values))
                stds.append(np.std(values, ddof=1) if len(values) > 1 else 0.0)
        unit = self.space.to_unit(np.array(xs)) if xs else np.empty((0, self.space.dim))
        return unit, np.array(means), np.array(stds)

    def measure_runs(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Unit-cube points and values of one measure, one row per complete run."""
        xs, ys = [], []
        for key, group in self.grouped().items():
            for value in self._values(group, name):
                xs.append(key)
                ys.append(value)
        unit = self.space.to_unit(np.array(xs)) if xs else np.empty((0, self.space.dim))
        return unit, np.array(ys)

    def repeat_scatter(self, name: str) -> tuple[float, int]:
        """The seed scatter of one measure pooled over the repeated sets
        (``sqrt(sum (n_j - 1) s_j^2 / sum (n_j - 1))``) and its degrees of freedom."""
        squares, dof = 0.0, 0
        for group in self.grouped().values():
            values = self._values(group, name)
            if len(values) > 1:
                squares += float(np.var(values, ddof=1)) * (len(values) - 1)
                dof += len(values) - 1
        return (math.sqrt(squares / dof) if dof else 0.0), dof

    def surfaces(self) -> dict[str, Surface]:
        """One fitted surface per targeted measure, refitted only after a new tell."""
        cached = getattr(self, "_surfaces", None)
        if cached is not None and cached[0] == len(self.observations):
            return cached[1]
        surfaces = {}
        for name in self.targets:
            unit, values = self.measure_runs(name)
            if len(values) < MIN_RUNS:
                raise ConfigError(
                    f"{name}: only {len(values)} complete run(s) of {self.runs} told; a "
                    f"calibration needs at least {MIN_RUNS} before it has a result"
                )
            floor = noise_floor(*self.repeat_scatter(name))
            surfaces[name] = Surface(unit, values, seed=self.seed, min_noise_std=floor)
        self._surfaces = (len(self.observations), surfaces)
        return surfaces

    def spread(self) -> dict[str, float]:
        """Seed scatter of each targeted measure: pooled over repeated sets, or without
        repeats the noise the surface fitted (``Surface.noise_std``)."""
        out = {}
        for name in self.targets:
            pooled, dof = self.repeat_scatter(name)
            out[name] = pooled if dof else self.surfaces()[name].noise_std
        return out

    def spread_report(self) -> dict[str, dict[str, Any]]:
        """Per measure: the seed scatter, where it comes from, and the fitted noise."""
        surfaces = self.surfaces()
        out = {}
        for name, target in self.targets.items():
            pooled, dof = self.repeat_scatter(name)
            fitted = surfaces[name].noise_std
            std = pooled if dof else fitted
            out[name] = {
                "std": std,
                "source": "repeats" if dof else "fitted",
                "dof": dof,
                "fitted_noise_std": fitted,
                "band": target.error,
                "std_over_band": std / target.error,
            }
        return out

    def blocked(self):
        """Where the test did not flow: nearest observed point did not flow; None if never."""
        flows = [
            (o.params, bool(o.measures[FLOW_MEASURE]))
            for o in self.observations
            if o.ok and FLOW_MEASURE in o.measures
        ]
        if not flows or all(flowed for _, flowed in flows):
            return None
        unit = self.space.to_unit([p for p, _ in flows])
        stopped = np.array([not flowed for _, flowed in flows])

        def mask(points: np.ndarray) -> np.ndarray:
            d = ((points[:, None, :] - unit[None, :, :]) ** 2).sum(axis=2)
            return stopped[np.argmin(d, axis=1)]

        return mask

    def analyse(self, surfaces: Mapping[str, Surface] | None = None, samples=None) -> Analysis:
        """The judge (``analysis.analyse``) on the current surfaces; cached per tell."""
        key = (len(self.observations), samples)
        cached = getattr(self, "_analysis", None)
        if surfaces is None and cached is not None and cached[0] == key:
            return cached[1]
        fitted = surfaces or self.surfaces()
        options = {} if samples is None else {"samples": samples}
        analysis = analyse(
            self.space,
            {name: s.predict_mean for name, s in fitted.items()},
            self.targets,
            weights=self.weights,
            spread=self.spread(),
            widen=self.widen,
            unique_extent=self.unique_extent,
            blocked=self.blocked(),
            level=self.level,
            seed=self.seed,
            scatter=self.spread(),
            **options,
        )
        if surfaces is None:
            self._analysis = (key, analysis)
        return analysis

    def result_extra(self) -> dict[str, Any]:
        return {"seed_spread": self.spread_report()}

    def loop_state(self) -> dict[str, Any]:
        """What the calibrator learned by asking, beyond its observations (JSON-able): a
        calibrator rebuilt from a state file (``statefile``) gets it back with
        ``restore_loop_state`` and asks as the one that never stopped would."""
        return {}

    def restore_loop_state(self, state: Mapping[str, Any]) -> None:
        """Take back what ``loop_state`` gave."""

    @property
    def runs(self) -> int:
        return len(self.observations)

    @property
    def failures(self) -> int:
        return sum(1 for o in self.observations if not o.ok)


def _finite(value: Any) -> bool:
    if isinstance(value, bool | np.bool_):
        return True
    try:
        return math.isfinite(float(value))
    except (TypeError, ValueError):
        return False
