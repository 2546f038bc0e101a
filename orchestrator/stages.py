"""The staged calibration procedure (chapter Figure 1.6): density, direct measurements,
bulk friction, validation, each stage fixing what it found for the stages after it.

Every stage runs in ``OUT/stages/<name>/`` with a workflow of its own: the stage's
experiments only, its free parameters only, and the values of earlier stages fixed.
A finished stage writes ``stage.json`` stamped with the content hash of that workflow,
so a rerun after a crash skips finished stages whose inputs did not change and resumes
the unfinished one from its ledger.
"""

from __future__ import annotations

import json
import logging
import threading
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from orchestrator.calibrate.density import calibrate_density
from orchestrator.calibrate.loop import calibrate
from orchestrator.calibrate.objective import compare
from orchestrator.errors import ConfigError
from orchestrator.fidelity.judge import SeedValues, Spread
from orchestrator.layout import STAGE_FILE, STAGES_DIR, STAGES_SUMMARY, WORKFLOW_COPY
from orchestrator.report.calibration_plots import calibration_figures
from orchestrator.run.runspec import content_id
from orchestrator.sweep.launcher import run_sweep
from orchestrator.sweep.results import failure_summary
from orchestrator.workflow.configs import StageConfig
from orchestrator.workflow.load import load_workflow
from orchestrator.workflow.schema import Workflow

log = logging.getLogger(__name__)


@dataclass
class StageResult:
    name: str
    method: str
    verdict: str
    values: dict[str, float]  # what this stage calibrated or assigned
    fixed: dict[str, float]  # what earlier stages had fixed when it ran
    details: dict[str, Any] = field(default_factory=dict)
    out_dir: str = ""
    #: Wall time of the run that finished the stage (a resumed stage: since the resume).
    wall_s: float | None = None

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


@dataclass
class StagedCalibration:
    out_dir: Path
    stages: list[StageResult]
    final: dict[str, float]
    stopped_at: str | None = None
    message: str = ""

    @property
    def ok(self) -> bool:
        return self.stopped_at is None

    def to_json(self) -> dict[str, Any]:
        return {
            "out_dir": str(self.out_dir),
            "final_parameters": self.final,
            "stopped_at": self.stopped_at,
            "message": self.message,
            "stages": [s.to_json() for s in self.stages],
        }


def stage_workflow(workflow: Workflow, stage: StageConfig, fixed: dict[str, float]) -> Workflow:
    """The workflow one stage runs: its experiments, its free parameters, earlier values."""
    data = workflow.model_dump(mode="json", exclude_unset=True)
    data.pop("stages", None)
    data.pop("design", None)
    data["experiments"] = [
        e
        for e, config in zip(data["experiments"], workflow.experiments, strict=True)
        if config.label in stage.experiments
    ]
    data["parameters"] = {
        name: data["parameters"][name] for name in stage.parameters if name in data["parameters"]
    }
    data["calibration"] = (
        {"method": stage.method, **stage.calibration}
        if stage.method in ("factorial", "gsmc")
        else None
    )
    if data["calibration"] is None:
        data.pop("calibration")
    data["name"] = f"{workflow.name}-{stage.name}"
    sub = load_workflow(data)
    return sub.with_values(fixed) if fixed else sub


def run_stages(
    source,
    overrides: list[str] | None = None,
    *,
    out: Path | None = None,
    executor: str | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    keep_going: bool = False,
    stop: threading.Event | None = None,
    on_progress=None,
    handle_signals: bool = False,
) -> StagedCalibration:
    """Run the workflow's stages in order; stop at a ``no_overlap`` unless ``keep_going``."""
    workflow = load_workflow(source, overrides)
    if not workflow.stages:
        raise ConfigError("stages: this workflow has none", field="stages")
    out_dir = Path(out) if out is not None else workflow.output_dir
    sweep_options = {
        "executor": executor,
        "workers": workers,
        "scheduler": scheduler,
        "stop": stop or threading.Event(),
        "on_progress": on_progress,
        "handle_signals": handle_signals,
    }
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / WORKFLOW_COPY).write_text(
        json.dumps(workflow.model_dump(mode="json", exclude_unset=True), indent=2)
    )
    fixed: dict[str, float] = {}
    results: list[StageResult] = []
    staged = StagedCalibration(out_dir, results, fixed)
    for stage in workflow.stages:
        sub = stage_workflow(workflow, stage, fixed)
        stage_dir = out_dir / STAGES_DIR / stage.name
        stamp = content_id(sub.model_dump(mode="json"))
        result = _finished(stage_dir, stamp)
        if result is None:
            log.info("stage %s (%s) in %s", stage.name, stage.method, stage_dir)
            started = time.monotonic()
            result = RUNNERS[stage.method](sub, stage, dict(fixed), stage_dir, sweep_options)
            result.wall_s = time.monotonic() - started
            if sweep_options["stop"].is_set():
                staged.stopped_at, staged.message = stage.name, "stopped on request"
                break
            stage_dir.mkdir(parents=True, exist_ok=True)
            (stage_dir / STAGE_FILE).write_text(
                json.dumps({"inputs": stamp, **result.to_json()}, indent=2, default=float)
            )
        results.append(result)
        fixed.update(result.values)
        if result.verdict in ("no_overlap", "not_converged") and not keep_going:
            staged.stopped_at = stage.name
            staged.message = (
                f"stage {stage.name} ({stage.method}): {result.verdict}"
                f"{': ' + result.details['advice'] if result.details.get('advice') else ''}; "
                "the later stages were not run: fix the targets or ranges, or rerun with "
                "--keep-going to carry the compromise on"
            )
            break
    staged.final = dict(fixed)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / STAGES_SUMMARY).write_text(json.dumps(staged.to_json(), indent=2, default=float))
    return staged


def _finished(stage_dir: Path, stamp: str) -> StageResult | None:
    path = stage_dir / STAGE_FILE
    if not path.exists():
        return None
    data = json.loads(path.read_text())
    if data.pop("inputs", None) != stamp:
        return None
    return StageResult(**data)


# --- one runner per method ---------------------------------------------------------------


def _density(sub: Workflow, stage, fixed, stage_dir, options) -> StageResult:
    (label,) = stage.experiments[:1]
    solution = calibrate_density(sub, experiment=label, out=stage_dir, max_runs=stage.max_runs)
    return StageResult(
        stage.name,
        stage.method,
        "converged" if solution.converged else "not_converged",
        {"density": solution.density},
        fixed,
        {
            "solution": solution.to_json(),
            "advice": "" if solution.converged else solution.describe(),
        },
        str(stage_dir),
    )


def _measure(sub: Workflow, stage_dir: Path, options, repeats: int = 1) -> dict[str, list[dict]]:
    """Run each experiment of ``sub`` at its values on ``repeats`` engine seeds; label ->
    its ledger rows."""
    report = run_sweep(sub, out=stage_dir, points=[{}], repeats=repeats, **options)
    rows: dict[str, list[dict]] = {config.label: [] for config in sub.experiments}
    for row in report.rows:
        rows.setdefault(row["label"], []).append(row)
    return rows


def _judge(sub: Workflow, rows: dict[str, list[dict]]) -> tuple[dict, bool]:
    """Each targeted measure's seed mean against its band. A failed run is listed with its
    kind and reason; the others are judged without it. No complete run: not inside."""
    checks, all_inside = {}, True
    for config in sub.experiments:
        runs = rows.get(config.label, [])
        complete = [r for r in runs if r.get("status") == "complete"]
        failures = [failure_summary(r) for r in runs if r.get("status") != "complete"]
        if not complete:
            checks[config.label] = {
                "status": runs[0].get("status", "missing") if runs else "missing",
                "failure": failures[0]["failure_reason"] if failures else None,
                "failures": failures,
            }
            all_inside = False
            continue
        values = SeedValues.of(complete, complete[0]["measures"]).measures
        spread = {m: Spread.of(v) for m, v in values.items() if v}
        mean = {m: s.mean for m, s in spread.items()}
        comparisons = {
            c.measure: {
                **c.to_json(),
                "runs": len(complete),
                "seed_std": spread[c.measure].std if len(values[c.measure]) > 1 else None,
            }
            for c in compare(mean, config.targets)
        }
        all_inside &= all(c["within"] for c in comparisons.values())
        checks[config.label] = {
            "status": "complete",
            "targets": comparisons,
            "measures": mean,
            "runs": len(complete),
            "failures": failures,
        }
    return checks, all_inside


def _direct(sub: Workflow, stage, fixed, stage_dir, options) -> StageResult:
    targets = {m: t for e in sub.experiments for m, t in e.targets.items()}
    values = {parameter: targets[measure].value for parameter, measure in stage.assign.items()}
    resolved = sub.with_values(values)
    checks, inside = _judge(resolved, _measure(resolved, stage_dir, options, stage.repeats))
    return StageResult(
        stage.name,
        stage.method,
        "assigned",
        values,
        fixed,
        {"reproduced": inside, "checks": checks},
        str(stage_dir),
    )


def _calibrate(sub: Workflow, stage, fixed, stage_dir, options) -> StageResult:
    calibration = calibrate(sub, out=stage_dir, figures=calibration_figures, **options)
    result = calibration.result
    return StageResult(
        stage.name,
        stage.method,
        result.verdict,
        {name: result.parameters[name] for name in stage.parameters},
        fixed,
        {**result.to_json(), "files": [str(p) for p in calibration.files]},
        str(stage_dir),
    )


def _validate(sub: Workflow, stage, fixed, stage_dir, options) -> StageResult:
    checks, inside = _judge(sub, _measure(sub, stage_dir, options, stage.repeats))
    return StageResult(
        stage.name,
        stage.method,
        "pass" if inside else "fail",
        {},
        fixed,
        {"checks": checks},
        str(stage_dir),
    )


RUNNERS = {
    "density": _density,
    "direct": _direct,
    "factorial": _calibrate,
    "gsmc": _calibrate,
    "validate": _validate,
}
