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
from orchestrator.workflow.schema import Workflow, load_workflow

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
    if max_runs < 1:
        raise ConfigError(f"--max-runs must be at least 1, got {max_runs}", field="max_runs")
    solution = DensitySolution(target=target, error=error)
    density = start
    for _ in range(max_runs):
        run = measure(density)
        solution.runs.append(run)
        log.info("density %.6g -> bulk density %.6g", run.density, run.bulk_density)
        if solution.converged:
            break
        density = next_density(run.density, run.bulk_density, target)
        if bounds is not None:
            clipped = min(max(density, bounds[0]), bounds[1])
            if clipped != density:
                log.warning(
                    "density %.6g is outside parameters.density [%g, %g]; using %.6g",
                    density,
                    *bounds,
                    clipped,
                )
            density = clipped
    return solution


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
    ``bulk_density_kg_m3`` target). Runs go to ``out`` (default: the workflow's output)
    under ``runs/<run id>``; a failed run raises SimulationError.
    """
    from orchestrator.run.pipeline import execute
    from orchestrator.run.runspec import build_specs

    workflow = load_workflow(source, overrides)
    config = _density_experiment(workflow, experiment)
    target = config.targets[MEASURE]
    base = Path(out) if out is not None else workflow.output_dir
    bounds = workflow.parameters.get("density")

    def measure(density: float) -> DensityRun:
        spec = build_specs(workflow, values={"density": density}, experiments=[config.label])[0]
        result = execute(spec, base / "runs" / spec.run_id)
        if result.status != "complete":
            raise SimulationError(
                result.failure_kind or "engine_error",
                f"bulk-density run at density {density:g} failed: {result.failure_reason}",
                run_dir=result.run_dir,
            )
        return DensityRun(
            density=density,
            bulk_density=float(result.measures[MEASURE]),
            packing_fraction=float(result.measures["packing_fraction"]),
            run_id=result.run_id,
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
