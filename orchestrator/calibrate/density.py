"""Particle density from a target bulk density (chapter §1.5.3, first stage of Figure 1.6).

The packing fraction of a poured bed barely depends on the particle density, so the
density that reproduces a target bulk density is ``rho_next = rho * target / measured``
(a fixed-point step that is exact for a constant packing fraction): one or two runs
suffice. The loop stops when the measured bulk density lies inside the target's error
band, or after ``max_runs`` runs.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from orchestrator.errors import ConfigError, SimulationError
from orchestrator.sweep.launcher import run_sweep
from orchestrator.workflow.load import load_workflow
from orchestrator.workflow.schema import Workflow

log = logging.getLogger(__name__)

KIND = "bulk_density"
MEASURE = "bulk_density_kg_m3"


@dataclass(frozen=True)
class DensityRun:
    density: float
    bulk_density: float
    packing_fraction: float
    run_id: str = ""


@dataclass
class DensitySolution:
    target: float
    error: float
    runs: list[DensityRun] = field(default_factory=list)

    @property
    def converged(self) -> bool:
        return bool(self.runs) and abs(self.runs[-1].bulk_density - self.target) <= self.error

    @property
    def density(self) -> float:
        """The particle density of the last run (the solution when converged)."""
        return self.runs[-1].density

    def to_json(self) -> dict[str, Any]:
        return {
            "density": self.density,
            "converged": self.converged,
            "target": self.target,
            "error": self.error,
            "runs": [asdict(r) for r in self.runs],
        }

    def describe(self) -> str:
        lines = [
            f"run {k + 1}: density={r.density:.6g} kg/m3 -> bulk density "
            f"{r.bulk_density:.6g} kg/m3 (packing {r.packing_fraction:.4f})"
            for k, r in enumerate(self.runs)
        ]
        verdict = "converged" if self.converged else "NOT converged"
        lines.append(
            f"{verdict}: density={self.density:.6g} kg/m3 for bulk density "
            f"{self.target:g} +- {self.error:g} kg/m3"
        )
        return "\n".join(lines)


def next_density(density: float, bulk_density: float, target: float) -> float:
    """The density that gives ``target`` if the packing fraction stays as measured."""
    if bulk_density <= 0:
        raise ConfigError(f"the measured bulk density must be positive, got {bulk_density:g}")
    return density * target / bulk_density


class DensitySolver:
    """The fixed-point density iteration as an ask/tell calibrator: ``ask`` proposes the
    next density (the same until told), ``tell`` records what its bulk-density run gave.
    Done when the last bulk density is inside ``target +- error`` or after ``max_runs``.
    """

    def __init__(
        self,
        start: float,
        target: float,
        error: float,
        *,
        max_runs: int = 4,
        bounds: tuple[float, float] | None = None,
    ):
        if max_runs < 1:
            raise ConfigError(f"--max-runs must be at least 1, got {max_runs}", field="max_runs")
        self.solution = DensitySolution(target=target, error=error)
        self.max_runs = max_runs
        self.bounds = bounds
        self._next = start

    @property
    def done(self) -> bool:
        return self.solution.converged or len(self.solution.runs) >= self.max_runs

    def ask(self) -> list[dict[str, float]]:
        return [] if self.done else [{"density": self._next}]

    def tell(self, run: DensityRun) -> None:
        self.solution.runs.append(run)
        log.info("density %.6g -> bulk density %.6g", run.density, run.bulk_density)
        if self.solution.converged:
            return
        density = next_density(run.density, run.bulk_density, self.solution.target)
        if self.bounds is not None:
            clipped = min(max(density, self.bounds[0]), self.bounds[1])
            if clipped != density:
                log.warning(
                    "density %.6g is outside parameters.density [%g, %g]; using %.6g",
                    density,
                    *self.bounds,
                    clipped,
                )
            density = clipped
        self._next = density


def solve_density(
    measure: Callable[[float], DensityRun],
    start: float,
    target: float,
    error: float,
    *,
    max_runs: int = 4,
    bounds: tuple[float, float] | None = None,
) -> DensitySolution:
    """Iterate ``measure(density)`` with fixed-point steps until inside ``target +- error``."""
    solver = DensitySolver(start, target, error, max_runs=max_runs, bounds=bounds)
    while points := solver.ask():
        solver.tell(measure(points[0]["density"]))
    return solver.solution


def calibrate_density(
    source: str | Path | dict,
    overrides: list[str] | None = None,
    experiment: str | None = None,
    out: Path | None = None,
    *,
    max_runs: int = 4,
) -> DensitySolution:
    """Find the particle density at which the workflow's bulk-density test meets its target.

    ``experiment`` names the bulk_density experiment (default: the only one with a
    ``bulk_density_kg_m3`` target). Runs go through the sweep into ``out`` (default: the
    workflow's output), so they are in its ledger and cached; a failed run raises
    SimulationError.
    """
    workflow = load_workflow(source, overrides)
    config = _density_experiment(workflow, experiment)
    target = config.targets[MEASURE]
    base = Path(out) if out is not None else workflow.output_dir
    bounds = workflow.parameters.get("density")

    def measure(density: float) -> DensityRun:
        report = run_sweep(
            workflow, out=base, points=[{"density": density}], experiments=[config.label]
        )
        (row,) = report.rows
        if row["status"] != "complete":
            raise SimulationError(
                row["failure_kind"] or "engine_error",
                f"bulk-density run at density {density:g} failed: {row['failure_reason']}",
                run_dir=str(base / row["run_dir"]),
            )
        return DensityRun(
            density=density,
            bulk_density=float(row["measures"][MEASURE]),
            packing_fraction=float(row["measures"]["packing_fraction"]),
            run_id=row["id"],
        )

    return solve_density(
        measure,
        workflow.material.density,
        target.value,
        target.error,
        max_runs=max_runs,
        bounds=(bounds.low, bounds.high) if bounds is not None else None,
    )


def _density_experiment(workflow: Workflow, label: str | None):
    if label is not None:
        config = workflow.experiment(label)
        if config.kind != KIND or MEASURE not in config.targets:
            raise ConfigError(
                f"--experiment {label}: the density solver needs a {KIND} experiment with a "
                f"{MEASURE} target, got kind {config.kind!r} with targets "
                f"{sorted(config.targets) or 'none'}",
                field="experiments",
            )
        return config
    candidates = [e for e in workflow.experiments if e.kind == KIND and MEASURE in e.targets]
    if len(candidates) != 1:
        raise ConfigError(
            f"the density solver needs exactly one {KIND} experiment with a {MEASURE} target "
            f"(or --experiment), found {len(candidates)}",
            field="experiments",
        )
    return candidates[0]
