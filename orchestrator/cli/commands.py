"""The ``demcal`` command line: each command parses its arguments, calls one
``orchestrator.api`` function, prints what ``cli.formatting`` makes of the result and
returns the exit status. ``COMMANDS`` is the one table they are registered from.

Data goes to stdout, messages and progress to stderr. Errors print ``error: <message>``
and exit non-zero; ``--debug`` shows the traceback. The API is imported inside each
command so that ``demcal --help`` starts without loading the numerical stack.
"""

from __future__ import annotations

import json
import logging
import sys
from collections.abc import Callable
from pathlib import Path

import click

from orchestrator.cli import formatting, options, progress
from orchestrator.errors import Error

STOPPED = 130  # a signal stopped the command (SIGINT's shell status); rerun to resume


class _State:
    debug = False


@click.group()
@click.option("--debug", is_flag=True, help="Show tracebacks and debug logging.")
@click.version_option(package_name="demcal")
def cli(debug: bool) -> None:
    """Calibrate DEM parameters with LIGGGHTS bench tests."""
    _State.debug = debug
    logging.basicConfig(
        level=logging.DEBUG if debug else logging.WARNING,
        format="%(levelname)s: %(message)s",
        stream=sys.stderr,
    )


def _out(text: str) -> None:
    click.echo(text, nl=False)


def _err(text: str) -> None:
    click.echo(text, nl=False, err=True)


# --- the commands: parse, call the API, format, return the exit status -----------------


def check(workflow: Path, overrides) -> int:
    """Validate WORKFLOW and the decks it implies, without running anything."""
    from orchestrator import api

    wf, warnings = api.check_workflow(workflow, list(overrides))
    for message in warnings:
        _err(formatting.warning(message))
    _out(formatting.checked(wf))
    return 0


def render(workflow: Path, overrides, experiments, out: Path) -> int:
    """Write the decks of WORKFLOW into OUT/<experiment>/ without running them."""
    from orchestrator import api

    _out(formatting.paths(api.render_decks(workflow, list(overrides), list(experiments), out)))
    return 0


def run(workflow: Path, overrides, experiments, out: Path | None, fmt: str) -> int:
    """Run each experiment of WORKFLOW once at the given values and print its measures.

    Exits 1 when a run failed (with an ``error:`` line on stderr for each).
    """
    from orchestrator import api

    _err(formatting.output_folder(api.output_folder(workflow, list(overrides), out)))
    with progress.sweep_bar() as update:
        results = api.run_once(
            workflow,
            list(overrides),
            list(experiments),
            out,
            on_progress=update,
            handle_signals=True,
        )
    _out(formatting.runs(results, fmt))
    _err(formatting.run_failures(results))
    return 0 if all(r.status == "complete" for r in results) else 1


def view(run_dir: Path, out: Path | None) -> int:
    """Draw the final frame of a run (side and top view) to look at the scene."""
    from orchestrator import api

    _out(formatting.paths([api.view_run(run_dir, out)]))
    return 0


def density(workflow: Path, overrides, experiment, out, max_runs: int, fmt: str) -> int:
    """Find the particle density that gives WORKFLOW's target bulk density."""
    from orchestrator import api

    _err(formatting.output_folder(api.output_folder(workflow, list(overrides), out)))
    solution = api.density(workflow, list(overrides), experiment, out, max_runs=max_runs)
    _out(formatting.density(solution, fmt))
    return 0 if solution.converged else 1


def measure_photo(image: Path, px_per_m: float | None, roi: str | None, fmt: str) -> int:
    """Angle of repose of the heap in a side-view photo (the simulations' algorithm)."""
    from orchestrator import api

    box = _roi(roi) if roi is not None else None
    _out(formatting.photo_measures(api.measure_photo(image, px_per_m, box), fmt))
    return 0


def _roi(text: str) -> tuple[int, ...]:
    try:
        box = tuple(int(v) for v in text.split(","))
    except ValueError:
        box = ()
    if len(box) != 4:
        raise click.BadParameter(f"expected X,Y,W,H in pixels, got {text!r}", param_hint="--roi")
    return box


def sweep(workflow, overrides, workers, executor_kind, scheduler, out, retry_failed, fmt) -> int:
    """Run WORKFLOW's design; on an output directory of an earlier sweep, resume it.

    Exits 1 when a run failed, 130 when stopped (Ctrl-C or SIGTERM; rerun to resume).
    """
    from orchestrator import api

    _err(formatting.output_folder(api.output_folder(workflow, list(overrides), out)))
    with progress.sweep_bar() as update:
        report = api.sweep(
            workflow,
            list(overrides),
            out=out,
            executor=executor_kind,
            workers=workers,
            scheduler=scheduler,
            retry_failed=retry_failed,
            on_progress=update,
            handle_signals=True,
        )
    _out(formatting.sweep_status(report.to_json(), fmt))
    return STOPPED if report.stopped else 0 if report.ok else 1


def status(out: Path, fmt: str, repair: bool) -> int:
    """Counts of OUT's runs by status, and the failures with their reasons.

    --repair rebuilds OUT's ledger from its run directories (the old file is kept).
    """
    from orchestrator import api

    if repair:
        api.repair(out)
    _out(formatting.sweep_status(api.status(out), fmt))
    return 0


def results(out: Path, fmt: str, aggregate: bool, output: Path | None) -> int:
    """The runs of OUT as a table, one row per run (or per parameter set, --aggregate)."""
    from orchestrator import api

    _out(formatting.exported(api.export_results(out, fmt, aggregate=aggregate, output=output)))
    return 0


def calibrate(workflow, overrides, workers, executor_kind, scheduler, out, keep_going, fmt) -> int:
    """Calibrate the free parameters of WORKFLOW against its targets (resumes OUT).

    A workflow with stages runs them in order (density, direct, factorial/gsmc, validate).
    Writes OUT/calibration/ (or OUT/stages/<name>/) with calibration.json and figures;
    exits 1 when a stage stopped the procedure, 130 when stopped by a signal.
    """
    from orchestrator import api
    from orchestrator.calibrate.loop import Calibration
    from orchestrator.stages import StagedCalibration

    _err(formatting.output_folder(api.output_folder(workflow, list(overrides), out)))
    with progress.rounds_bar() as update:
        outcome = api.calibrate(
            workflow,
            list(overrides),
            out=out,
            executor=executor_kind,
            workers=workers,
            scheduler=scheduler,
            keep_going=keep_going,
            on_progress=update,
            handle_signals=True,
        )
    if isinstance(outcome, StagedCalibration):
        _out(formatting.staged(outcome, fmt))
        if outcome.ok:
            return 0
        return STOPPED if outcome.message == "stopped on request" else 1
    if isinstance(outcome, Calibration):
        _out(formatting.calibration(outcome, fmt))
        return STOPPED if outcome.stopped else 0
    raise TypeError(f"api.calibrate returned a {type(outcome).__name__}")


def analyse(out: Path, fmt: str) -> int:
    """Redo the calibration analysis of OUT from its ledger, running nothing."""
    from orchestrator import api

    _out(formatting.calibration(api.analyse(out), fmt))
    return 0


def ask(workflow, overrides, state, count, show_result) -> int:
    """Print the next parameter sets to run as JSON (for batch scripts); [] when done."""
    from orchestrator import api

    if show_result:
        _out(formatting.to_json(api.state_result(workflow, list(overrides), state).to_json()))
    else:
        _out(formatting.to_json(api.ask(workflow, list(overrides), state, count)))
    return 0


def tell(workflow, overrides, state, params, measures, failed, level, cost) -> int:
    """Record what one parameter set measured (or how it failed) in the state file."""
    from orchestrator import api

    told = api.tell(
        workflow,
        list(overrides),
        state,
        _json("--params", params),
        _json("--measures", measures) if measures is not None else None,
        failed,
        level,
        cost,
    )
    _err(formatting.told(told, state))
    return 0


def _json(name: str, text: str):
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise click.BadParameter(f"not JSON: {exc}", param_hint=name) from None


def report(out: Path) -> int:
    """Write OUT/report.html (self-contained) and OUT/summary.md/.json of a calibration."""
    from orchestrator import api

    _out(formatting.paths(api.report(out)))
    return 0


def fidelity(
    workflow, overrides, experiment, seeds, workers, out, apply_to, fidelities_to, sets, fmt
) -> int:
    """Run WORKFLOW's fidelity ladder with several seeds; table, charts, recommendation.

    Writes OUT/fidelity/<experiment>/ (fidelity.csv, fidelity.json, charts; with --sets
    fidelity.md); exits 130 when stopped (rerun to resume: finished runs are cached in
    OUT's ledger), 1 when --fidelities found no rung that is cheaper and follows.
    """
    from orchestrator import api

    _err(formatting.output_folder(api.output_folder(workflow, list(overrides), out)))
    with progress.rounds_bar() as update:
        ladder = api.fidelity(
            workflow,
            experiment,
            overrides=list(overrides),
            seeds=seeds,
            out=out,
            workers=workers,
            on_progress=update,
            handle_signals=True,
            apply_to=apply_to,
            fidelities_to=fidelities_to,
            sets=_listed(sets) if sets is not None else None,
        )
    if apply_to is not None and not ladder.stopped:
        _err(formatting.wrote(apply_to))
    _out(formatting.ladder(ladder, fmt))
    if ladder.stopped:
        return STOPPED
    if fidelities_to is not None:
        if ladder.fidelities.levels is None:
            _err(f"error: {fidelities_to} not written: {ladder.fidelities.reason}\n")
            return 1
        _err(formatting.wrote(fidelities_to))
    return 0


def new(material: str, tests: str, radius: float, grade: str, output, force: bool) -> int:
    """Write a commented workflow for MATERIAL and the chosen tests (to fill in).

    Every geometry key of each test is shown with its default and meaning; the targets
    are placeholders. `demcal check` accepts the file as written.
    """
    from orchestrator import api

    kinds = [t.strip() for t in tests.split(",") if t.strip()]
    written = api.new_workflow(material, kinds, radius, grade, output, overwrite=force)
    if written.path is None:
        _out(written.text)
    else:
        _err(formatting.wrote(written.path))
    return 0


def describe(kind: str, fmt: str) -> int:
    """What experiment KIND takes and measures: geometry keys, measures, chapter section."""
    from orchestrator import api

    _out(formatting.description(api.describe(kind), fmt))
    return 0


def qualify(
    workflow, overrides, experiment, seeds, sets, knobs, workers, out, report_only, fmt
) -> int:
    """Qualify an experiment's deck for calibration against half a typical lab band.

    Measures seed scatter, the deviation from one more faithful rung per knob, cost and
    sensitivity (low and high friction sets); writes OUT/qualify/<experiment>/ (csv,
    json, md, png). Resumable: finished runs are cached in OUT's ledger. Exits 0 when
    every judged measure qualifies, 1 when one does not (or is incomplete), 130 when
    stopped.
    """
    from orchestrator import api

    _err(formatting.output_folder(api.output_folder(workflow, list(overrides), out)))
    with progress.rounds_bar() as update:
        result = api.qualify(
            workflow,
            experiment,
            overrides=list(overrides),
            seeds=seeds,
            sets=_listed(sets),
            knobs=_listed(knobs) if knobs else None,
            out=out,
            workers=workers,
            run=not report_only,
            on_progress=update,
            handle_signals=not report_only,
            command=_qualify_command(workflow, overrides, experiment, seeds, sets, knobs, out),
        )
    _out(formatting.qualification(result, fmt))
    return STOPPED if result.stopped else 0 if result.qualifies else 1


def _qualify_command(workflow, overrides, experiment, seeds, sets, knobs, out) -> str:
    """The command that gives this qualification's table, for its report."""
    parts = ["demcal qualify", str(workflow)]
    parts += [f"--set {item}" for item in overrides]
    parts += [f"--experiment {experiment}"] if experiment else []
    parts += [f"--seeds {seeds}", f"--sets {sets}"]
    parts += [f"--knobs {knobs}"] if knobs else []
    parts += [f"--out {out}"] if out else []
    return " ".join(parts)


def _listed(text: str) -> list[str]:
    return [part.strip() for part in text.split(",") if part.strip()]


# --- the table ---------------------------------------------------------------------------

#: name -> (the command, its arguments and options)
COMMANDS: dict[str, tuple[Callable[..., int], list]] = {
    "check": (check, options.CHECK),
    "render": (render, options.RENDER),
    "run": (run, options.RUN),
    "view": (view, options.VIEW),
    "density": (density, options.DENSITY),
    "measure-photo": (measure_photo, options.MEASURE_PHOTO),
    "sweep": (sweep, options.SWEEP),
    "status": (status, options.STATUS),
    "results": (results, options.RESULTS),
    "calibrate": (calibrate, options.CALIBRATE),
    "analyse": (analyse, options.ANALYSE),
    "ask": (ask, options.ASK),
    "tell": (tell, options.TELL),
    "report": (report, options.REPORT),
    "fidelity": (fidelity, options.FIDELITY),
    "new": (new, options.NEW),
    "describe": (describe, options.DESCRIBE),
    "qualify": (qualify, options.QUALIFY),
}

for _name, (_command, _params) in COMMANDS.items():
    for _param in reversed(_params):
        _command = _param(_command)
    cli.add_command(click.command(_name)(_command))


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status so tests can call it in-process."""
    try:
        return int(cli.main(args=argv, prog_name="demcal", standalone_mode=False) or 0)
    except click.exceptions.Abort:
        click.echo("error: aborted", err=True)
        return 130
    except click.ClickException as exc:
        exc.show()
        return exc.exit_code
    except Error as exc:
        if _State.debug:
            raise
        click.echo(f"error: {exc}", err=True)
        return 2


if __name__ == "__main__":
    sys.exit(main())
