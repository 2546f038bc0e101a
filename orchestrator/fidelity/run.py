"""Running a ladder: every rung with several seeds through the sweep into one ledger (a
rerun runs nothing twice), then, with two knobs or more, the per-knob recommendations
together as one more rung, ``combined``, beside the workflow as given.

With ``sets`` (``demcal fidelity --sets low,high``) every rung runs at each named
parameter set instead (``qualify.parameter_sets``); each set is judged as one ladder,
and with the low and high sets ``correlation`` judges how each rung's change across them
follows its reference and picks the fidelities block for multi-fidelity GSMC. The
combination is not run then: it answers for one set.
"""

from __future__ import annotations

import itertools
import logging
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from orchestrator.errors import ConfigError, ReadError
from orchestrator.experiments import get_experiment
from orchestrator.experiments.base import GENERIC_MEASURES
from orchestrator.fidelity.combination import measure_combination
from orchestrator.fidelity.correlation import (
    HIGH,
    LOW,
    as_given_verdicts,
    choose_fidelities,
    correlate,
)
from orchestrator.fidelity.judge import SeedValues
from orchestrator.fidelity.ladder import (
    COMBINED,
    Rung,
    choose_experiment,
    ladder_config,
    ladder_rungs,
    rung_workflow,
)
from orchestrator.fidelity.qualify import parameter_sets
from orchestrator.fidelity.report import LadderReport, summarise, write_report
from orchestrator.io.enginelog import read_particle_steps
from orchestrator.layout import LOG_NAME
from orchestrator.sweep.launcher import Progress, run_sweep
from orchestrator.sweep.plan import plan
from orchestrator.workflow.load import load_workflow
from orchestrator.workflow.schema import Workflow

log = logging.getLogger(__name__)


@dataclass
class _RungRunner:
    """Runs one rung's workflow at one parameter set, ``seeds`` times, into the ladder's
    ledger, and remembers whether any sweep was stopped."""

    out_dir: Path
    seeds: int
    workers: int | None
    stop: threading.Event
    on_progress: Callable[[Progress], None] | None
    handle_signals: bool
    stopped: bool = False

    def __call__(self, workflow: Workflow, point: dict[str, float]) -> list[dict]:
        sweep = run_sweep(
            workflow,
            out=self.out_dir,
            points=[point],
            repeats=self.seeds,
            workers=self.workers,
            stop=self.stop,
            on_progress=self.on_progress,
            handle_signals=self.handle_signals,
        )
        self.stopped |= sweep.stopped
        return sweep.rows


def run_ladder(
    source,
    experiment: str | None = None,
    *,
    overrides: list[str] | None = None,
    seeds: int | None = None,
    out: Path | None = None,
    workers: int | None = 1,
    stop: threading.Event | None = None,
    on_progress: Callable[[Progress], None] | None = None,
    handle_signals: bool = False,
    write: bool = True,
    sets: Sequence[str] | None = None,
    fidelities: bool = False,
) -> LadderReport:
    """Run every rung of the workflow's ladder with ``seeds`` seeds into ``out``'s ledger
    (runs already there are not run again), summarise, recommend, write the report; with
    ``sets``, at each named parameter set (module docstring). ``fidelities``: a fidelities
    block is wanted, so the low and high sets and the experiment's targets must be there
    (refused before anything runs)."""
    base = load_workflow(source, overrides)
    label = choose_experiment(base, experiment)
    if fidelities:
        sets = list(sets) if sets is not None else [LOW, HIGH]
        check_fidelities_request(base, label, sets)
    config = ladder_config(base)
    out_dir = Path(out) if out is not None else base.output_dir
    run = _RungRunner(
        out_dir,
        seeds or config.seeds,
        workers,
        stop or threading.Event(),
        on_progress,
        handle_signals,
    )
    if sets is not None:
        return _run_sets(base, label, parameter_sets(base, list(sets)), run, write=write)
    seeds = run.seeds
    rungs = ladder_rungs(base, label)
    workflows = {r.name: rung_workflow(base, r, label) for r in rungs}
    as_given = {s.run_id for s in plan(rung_workflow(base, None, label), [{}], seeds)}
    rows: dict[str, list[dict]] = {}
    for rung in rungs:
        if run.stop.is_set():
            run.stopped = True
            break
        log.info("fidelity %s: rung %s", label, rung.name)
        rows[rung.name] = run(workflows[rung.name], {})
    add_particle_steps(rows, out_dir)
    given = {r.name for r in rungs if {row["id"] for row in rows.get(r.name, [])} == as_given}
    config_experiment = base.experiment(label)
    units = measure_units(config_experiment.kind)
    report = summarise(
        rungs,
        rows,
        workflows,
        measures=units,
        targets={m: t.error for m, t in config_experiment.targets.items()},
        ladder=config,
        seeds=seeds,
        as_given=given,
        experiment_index=[e.label for e in base.experiments].index(label),
    )
    judgement = report.judgement
    combination = judgement.combination
    if len(judgement.knobs) > 1 and combination.overrides and not run.stop.is_set():
        combined = Rung(COMBINED, COMBINED, combination.overrides)
        found = {
            name: run(rung_workflow(base, rung, label), {})
            for name, rung in ((COMBINED, combined), ("as given", None))
        }
        add_particle_steps(found, out_dir)
        rows[COMBINED] = found[COMBINED]
        report.combination_run = measure_combination(
            SeedValues.of(found[COMBINED], units),
            SeedValues.of(found["as given"], units),
            judgement,
            seeds=seeds,
            confidence=config.confidence,
        )
    report.workflow, report.experiment, report.kind = base.name, label, config_experiment.kind
    report.out_dir, report.stopped = out_dir, run.stopped
    report.runs = {name: [row["run_dir"] for row in found] for name, found in rows.items()}
    if write:
        write_report(report)
    return report


def check_fidelities_request(base: Workflow, label: str, sets: Sequence[str]) -> None:
    """A fidelities block needs the change from the low to the high set of the
    experiment's targeted measures: refuse other sets or an experiment without targets."""
    missing = [s for s in (LOW, HIGH) if s not in sets]
    if missing:
        raise ConfigError(
            f"--sets: {','.join(sets)} lacks {' and '.join(missing)}; --fidelities judges "
            f"the change from {LOW} to {HIGH}, so give --sets {LOW},{HIGH} (given may be added)",
            field="--sets",
        )
    if not base.experiment(label).targets:
        raise ConfigError(
            f"experiments.{label}.targets: none; --fidelities judges the targeted measures "
            "(those a calibration fits), so give the experiment targets",
            field=f"experiments.{label}.targets",
        )


def _run_sets(
    base: Workflow,
    label: str,
    chosen: dict[str, dict[str, float]],
    run: _RungRunner,
    *,
    write: bool,
) -> LadderReport:
    """Every rung at every set, each set judged as one ladder, then the correlation
    across the low and high sets and the fidelities block."""
    config = ladder_config(base)
    seeds, out_dir = run.seeds, run.out_dir
    rungs = ladder_rungs(base, label)
    workflows = {r.name: rung_workflow(base, r, label) for r in rungs}
    given_workflow = rung_workflow(base, None, label)
    rows: dict[tuple[str, str], list[dict]] = {}
    for rung in rungs:
        for set_name, point in chosen.items():
            if run.stop.is_set():
                run.stopped = True
                break
            log.info("fidelity %s: rung %s at %s", label, rung.name, set_name)
            rows[(set_name, rung.name)] = run(workflows[rung.name], point)
    add_particle_steps(rows, out_dir)
    config_experiment = base.experiment(label)
    units = measure_units(config_experiment.kind)
    targets = {m: t.error for m, t in config_experiment.targets.items()}
    index = [e.label for e in base.experiments].index(label)
    reports = {}
    for set_name, point in chosen.items():
        as_given_ids = {s.run_id for s in plan(given_workflow, [point], seeds)}
        found = {r.name: rows.get((set_name, r.name), []) for r in rungs}
        reports[set_name] = summarise(
            rungs,
            found,
            workflows,
            measures=units,
            targets=targets,
            ladder=config,
            seeds=seeds,
            as_given={n for n, got in found.items() if {g["id"] for g in got} == as_given_ids},
            experiment_index=index,
        )
    report = next(iter(reports.values()))
    report.sets = chosen
    report.set_judgements = {s: r.judgement for s, r in reports.items()}
    if LOW in chosen and HIGH in chosen:
        values = {
            (s, r.name): SeedValues.of(rows.get((s, r.name), []), units)
            for s in chosen
            for r in rungs
        }
        references = {knob: k.reference for knob, k in report.judgement.knobs.items()}
        kinds = report.judgement.kinds
        targeted = [m for m in config_experiment.targets if kinds.get(m) != "bool"]
        report.correlations = correlate(rungs, values, references, targeted, seeds)
        as_given, rejected = as_given_verdicts(report.set_judgements)
        report.fidelities = choose_fidelities(
            report.correlations, as_given=as_given, rejected=rejected
        )
    report.workflow, report.experiment, report.kind = base.name, label, config_experiment.kind
    report.out_dir, report.stopped = out_dir, run.stopped
    report.runs = {f"{r} at {s}": [row["run_dir"] for row in got] for (s, r), got in rows.items()}
    if write:
        write_report(report)
    return report


def add_particle_steps(rows: dict[str, list[dict]], out_dir: Path) -> None:
    """Each complete run's steps x atoms from its engine log: a cost independent of load."""
    for row in itertools.chain.from_iterable(rows.values()):
        if row["status"] == "complete" and "particle_steps" not in row:
            try:
                row["particle_steps"] = read_particle_steps(out_dir / row["run_dir"] / LOG_NAME)
            except ReadError as exc:
                log.debug("no particle-steps for %s: %s", row["id"], exc)


def measure_units(kind: str) -> dict[str, str]:
    """The experiment's measures and the generic ones every run gets, with their units."""
    return {**get_experiment(kind).measures, **GENERIC_MEASURES}
