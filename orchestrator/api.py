"""The Python API: one function per ``demcal`` command, returning typed results.

The command line parses arguments, calls one of these and formats what it returns;
notebooks and scripts call them directly. Every engine run goes through the sweep
(run directory + ledger), so a run made by one command is found by every other.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pandas as pd

from orchestrator.calibrate import statefile
from orchestrator.calibrate.base import Result
from orchestrator.calibrate.density import DensitySolution, calibrate_density
from orchestrator.calibrate.loop import Calibration
from orchestrator.calibrate.loop import analyse as analyse_ledger
from orchestrator.calibrate.loop import calibrate as calibrate_once
from orchestrator.calibrate.objective import compare
from orchestrator.experiments.describe import ExperimentDescription, describe_experiment
from orchestrator.fidelity.qualify_run import Qualification, run_qualification
from orchestrator.fidelity.report import LadderReport, apply_recommendation, write_fidelities
from orchestrator.fidelity.run import run_ladder
from orchestrator.inputs.paths import inside, output_directory
from orchestrator.io.dump import read_dump
from orchestrator.layout import FINAL_DUMP, SIDE_VIEW_NAME
from orchestrator.measures.image_aor import image_angle_of_repose, load_image
from orchestrator.report.calibration_plots import calibration_figures
from orchestrator.report.html import write_report
from orchestrator.report.views import plot_side_view
from orchestrator.run.deck import render, render_text
from orchestrator.run.pipeline import RunResult
from orchestrator.run.rundir import RunDir
from orchestrator.run.runspec import build_specs
from orchestrator.stages import StagedCalibration, run_stages
from orchestrator.sweep.launcher import Progress, SweepReport, repair_ledger, run_sweep
from orchestrator.sweep.repair import Rebuilt
from orchestrator.sweep.results import render_results, results_frame, sweep_status
from orchestrator.workflow.load import load_workflow
from orchestrator.workflow.scaffold import NewWorkflow, write_scaffold
from orchestrator.workflow.schema import Workflow

OnProgress = Callable[[Progress], None]

log = logging.getLogger(__name__)


def load(source, overrides: list[str] | None = None) -> Workflow:
    """The validated workflow of a YAML file or mapping, ``--set`` overrides applied."""
    return load_workflow(source, overrides)


def output_folder(source, overrides: list[str] | None = None, out: Path | None = None) -> Path:
    """The resolved folder a command writes to (``out``, else the workflow's
    ``output.dir``), refused inside a system folder; checked before anything is written."""
    workflow = load_workflow(source, overrides)
    return _output_folder(workflow, out)


def _output_folder(workflow: Workflow, out: Path | None) -> Path:
    if out is not None:
        resolved = output_directory(out, field="--out")
    else:
        resolved = output_directory(workflow.output_dir, field="output.dir")
    log.info("output folder: %s", resolved)
    return resolved


def check_workflow(source, overrides: list[str] | None = None) -> tuple[Workflow, list[str]]:
    """Validate the workflow and render every deck in memory; return the warnings."""
    workflow = load_workflow(source, overrides)
    warnings = []
    for spec in build_specs(workflow):
        _, scene, _ = render_text(spec)
        warnings += [f"{spec.label}: {w}" for w in scene.warnings]
    return workflow, warnings


def render_decks(source, overrides, experiments, out: Path) -> list[Path]:
    """Write the deck (and rig files) of every selected experiment to ``out/<label>/``;
    a label that would lead outside ``out`` is refused before anything is written."""
    workflow = load_workflow(source, overrides)
    _output_folder(workflow, Path(out))
    specs = build_specs(workflow, experiments=experiments or None)
    for spec in specs:
        inside(Path(out) / spec.label, Path(out), field=f"experiments ({spec.label})")
    return [render(spec, Path(out) / spec.label).deck for spec in specs]


def run_once(
    source,
    overrides: list[str] | None = None,
    experiments: list[str] | None = None,
    out: Path | None = None,
    on_progress: OnProgress | None = None,
    handle_signals: bool = False,
) -> list[RunResult]:
    """Run each selected experiment once at the workflow's values, through the sweep.

    Failures come back as failed results; each result carries the comparison of its
    measures with the experiment's targets.
    """
    workflow = load_workflow(source, overrides)
    _output_folder(workflow, out)
    out_dir = Path(out) if out is not None else workflow.output_dir
    report = run_sweep(
        workflow,
        out=out_dir,
        points=[{}],
        repeats=1,
        experiments=experiments or None,
        workers=1,
        on_progress=on_progress,
        handle_signals=handle_signals,
    )
    results = []
    for row in report.rows:
        stored = RunDir(out_dir / row["run_dir"]).result()
        result = RunResult(**stored) if stored else _unrecorded(row, out_dir)
        targets = workflow.experiment(result.label).targets
        result.targets = {c.measure: c.to_json() for c in compare(result.measures, targets)}
        results.append(result)
    return results


def _unrecorded(row: dict[str, Any], out_dir: Path) -> RunResult:
    """The result of a run the ledger knows but whose folder holds none (refused, killed)."""
    return RunResult(
        run_id=row["id"],
        experiment=row["experiment"],
        label=row["label"],
        parameters=row["parameters"],
        seed=row["seed"],
        status="complete" if row["status"] == "complete" else "failed",
        measures=row["measures"] or {},
        failure_kind=row["failure_kind"],
        failure_reason=row["failure_reason"],
        run_dir=str(out_dir / row["run_dir"]),
    )


def view_run(run_dir: Path, out: Path | None = None) -> Path:
    """Side and top view of a run's final frame, as PNG (default RUN_DIR/final.png)."""
    run_dir = Path(run_dir)
    frame = read_dump(run_dir / FINAL_DUMP)
    return plot_side_view(frame, out or run_dir / SIDE_VIEW_NAME, title=run_dir.name[:12])


def sweep(source, overrides: list[str] | None = None, **options) -> SweepReport:
    """Run (or resume) the workflow's design; options as ``sweep.launcher.run_sweep``."""
    output_folder(source, overrides, options.get("out"))
    return run_sweep(source, overrides, **options)


def status(out: Path) -> dict[str, Any]:
    """Run counts by status in ``out``'s ledger, and the failures with their reasons."""
    return sweep_status(out)


def repair(out: Path) -> Rebuilt:
    """Rebuild ``out``'s ledger from its run directories (``demcal status --repair``)."""
    return repair_ledger(out)


def results(out: Path, *, aggregate: bool = False) -> pd.DataFrame:
    """The runs of ``out`` as a DataFrame, one row per run (or per parameter set)."""
    return results_frame(out, aggregate=aggregate)


def export_results(
    out: Path, fmt: str = "table", *, aggregate: bool = False, output: Path | None = None
) -> str | Path:
    """``results`` as text (table, csv, json), or written to ``output`` (parquet needs
    one): the path written, else the text."""
    return render_results(results(out, aggregate=aggregate), fmt, output)


def calibrate(
    source, overrides: list[str] | None = None, *, keep_going: bool = False, **options
) -> Calibration | StagedCalibration:
    """The staged procedure when the workflow has ``stages``, else one calibration, with
    its figures; options as ``calibrate.loop.calibrate`` (out, executor, workers, ...)."""
    workflow = load_workflow(source, overrides)
    _output_folder(workflow, options.get("out"))
    if workflow.stages:
        return run_stages(workflow, keep_going=keep_going, **options)
    return calibrate_once(workflow, figures=calibration_figures, **options)


def analyse(out: Path) -> Calibration:
    """Redo a calibration's analysis and figures from its ledger, running nothing."""
    return analyse_ledger(out, figures=calibration_figures)


def report(out: Path) -> list[Path]:
    """Write ``out``'s report.html (self-contained) and summary.md/.json."""
    return write_report(out)


def density(
    source,
    overrides: list[str] | None = None,
    experiment: str | None = None,
    out: Path | None = None,
    *,
    max_runs: int = 4,
) -> DensitySolution:
    """The particle density that gives the workflow's target bulk density."""
    output_folder(source, overrides, out)
    return calibrate_density(source, overrides, experiment, out, max_runs=max_runs)


def fidelity(
    source,
    experiment: str | None = None,
    *,
    overrides: list[str] | None = None,
    seeds: int | None = None,
    out: Path | None = None,
    workers: int | None = 1,
    stop: threading.Event | None = None,
    on_progress: OnProgress | None = None,
    handle_signals: bool = False,
    apply_to: Path | None = None,
    fidelities_to: Path | None = None,
    sets: list[str] | None = None,
) -> LadderReport:
    """Run the fidelity ladder of one experiment; with ``apply_to``, also write a copy of
    the workflow with the recommended fidelity there (unless the ladder was stopped).

    ``sets``: run every rung at each named parameter set (``low``, ``high``: the friction
    corners of the box; ``given``). ``fidelities_to`` (default sets low, high): also write
    a copy of the workflow with ``calibration.fidelities`` the cheapest rung that follows
    its reference across the sets and the faithful deck (``report.fidelities`` says which,
    or why no block; nothing is written then, nor when the ladder was stopped)."""
    output_folder(source, overrides, out)
    ladder = run_ladder(
        source,
        experiment,
        overrides=overrides,
        seeds=seeds,
        out=out,
        workers=workers,
        stop=stop,
        on_progress=on_progress,
        handle_signals=handle_signals,
        sets=sets,
        fidelities=fidelities_to is not None,
    )
    if apply_to is not None and not ladder.stopped:
        apply_recommendation(source, ladder, apply_to, overrides)
    found = ladder.fidelities is not None and ladder.fidelities.levels is not None
    if fidelities_to is not None and not ladder.stopped and found:
        write_fidelities(source, ladder, fidelities_to, overrides)
    return ladder


def qualify(
    source,
    experiment: str | None = None,
    *,
    overrides: list[str] | None = None,
    seeds: int = 5,
    sets: list[str] | None = None,
    knobs: list[str] | None = None,
    out: Path | None = None,
    workers: int | None = 1,
    run: bool = True,
    stop: threading.Event | None = None,
    on_progress: OnProgress | None = None,
    handle_signals: bool = False,
    command: str = "",
) -> Qualification:
    """Qualify one experiment's deck for calibration: seed scatter, deviation from one
    more faithful rung per knob, cost and sensitivity at the low and high friction sets,
    judged against half a typical lab band (``fidelity.qualify``); resumable from OUT's
    ledger; ``run=False`` only reports what the ledger holds."""
    output_folder(source, overrides, out)
    return run_qualification(
        source,
        experiment,
        overrides=overrides,
        seeds=seeds,
        sets=sets or ["low", "high"],
        knobs=knobs,
        out=out,
        workers=workers,
        run=run,
        stop=stop,
        on_progress=on_progress,
        handle_signals=handle_signals,
        command=command,
    )


def measure_photo(
    image: Path, px_per_m: float | None = None, roi: tuple[int, int, int, int] | None = None
) -> dict[str, float | None]:
    """Angle of repose of the heap in a side-view photo, by the simulations' algorithm."""
    return image_angle_of_repose(load_image(image), px_per_m=px_per_m, roi=roi).as_measures()


def ask(source, overrides: list[str] | None, state: Path, n: int | None = None) -> list[dict]:
    """The next parameter sets to run, given everything told into ``state`` so far; a
    multi-fidelity calibration adds each set's ``level`` (the rung to run it at)."""
    return statefile.ask_batch(source, overrides, state, n)


def tell(
    source,
    overrides: list[str] | None,
    state: Path,
    params: dict[str, float],
    measures: dict[str, Any] | None = None,
    failed: str | None = None,
    level: str | None = None,
    cost: float | None = None,
) -> int:
    """Record one parameter set's measures (or its failure kind) in ``state``; ``level``
    (and ``cost``) for a multi-fidelity calibration, as ``ask`` gave the set."""
    return statefile.tell_batch(source, overrides, state, params, measures, failed, level, cost)


def state_result(source, overrides: list[str] | None, state: Path) -> Result:
    """The calibration result of everything told into ``state``."""
    return statefile.state_result(source, overrides, state)


def new_workflow(
    material: str,
    tests: list[str],
    radius: float,
    grade: str = "smoke",
    out: Path | None = None,
    *,
    overwrite: bool = False,
) -> NewWorkflow:
    """A commented first workflow for ``material`` and ``tests`` (experiment kinds),
    every geometry key with its default and meaning, targets left to fill in; checked by
    loading it, written to ``out`` when given (``demcal new``)."""
    return write_scaffold(material, tests, radius, grade, out, overwrite=overwrite)


def describe(kind: str) -> ExperimentDescription:
    """An experiment's geometry keys (default, unit, meaning), its measures with their
    units and the chapter section it follows (``demcal describe``)."""
    return describe_experiment(kind)
