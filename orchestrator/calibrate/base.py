"""The ask/tell shape every calibrator shares, and the observations it learns from."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from orchestrator.calibrate.analysis import Analysis, analyse
from orchestrator.calibrate.space import Space
from orchestrator.calibrate.surrogate import Surface
from orchestrator.errors import ConfigError
from orchestrator.workflow.schema import Target

#: A measure that, when False, marks a point where the test did not flow (arching).
FLOW_MEASURE = "flowed"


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
    """Ask for parameter sets, tell what they measured (or how they failed), get a result."""

    method = "calibrator"

    def __init__(
        self,
        space: Space | Mapping,
        targets: Mapping[str, Target],
        *,
        weights: Mapping[str, float] | None = None,
        widen: float = 0.0,
        unique_extent: float = 0.2,
        seed: int = 0,
    ):
        self.space = space if isinstance(space, Space) else Space.of(space)
        if not targets:
            raise ConfigError("targets: a calibration needs at least one target")
        self.targets = dict(targets)
        self.weights = dict(weights or {})
        self.widen = widen
        self.unique_extent = unique_extent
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
        if (measures is None) == (failed is None):
            raise ConfigError("tell: give the measures or failed=<kind>, exactly one")
        absent = [n for n in self.space.names if n not in params]
        if absent:
            raise ConfigError(
                f"tell: params lack free parameter(s) {', '.join(absent)}; "
                f"got {', '.join(params) or 'none'}",
                field="params",
            )
        point = {name: float(params[name]) for name in self.space.names}
        if measures is not None:
            missing = [m for m in self.targets if m not in measures]
            if missing:
                raise ConfigError(
                    f"tell: measures lack targeted {', '.join(missing)}; "
                    f"got {', '.join(measures) or 'none'}",
                    field="measures",
                )
        self.observations.append(
            Observation(point, dict(measures) if measures is not None else None, failed)
        )

    # --- what the observations say ----------------------------------------------------
    def grouped(self) -> dict[tuple, list[Observation]]:
        """Observations by parameter set (repeats share a key)."""
        groups: dict[tuple, list[Observation]] = {}
        for obs in self.observations:
            key = tuple(obs.params[n] for n in self.space.names)
            groups.setdefault(key, []).append(obs)
        return groups

    def measure_table(self, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Unit-cube points, mean and repeat std of one measure over the complete runs
        (points where the test did not flow are left out of flow-dependent fits)."""
        xs, means, stds = [], [], []
        for key, group in self.grouped().items():
            values = [
                float(o.measures[name])
                for o in group
                if o.ok and bool(o.measures.get(FLOW_MEASURE, True))
            ]
            if values:
                xs.append(key)
                means.append(np.mean(values))
                stds.append(np.std(values, ddof=1) if len(values) > 1 else 0.0)
        unit = self.space.to_unit(np.array(xs)) if xs else np.empty((0, self.space.dim))
        return unit, np.array(means), np.array(stds)

    def surfaces(self) -> dict[str, Surface]:
        """One fitted surface per targeted measure, refitted only after a new tell."""
        cached = getattr(self, "_surfaces", None)
        if cached is not None and cached[0] == len(self.observations):
            return cached[1]
        surfaces = {}
        for name in self.targets:
            unit, mean, _ = self.measure_table(name)
            if len(mean) < 2:
                raise ValueError(
                    f"{name}: only {len(mean)} complete run(s); a surface needs at least 2"
                )
            surfaces[name] = Surface(unit, mean, seed=self.seed)
        self._surfaces = (len(self.observations), surfaces)
        return surfaces

    def spread(self) -> dict[str, float]:
        """Scatter of each targeted measure: the mean standard deviation over repeated
        seeds, or without repeats the noise the surface fitted (``Surface.noise_std``)."""
        out = {}
        for name in self.targets:
            _, _, std = self.measure_table(name)
            repeated = std[std > 0]
            if len(repeated):
                out[name] = float(repeated.mean())
            else:
                out[name] = self.surfaces()[name].noise_std if len(std) >= 2 else 0.0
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

    def analyse(self, surfaces: Mapping[str, Surface] | None = None) -> Analysis:
        surfaces = surfaces or self.surfaces()
        return analyse(
            self.space,
            {name: s.predict for name, s in surfaces.items()},
            self.targets,
            weights=self.weights,
            spread=self.spread(),
            widen=self.widen,
            unique_extent=self.unique_extent,
            blocked=self.blocked(),
            noise={name: s.noise_std for name, s in surfaces.items()},
        )

    @property
    def runs(self) -> int:
        return len(self.observations)

    @property
    def failures(self) -> int:
        return sum(1 for o in self.observations if not o.ok)
