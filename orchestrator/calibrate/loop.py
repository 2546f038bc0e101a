"""``demcal calibrate``: a calibrator's ask/tell loop driven through the sweep and ledger.

Each round the calibrator asks for parameter sets; every set runs every experiment of
the workflow (``repeats`` seeds each) through ``sweep.run_sweep``, so the ledger caches
runs and a calibration that crashed resumes for free: calibrators ask deterministically,
so a restarted loop asks the same sets and finds them complete. The measures of one
parameter set and seed, merged over the experiments, are told to the calibrator; a run
that failed is told as a failure of its kind. ``analyse`` replays the same loop from the
ledger alone, running nothing; when the replay asks what the calibration never ran (its
calibrator's code changed since), it is told the runs the saved result recorded instead,
so an analysis never replaces a result with a shorter one.
"""

from __future__ import annotations

import json
import logging
import threading
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from orchestrator.calibrate.base import FLOW_MEASURE, Calibrator, Result
from orchestrator.calibrate.from_workflow import (
    level_workflows,
    make_calibrator,
    measure_keys,
    measures_cost,
    told_calibrator,
)
from orchestrator.calibrate.gsmc_mf import MultiFidelityGSMC
from orchestrator.errors import ConfigError, ReadError
from orchestrator.experiments import get_experiment
from orchestrator.io.enginelog import read_particle_steps
from orchestrator.layout import CALIBRATION_DIR, CALIBRATION_RESULT_NAME, LOG_NAME, WORKFLOW_COPY
from orchestrator.run.runspec import build_specs
from orchestrator.sweep.design import repeat_seeds
from orchestrator.sweep.launcher import run_sweep
from orchestrator.sweep.ledger import Ledger
from orchestrator.sweep.plan import executor_config
from orchestrator.sweep.run_warnings import WarningCount, folder_warnings
from orchestrator.workflow.load import load_workflow
from orchestrator.workflow.schema import Workflow

log = logging.getLogger(__name__)


#: (points, workflow) -> {run_id: ledger row}, for the runs of those points under that
#: workflow (a multi-fidelity rung's, or the calibration's own), or None: cannot evaluate
Evaluate = Callable[[list[dict[str, float]], Workflow], dict[str, dict] | None]
#: (calibrator, result, folder, measure units) -> the figure files written; the report
#: floor supplies it, so this loop draws nothing itself
Figures = Callable[[Calibrator, Result, Path, dict[str, str]], list[Path]]


@dataclass
class Calibration:
    result: Result
    calibrator: Calibrator
    out_dir: Path
    files: list[Path]
    wall_time_s: float
    stopped: bool = False
    #: what the calibration's runs warned, by kind: a deck that tripped its own checks
    #: (overlap, particles across) in every run must not read as a clean calibration
    warnings: list[WarningCount] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        return {
            **self.result.to_json(),
            "out_dir": str(self.out_dir),
            "files": [str(p) for p in self.files],
            "wall_time_s": self.wall_time_s,
            "stopped": self.stopped,
            "warnings": {
                w.kind: {"runs": w.runs, "count": w.count, "meaning": w.meaning}
                for w in self.warnings
            },
        }


def _point_runs(workflow: Workflow, point: dict[str, float], repeats: int):
    """[(seed index, experiment label, run id)] of one parameter set."""
    out = []
    for config in workflow.experiments:
        for k, seed in enumerate(repeat_seeds(config.seed, repeats)):
            (spec,) = build_specs(workflow, point, experiments=[config.label], seed=seed)
            out.append((k, config.label, spec.run_id))
    return out


def tell_rows(
    calibrator: Calibrator,
    workflow: Workflow,
    points: list[dict[str, float]],
    rows: dict[str, dict],
    repeats: int,
    *,
    level: str | None = None,
    out_dir: Path | None = None,
) -> int:
    """Tell the calibrator what the runs of ``points`` gave; returns how many were told.

    Each point's runs are found by their run ids, planned the way the sweep plans them
    (``build_specs`` of the point, experiment and repeat seed): one seed of a point is
    told once every experiment's run of that seed has finished. ``level``: the rung
    ``workflow`` is (told with each run); ``out_dir``: where the runs' engine logs are,
    when their particle-steps are told as the run's cost.
    """
    at = {} if level is None else {"level": level}
    keys = measure_keys(workflow)
    told = 0
    for point in points:
        by_seed: dict[int, list[tuple[str, dict]]] = {}
        for k, label, run_id in _point_runs(workflow, point, repeats):
            row = rows.get(run_id)
            if row is not None:
                by_seed.setdefault(k, []).append((label, row))
        for group in by_seed.values():
            if len(group) < len(workflow.experiments):
                continue
            failed = [row for _, row in group if row["status"] == "failed"]
            if failed:
                calibrator.tell(point, failed=failed[0]["failure_kind"] or "failed", **at)
                told += 1
                continue
            if any(row["status"] != "complete" for _, row in group):
                continue
            merged: dict[str, Any] = {}
            flows = []
            for label, row in group:
                for measure, value in row["measures"].items():
                    merged[keys.get((label, measure), f"{label}.{measure}")] = value
                    if measure == FLOW_MEASURE:
                        flows.append(bool(value))
            if flows:
                merged[FLOW_MEASURE] = all(flows)
            cost = _particle_steps(out_dir, [row for _, row in group]) if out_dir else None
            calibrator.tell(point, merged, **at, **({"cost": cost} if cost else {}))
            told += 1
    return told


def _particle_steps(out_dir: Path, rows: list[dict]) -> float | None:
    """The runs' particle-steps summed, from their engine logs (None if one is unread)."""
    total = 0
    for row in rows:
        try:
            total += read_particle_steps(out_dir / row["run_dir"] / LOG_NAME)
        except (ReadError, KeyError, TypeError):
            return None
    return float(total) or None


def drive(
    calibrator: Calibrator,
    workflow: Workflow,
    evaluate: Evaluate,
    repeats: int,
    stop: threading.Event | None = None,
    cost_dir: Path | None = None,
) -> bool:
    """Ask, evaluate, tell until the calibrator is done; False when evaluation stopped.
    A multi-fidelity calibrator's sets run each under its rung's workflow
    (``level_workflows``), rung by rung, cheapest first. A set asked again (GSMC
    replicates promising sets) runs on engine seeds it has not run on (``fresh_seeds``):
    its cached runs told twice would read as independent draws and shrink the noise the
    surfaces see. Asks replay in the same order on a resume, so the seeds do too."""
    rungs = level_workflows(workflow)
    asked: Counter = Counter()
    while not calibrator.done:
        if stop is not None and stop.is_set():
            return False
        points = calibrator.ask()
        if not points:
            return True
        levels = list(calibrator.asked_levels) if rungs else [None] * len(points)
        groups: dict[tuple[str | None, int], list[dict[str, float]]] = {}
        for point, level in zip(points, levels, strict=True):
            key = (level, *sorted(point.items()))
            groups.setdefault((level, asked[key]), []).append(point)
            asked[key] += 1
        order = [*rungs] if rungs else [None]
        told = 0
        for (level, earlier), mine in sorted(
            groups.items(), key=lambda item: (order.index(item[0][0]), item[0][1])
        ):
            rung = fresh_seeds(rungs[level] if level else workflow, earlier, repeats)
            rows = evaluate(mine, rung)
            if rows is None:
                return False
            told += tell_rows(
                calibrator,
                rung,
                mine,
                rows,
                repeats,
                level=level,
                out_dir=cost_dir if level else None,
            )
        if told == 0:
            log.warning("no run of this round finished; stopping the calibration")
            if not calibrator.observations:
                raise ConfigError(
                    "calibration: no run of the first round finished (see demcal status); "
                    "nothing to analyse"
                )
            return False
    return True


def fresh_seeds(workflow: Workflow, earlier: int, repeats: int) -> Workflow:
    """The workflow whose experiments start ``earlier * repeats`` seeds later: the runs
    of a set asked for the ``earlier + 1``-th time, on seeds none of its runs used."""
    if earlier == 0:
        return workflow
    experiments = [
        e.model_copy(update={"seed": e.seed + earlier * repeats}) for e in workflow.experiments
    ]
    return workflow.model_copy(update={"experiments": experiments})


def calibrate(
    source,
    overrides: list[str] | None = None,
    *,
    out: Path | None = None,
    executor: str | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    stop: threading.Event | None = None,
    on_progress=None,
    handle_signals: bool = False,
    figures: Figures | None = None,
) -> Calibration:
    """Run the workflow's calibration to its end (or resume it) and write its result."""
    start = time.monotonic()
    workflow = load_workflow(source, overrides)
    out_dir = Path(out) if out is not None else workflow.output_dir
    config = executor_config(workflow, executor, workers, scheduler)
    calibrator = make_calibrator(workflow, config.workers or 1)
    repeats = workflow.calibration.repeats
    stop = stop or threading.Event()
    _save_workflow(workflow, out_dir)

    def evaluate(points, rung):
        report = run_sweep(
            rung,
            out=out_dir,
            executor=executor,
            workers=workers,
            scheduler=scheduler,
            stop=stop,
            on_progress=on_progress,
            handle_signals=handle_signals,
            points=points,
            repeats=repeats,
        )
        if report.stopped:
            stop.set()
        return {row["id"]: row for row in report.rows}

    cost_dir = out_dir if measures_cost(calibrator, workflow) else None
    finished = drive(calibrator, workflow, evaluate, repeats, stop, cost_dir)
    return _report(calibrator, workflow, out_dir, start, not finished, figures)


def analyse(out_dir: Path, figures: Figures | None = None) -> Calibration:
    """Redo the analysis of a calibration from its ledger, running nothing."""
    start = time.monotonic()
    out_dir = Path(out_dir)
    copy = out_dir / CALIBRATION_DIR / WORKFLOW_COPY
    if not copy.exists():
        raise ConfigError(
            f"{out_dir}: no calibration here ({copy} is missing); run demcal calibrate first"
        )
    workflow = load_workflow(json.loads(copy.read_text()))
    calibrator = make_calibrator(workflow)
    repeats = workflow.calibration.repeats
    with Ledger.of(out_dir, create=False) as ledger:
        rows = {row["id"]: row for row in ledger.rows()}

    def evaluate(points, rung):
        wanted = [rid for p in points for _, _, rid in _point_runs(rung, p, repeats)]
        if not all(rid in rows and rows[rid]["status"] in ("complete", "failed") for rid in wanted):
            return None
        return {rid: rows[rid] for rid in wanted}

    cost_dir = out_dir if measures_cost(calibrator, workflow) else None
    finished = drive(calibrator, workflow, evaluate, repeats, cost_dir=cost_dir)
    saved = _saved_result(out_dir)
    recorded = len(saved.get("observations", []))
    if not finished and recorded > len(calibrator.observations):
        log.warning(
            "%s: the replay of the calibration's asks left the ledger after %d of its %d "
            "runs (the calibrator's code or the workflow changed since it ran); analysing "
            "the runs its saved result recorded instead",
            out_dir,
            len(calibrator.observations),
            recorded,
        )
        calibrator = _told_saved(workflow, saved)
        finished = not saved.get("stopped", False)
    if not calibrator.observations:
        raise ConfigError(
            f"{out_dir}: the ledger holds no finished run of this calibration's first round "
            "(the templates or experiment code may have changed since); run demcal "
            "calibrate again"
        )
    return _report(calibrator, workflow, out_dir, start, not finished, figures)


def _saved_result(out_dir: Path) -> dict[str, Any]:
    path = out_dir / CALIBRATION_DIR / CALIBRATION_RESULT_NAME
    try:
        return json.loads(path.read_text()) if path.exists() else {}
    except (OSError, ValueError) as error:
        log.warning("%s: not readable (%s); replaying the ledger alone", path, error)
        return {}


def _told_saved(workflow: Workflow, saved: dict[str, Any]) -> Calibrator:
    """A calibrator told every run the saved result recorded, in its order, with its
    rounds and, unless it was stopped, why it stopped (a multi-fidelity run with the
    level and measured cost it was told)."""
    state = {"history": saved.get("history", [])}
    if not saved.get("stopped", False):
        state["stop_reason"] = saved.get("stop_reason")
    return told_calibrator(workflow, saved["observations"], state)


def _save_workflow(workflow: Workflow, out_dir: Path) -> None:
    target = out_dir / CALIBRATION_DIR
    target.mkdir(parents=True, exist_ok=True)
    data = workflow.model_dump(mode="json", exclude_unset=True)
    (target / WORKFLOW_COPY).write_text(json.dumps(data, indent=2))


def _report(calibrator, workflow, out_dir, start, stopped, figures) -> Calibration:
    target = out_dir / CALIBRATION_DIR
    target.mkdir(parents=True, exist_ok=True)
    result = calibrator.result()
    if stopped:
        result.stop_reason = f"stopped before the end ({result.stop_reason})"
    units = {
        key: get_experiment(workflow.experiment(label).kind).measures[measure]
        for (label, measure), key in measure_keys(workflow).items()
    }
    files = figures(calibrator, result, target, units) if figures is not None else []
    calibration = Calibration(
        result,
        calibrator,
        out_dir,
        files,
        time.monotonic() - start,
        stopped=stopped,
        warnings=folder_warnings(out_dir),
    )
    payload = {
        **calibration.to_json(),
        "targets": {n: t.model_dump() for n, t in calibrator.targets.items()},
        "observations": [
            {"parameters": o.params, "measures": o.measures, "failed": o.failed, **level}
            for o, level in zip(calibrator.observations, _levels_told(calibrator), strict=True)
        ],
    }
    (target / CALIBRATION_RESULT_NAME).write_text(json.dumps(payload, indent=2, default=float))
    files.append(target / CALIBRATION_RESULT_NAME)
    return calibration


def _levels_told(calibrator: Calibrator) -> list[dict[str, Any]]:
    """``{"level": name, "cost": measured}`` of each observation of a multi-fidelity
    calibrator (no cost when none was told), else {}."""
    if isinstance(calibrator, MultiFidelityGSMC):
        return [
            {"level": calibrator.levels[k], **({} if cost is None else {"cost": cost})}
            for k, cost in zip(
                calibrator.observation_levels, calibrator.observation_costs, strict=True
            )
        ]
    return [{} for _ in calibrator.observations]
