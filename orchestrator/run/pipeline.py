"""One run from spec to measures: render the deck, run the engine, measure, record.

The runner joins the steps of the data flow; it does no physics itself (measures do)
and launches no process itself (the engine does).
"""

from __future__ import annotations

import json
import logging
import os
import threading
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from orchestrator.errors import Error, SimulationError
from orchestrator.experiments import get_experiment
from orchestrator.inputs.parameters import parameter_values
from orchestrator.layout import (
    FINAL_DUMP,
    FINAL_RIG_VTP_NAMES,
    FINAL_VTP,
    RUN_RESULT_NAME,
    SPEC_NAME,
    is_final_rig,
)
from orchestrator.run.checks import final_frame_checks
from orchestrator.run.deck import RenderedDeck, render
from orchestrator.run.engine import Progress, run_engine
from orchestrator.run.paraview import write_final_rig, write_final_vtp
from orchestrator.run.runspec import RunSpec

log = logging.getLogger(__name__)

#: How much older than the engine's start a final frame may look (clock skew).
CLOCK_SLACK_S = 1.0


@dataclass
class RunResult:
    run_id: str
    experiment: str
    label: str
    parameters: dict[str, float]
    seed: int
    status: str  # "complete" or "failed"
    measures: dict[str, Any] = field(default_factory=dict)
    failure_kind: str | None = None
    failure_reason: str | None = None
    wall_time_s: float | None = None
    loop_time_s: float | None = None
    warnings: list[str] = field(default_factory=list)
    run_dir: str = ""
    #: measure -> comparison with the workflow's target (filled by the caller that knows them)
    targets: dict[str, dict] = field(default_factory=dict)
    #: the values the run was asked for (the design's parameters), for a rebuilt ledger
    values: dict[str, float] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return asdict(self)

    def summary(self) -> dict[str, Any]:
        """The fields a user reads: what ran, at which values, and what it measured."""
        keys = ("experiment", "label", "parameters", "seed", "status", "measures")
        out = {k: getattr(self, k) for k in keys}
        out |= {"wall_time_s": self.wall_time_s, "run_id": self.run_id, "run_dir": self.run_dir}
        if self.status != "complete":
            out |= {"failure_kind": self.failure_kind, "failure_reason": self.failure_reason}
        if self.targets:
            out["targets"] = self.targets
        if self.warnings:
            out["warnings"] = self.warnings
        return out


def unfinished_result(spec: RunSpec, run_dir: Path) -> RunResult:
    """The result of ``spec`` before anything succeeded: failed, with no kind yet."""
    return RunResult(
        run_id=spec.run_id,
        experiment=spec.experiment,
        label=spec.label,
        parameters=parameter_values(spec.material, spec.contact),
        seed=spec.seed,
        status="failed",
        run_dir=str(run_dir),
        values=dict(spec.values),
    )


def execute(
    spec: RunSpec,
    run_dir: Path,
    *,
    on_progress: Progress | None = None,
    stop: threading.Event | None = None,
    prepared: RenderedDeck | None = None,
) -> RunResult:
    """Run ``spec`` in ``run_dir``; an engine failure becomes a failed result, not a raise.

    ``prepared``: the deck already rendered into ``run_dir`` (a sweep's immutable inputs),
    run as it is instead of being rendered again.
    """
    run_dir = Path(run_dir)
    result = unfinished_result(spec, run_dir)
    if prepared is None:
        run_dir.mkdir(parents=True, exist_ok=True)
        (run_dir / SPEC_NAME).write_text(json.dumps(spec.canonical(), indent=2, sort_keys=True))
    rendered = prepared or render(spec, run_dir)
    clear_outputs(run_dir)
    result.warnings = list(rendered.warnings)
    for warning in rendered.warnings:
        log.warning("%s: %s", spec.label, warning)
    started = time.time()
    try:
        engine = run_engine(rendered.deck, spec.engine, on_progress=on_progress, stop=stop)
        _check_fresh(run_dir / FINAL_DUMP, started)
    except SimulationError as exc:
        result.failure_kind, result.failure_reason = exc.kind, exc.reason
        log.warning("%s failed (%s): %s", spec.label, exc.kind, exc.reason)
        write_result(run_dir, result)
        return result
    result.wall_time_s = engine.wall_time_s
    result.loop_time_s = engine.loop_time_s
    for phase in engine.not_settled:
        result.warnings.append(f"not settled within fidelity.settle_max_time_s: {phase}")
    try:
        result.measures = get_experiment(spec.experiment).measure(run_dir, spec)
    except Error as exc:
        result.failure_kind, result.failure_reason = "measure_error", str(exc)
        write_result(run_dir, result)
        return result
    checks = final_frame_checks(run_dir, spec)
    result.measures |= checks.measures
    result.warnings += checks.warnings
    try:
        write_final_vtp(run_dir)
    except (Error, OSError) as exc:  # the measures stand; ParaView output is a convenience
        result.warnings.append(f"no {FINAL_VTP} for ParaView: {exc}")
        log.warning("%s: no %s: %s", spec.label, FINAL_VTP, exc)
    try:
        write_final_rig(run_dir)
    except (Error, OSError) as exc:
        result.warnings.append(f"no {FINAL_RIG_VTP_NAMES} for ParaView: {exc}")
        log.warning("%s: no %s: %s", spec.label, FINAL_RIG_VTP_NAMES, exc)
    result.status = "complete"
    write_result(run_dir, result)
    return result


def clear_outputs(run_dir: Path) -> None:
    """Remove what an earlier run here left (final frame, result), so that nothing this
    run does not write can be measured or reported as its own."""
    for name in (FINAL_DUMP, FINAL_VTP, RUN_RESULT_NAME):
        (Path(run_dir) / name).unlink(missing_ok=True)
    for file in Path(run_dir).iterdir() if Path(run_dir).is_dir() else []:
        if is_final_rig(file.name):
            file.unlink()


def _check_fresh(dump: Path, started: float) -> None:
    """The final frame must be this run's: written after the engine started (allowing
    ``CLOCK_SLACK_S`` for a shared file system's clock and coarse time stamps)."""
    try:
        written = dump.stat().st_mtime
    except FileNotFoundError:
        raise SimulationError(
            "engine_error", f"the engine wrote no {FINAL_DUMP} although the deck finished"
        ) from None
    if written < started - CLOCK_SLACK_S:
        raise SimulationError(
            "engine_error",
            f"{dump} is older than this run (written {started - written:.0f} s before the "
            "engine started): it is not this run's final frame",
        )


def write_result(run_dir: Path, result: RunResult) -> None:
    """``result.json``: what the run measured or how it failed, written whole or not at all
    (a launcher killed mid-write must not leave half a result that a resume would adopt)."""
    target = run_dir / RUN_RESULT_NAME
    partial = target.with_name(f".{RUN_RESULT_NAME}.partial")
    partial.write_text(json.dumps(result.to_json(), indent=2, default=float))
    os.replace(partial, target)
