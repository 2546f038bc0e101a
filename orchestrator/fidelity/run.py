"""Running a ladder: every rung with several seeds through the sweep into one ledger (a
rerun runs nothing twice), then, with two knobs or more, the per-knob recommendations
together as one more rung, ``combined``, beside the workflow as given.
"""

from __future__ import annotations

import itertools
import logging
import threading
from collections.abc import Callable
from pathlib import Path

from orchestrator.errors import ReadError
from orchestrator.experiments import get_experiment
from orchestrator.experiments.base import GENERIC_MEASURES
from orchestrator.fidelity.combination import measure_combination
from orchestrator.fidelity.judge import SeedValues
from orchestrator.fidelity.ladder import (
    COMBINED,
    Rung,
    choose_experiment,
    ladder_config,
    ladder_rungs,
    rung_workflow,
)
from orchestrator.fidelity.report import LadderReport, summarise, write_report
from orchestrator.io.enginelog import read_particle_steps
from orchestrator.layout import LOG_NAME
from orchestrator.sweep.launcher import Progress, run_sweep
from orchestrator.sweep.plan import plan
from orchestrator.workflow.load import load_workflow
from orchestrator.workflow.schema import Workflow

log = logging.getLogger(__name__)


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
) -> LadderReport:
    """Run every rung of the workflow's ladder with ``seeds`` seeds into ``out``'s ledger
    (runs already there are not run again), summarise, recommend, write the report."""
    base = load_workflow(source, overrides)
    label = choose_experiment(base, experiment)
    config = ladder_config(base)
    seeds = seeds or config.seeds
    rungs = ladder_rungs(base, label)
    workflows = {r.name: rung_workflow(base, r, label) for r in rungs}
    as_given = {s.run_id for s in plan(rung_workflow(base, None, label), [{}], seeds)}
    out_dir = Path(out) if out is not None else base.output_dir
    stop = stop or threading.Event()
    rows: dict[str, list[dict]] = {}
    stopped = False

    def run_rung(name: str, workflow: Workflow) -> list[dict]:
        nonlocal stopped
        log.info("fidelity %s: rung %s", label, name)
        sweep = run_sweep(
            workflow,
            out=out_dir,
            points=[{}],
            repeats=seeds,
            workers=workers,
            stop=stop,
            on_progress=on_progress,
            handle_signals=handle_signals,
        )
        stopped |= sweep.stopped
        return sweep.rows

    for rung in rungs:
        if stop.is_set():
            stopped = True
            break
        rows[rung.name] = run_rung(rung.name, workflows[rung.name])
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
    if len(judgement.knobs) > 1 and combination.overrides and not stop.is_set():
        combined = Rung(COMBINED, COMBINED, combination.overrides)
        found = {
            name: run_rung(name, rung_workflow(base, rung, label))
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
    report.out_dir, report.stopped = out_dir, stopped
    report.runs = {name: [row["run_dir"] for row in found] for name, found in rows.items()}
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
