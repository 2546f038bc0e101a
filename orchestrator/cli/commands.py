"""The ``demcal`` command line: it parses arguments and calls the API, nothing more.

Data goes to stdout, messages and progress to stderr. Errors print ``error: <message>``
and exit non-zero; ``--debug`` shows the traceback.
"""

from __future__ import annotations

import json
import logging
import sys
from pathlib import Path

import click

from orchestrator.errors import Error

log = logging.getLogger("orchestrator")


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


workflow_arg = click.argument("workflow", type=click.Path(dir_okay=False, path_type=Path))
set_opt = click.option(
    "--set",
    "overrides",
    multiple=True,
    metavar="KEY=VALUE",
    help="Override a value: rolling_friction=0.2 or contact.rolling_friction=0.2.",
)
format_opt = click.option(
    "--format", "fmt", type=click.Choice(["table", "json"]), default="table", show_default=True
)


@cli.command()
@workflow_arg
@set_opt
def check(workflow: Path, overrides: tuple[str, ...]) -> None:
    """Validate WORKFLOW and the decks it implies, without running anything."""
    from orchestrator.api import check_workflow

    wf, warnings = check_workflow(workflow, list(overrides))
    for warning in warnings:
        click.echo(f"warning: {warning}", err=True)
    click.echo(f"ok: {wf.name}: {len(wf.experiments)} experiment(s)")


@cli.command()
@workflow_arg
@set_opt
@click.option("--experiment", "experiments", multiple=True, help="Only this experiment.")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), required=True)
def render(workflow: Path, overrides, experiments, out: Path) -> None:
    """Write the decks of WORKFLOW into OUT/<experiment>/ without running them."""
    from orchestrator.api import render_decks

    for deck in render_decks(workflow, list(overrides), list(experiments), out):
        click.echo(str(deck))


@cli.command()
@workflow_arg
@set_opt
@click.option("--experiment", "experiments", multiple=True, help="Only this experiment.")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=None)
@format_opt
def run(workflow: Path, overrides, experiments, out: Path | None, fmt: str) -> None:
    """Run each experiment of WORKFLOW once at the given values and print its measures."""
    from orchestrator.api import run_once

    update, close = _sweep_bar()
    try:
        results = run_once(
            workflow,
            list(overrides),
            list(experiments),
            out,
            on_progress=update,
            handle_signals=True,
        )
    finally:
        close()
    if fmt == "json":
        click.echo(json.dumps([r.summary() for r in results], indent=2))
    else:
        click.echo(_table(results))
    if any(r.status != "complete" for r in results):
        raise SystemExit(1)


@cli.command()
@click.argument("run_dir", type=click.Path(file_okay=False, exists=True, path_type=Path))
@click.option(
    "--out",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="PNG to write (default RUN_DIR/final.png).",
)
def view(run_dir: Path, out: Path | None) -> None:
    """Draw the final frame of a run (side and top view) to look at the scene."""
    from orchestrator.api import view_run

    click.echo(str(view_run(run_dir, out)))


@cli.command()
@workflow_arg
@set_opt
@click.option("--experiment", default=None, help="The bulk_density experiment to use.")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=None)
@click.option("--max-runs", type=int, default=4, show_default=True)
@format_opt
def density(workflow: Path, overrides, experiment, out, max_runs: int, fmt: str) -> None:
    """Find the particle density that gives WORKFLOW's target bulk density."""
    from orchestrator.api import density as solve

    solution = solve(workflow, list(overrides), experiment, out, max_runs=max_runs)
    click.echo(json.dumps(solution.to_json(), indent=2) if fmt == "json" else solution.describe())
    if not solution.converged:
        raise SystemExit(1)


def _progress_factory():
    """A tqdm bar on stderr per run, showing simulated time and the deck's phase."""
    from tqdm import tqdm

    def make(label: str):
        bar = tqdm(
            desc=label,
            unit="sim s",
            file=sys.stderr,
            leave=False,
            bar_format=("{desc}: {n:.2f} sim s [{elapsed}] {postfix}"),
        )

        def update(sim_time: float, phase: str) -> None:
            bar.n = sim_time
            bar.set_postfix_str(phase or "start", refresh=True)

        return update, bar.close

    return make


def _table(results) -> str:
    lines = []
    for r in results:
        if r.status != "complete":
            lines.append(f"{r.label}: FAILED ({r.failure_kind}) {r.failure_reason}")
            continue
        lines.append(f"{r.label}: complete in {r.wall_time_s:.1f} s ({r.run_dir})")
        experiment_units = _units(r.experiment)
        for name, value in r.measures.items():
            line = f"  {name:<16} {_fmt(value):>10} {experiment_units.get(name, '')}"
            if name in r.targets:
                t = r.targets[name]
                verdict = "inside" if t["within"] else "outside"
                line += (
                    f"   target {_fmt(t['target'])} +- {_fmt(t['error'])}: {verdict} "
                    f"({t['normalised']:+.1f} errors)"
                )
            lines.append(line)
    return "\n".join(lines)


def _units(kind: str) -> dict[str, str]:
    from orchestrator.experiments import get_experiment

    units = get_experiment(kind).measures
    return {name: unit for name, unit in units.items() if unit not in ("1", "bool")}


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


@cli.command("measure-photo")
@click.argument("image", type=click.Path(dir_okay=False, exists=True, path_type=Path))
@click.option("--px-per-m", type=float, default=None, help="Scale, for heights in metres.")
@click.option("--roi", default=None, metavar="X,Y,W,H", help="Region of interest in pixels.")
@format_opt
def measure_photo(image: Path, px_per_m: float | None, roi: str | None, fmt: str) -> None:
    """Angle of repose of the heap in a side-view photo (the simulations' algorithm)."""
    from orchestrator.measures.image_aor import image_angle_of_repose, load_image

    box = None
    if roi is not None:
        try:
            box = tuple(int(v) for v in roi.split(","))
        except ValueError:
            box = ()
        if len(box) != 4:
            raise click.BadParameter(f"expected X,Y,W,H in pixels, got {roi!r}", param_hint="--roi")
    measures = image_angle_of_repose(load_image(image), px_per_m=px_per_m, roi=box).as_measures()
    if fmt == "json":
        click.echo(json.dumps(measures, indent=2))
    else:
        for name, value in measures.items():
            click.echo(f"{name:<16} {_fmt(value) if value is not None else '-'}")


# --- sweeps ----------------------------------------------------------------------------

out_arg = click.argument("out", type=click.Path(file_okay=False, exists=True, path_type=Path))


def executor_opts(command):
    """--workers, --executor, --scheduler and --out, for every command that launches runs."""
    for option in reversed(
        [
            click.option(
                "--workers", type=click.IntRange(min=1), default=None, help="Runs at a time."
            ),
            click.option(
                "--executor", "executor_kind", type=click.Choice(["local", "dask"]), default=None
            ),
            click.option(
                "--scheduler", metavar="ADDRESS", default=None, help="A running Dask scheduler."
            ),
            click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=None),
        ]
    ):
        command = option(command)
    return command


@cli.command()
@workflow_arg
@set_opt
@executor_opts
@click.option("--retry-failed", is_flag=True, help="Run the failed runs again too.")
@format_opt
def sweep(workflow, overrides, workers, executor_kind, scheduler, out, retry_failed, fmt):
    """Run WORKFLOW's design; on an output directory of an earlier sweep, resume it.

    Exits 1 when a run failed, 130 when stopped (Ctrl-C or SIGTERM; rerun to resume).
    """
    from orchestrator.sweep.launcher import run_sweep

    update, close = _sweep_bar()
    try:
        report = run_sweep(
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
    finally:
        close()
    data = report.to_json()
    click.echo(json.dumps(data, indent=2) if fmt == "json" else _status_text(data))
    if report.stopped:
        raise SystemExit(130)
    if not report.ok:
        raise SystemExit(1)


@cli.command()
@out_arg
@format_opt
def status(out: Path, fmt: str) -> None:
    """Counts of OUT's runs by status, and the failures with their reasons."""
    from orchestrator.sweep.results import sweep_status

    data = sweep_status(out)
    click.echo(json.dumps(data, indent=2) if fmt == "json" else _status_text(data))


@cli.command()
@out_arg
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["table", "csv", "json", "parquet"]),
    default="table",
    show_default=True,
)
@click.option("--aggregate", is_flag=True, help="Mean and std over the repeats of each set.")
@click.option("--output", type=click.Path(dir_okay=False, path_type=Path), default=None)
def results(out: Path, fmt: str, aggregate: bool, output: Path | None) -> None:
    """The runs of OUT as a table, one row per run (or per parameter set, --aggregate)."""
    from orchestrator.sweep.results import render_results, results_frame

    rendered = render_results(results_frame(out, aggregate=aggregate), fmt, output)
    click.echo(str(rendered), nl=isinstance(rendered, Path) or not str(rendered).endswith("\n"))


# --- calibration -------------------------------------------------------------------------


@cli.command()
@workflow_arg
@set_opt
@executor_opts
@click.option("--keep-going", is_flag=True, help="Staged: go on after a no_overlap stage.")
@format_opt
def calibrate(workflow, overrides, workers, executor_kind, scheduler, out, keep_going, fmt):
    """Calibrate the free parameters of WORKFLOW against its targets (resumes OUT).

    A workflow with stages runs them in order (density, direct, factorial/gsmc, validate).
    Writes OUT/calibration/ (or OUT/stages/<name>/) with calibration.json and figures;
    exits 1 when a stage stopped the procedure, 130 when stopped by a signal.
    """
    from orchestrator.api import calibrate as run_calibration

    update, close = _rounds_bar()
    try:
        outcome = run_calibration(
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
    finally:
        close()
    if hasattr(outcome, "stages"):
        _show_stages(outcome, fmt)
        if not outcome.ok:
            raise SystemExit(130 if outcome.message == "stopped on request" else 1)
        return
    _show_calibration(outcome, fmt)
    if outcome.stopped:
        raise SystemExit(130)


def _show_stages(staged, fmt: str) -> None:
    data = staged.to_json()
    if fmt == "json":
        click.echo(json.dumps(data, indent=2, default=float))
        return
    lines = []
    for stage in data["stages"]:
        values = ", ".join(f"{k}={_fmt(v)}" for k, v in stage["values"].items()) or "-"
        lines.append(
            f"stage {stage['name']:<14} {stage['method']:<9} {stage['verdict']:<13} {values}"
        )
    lines.append(
        "final: " + ", ".join(f"{k}={_fmt(v)}" for k, v in data["final_parameters"].items())
    )
    if data["message"]:
        lines.append(f"stopped: {data['message']}")
    lines.append(f"report: demcal report {data['out_dir']}")
    click.echo("\n".join(lines))


@cli.command()
@out_arg
@format_opt
def analyse(out: Path, fmt: str) -> None:
    """Redo the calibration analysis of OUT from its ledger, running nothing."""
    from orchestrator.api import analyse as run_analysis

    _show_calibration(run_analysis(out), fmt)


state_opt = click.option(
    "--state",
    type=click.Path(dir_okay=False, path_type=Path),
    required=True,
    help="JSON file holding what was told so far (created by the first tell).",
)


@cli.command()
@workflow_arg
@set_opt
@state_opt
@click.option("--n", "count", type=click.IntRange(min=1), default=None, help="How many sets.")
@click.option("--result", "show_result", is_flag=True, help="Print the result instead.")
def ask(workflow, overrides, state, count, show_result) -> None:
    """Print the next parameter sets to run as JSON (for batch scripts); [] when done."""
    from orchestrator.api import ask as ask_batch
    from orchestrator.api import state_result

    if show_result:
        click.echo(json.dumps(state_result(workflow, list(overrides), state).to_json(), indent=2))
        return
    click.echo(json.dumps(ask_batch(workflow, list(overrides), state, count), indent=2))


@cli.command()
@workflow_arg
@set_opt
@state_opt
@click.option("--params", required=True, help='JSON: {"sliding_friction": 0.4, ...}')
@click.option("--measures", default=None, help='JSON: {"aor_deg": 31.2, ...}')
@click.option("--failed", default=None, metavar="KIND", help="The run failed (e.g. unstable).")
def tell(workflow, overrides, state, params, measures, failed) -> None:
    """Record what one parameter set measured (or how it failed) in the state file."""
    from orchestrator.api import tell as tell_batch

    def parsed(name, text):
        try:
            return json.loads(text)
        except json.JSONDecodeError as exc:
            raise click.BadParameter(f"not JSON: {exc}", param_hint=name) from None

    count = tell_batch(
        workflow,
        list(overrides),
        state,
        parsed("--params", params),
        parsed("--measures", measures) if measures is not None else None,
        failed,
    )
    click.echo(f"told: {count} result(s) in {state}", err=True)


@cli.command()
@out_arg
def report(out: Path) -> None:
    """Write OUT/report.html (self-contained) and OUT/summary.md/.json of a calibration."""
    from orchestrator.report.html import write_report

    for path in write_report(out):
        click.echo(str(path))


@cli.command()
@workflow_arg
@set_opt
@click.option("--experiment", default=None, help="The experiment to ladder (its name).")
@click.option("--seeds", type=click.IntRange(min=1), default=None, help="Seeds per rung.")
@click.option("--workers", type=click.IntRange(min=1), default=1, show_default=True)
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=None)
@click.option(
    "--apply",
    "apply_to",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Write a copy of WORKFLOW with the recommended fidelity here.",
)
@format_opt
def fidelity(workflow, overrides, experiment, seeds, workers, out, apply_to, fmt):
    """Run WORKFLOW's fidelity ladder with several seeds; table, charts, recommendation.

    Writes OUT/fidelity/<experiment>/ (fidelity.csv, fidelity.json, charts); exits 130
    when stopped (rerun to resume: finished runs are cached in OUT's ledger).
    """
    from orchestrator.fidelity.report import apply_recommendation
    from orchestrator.fidelity.run import run_ladder

    update, close = _rounds_bar()
    try:
        report = run_ladder(
            workflow,
            experiment,
            overrides=list(overrides),
            seeds=seeds,
            out=out,
            workers=workers,
            on_progress=update,
            handle_signals=True,
        )
    finally:
        close()
    if apply_to is not None and not report.stopped:
        written = apply_recommendation(workflow, report, apply_to, list(overrides))
        click.echo(f"wrote {written}", err=True)
    click.echo(json.dumps(report.to_json(), indent=2) if fmt == "json" else report.describe())
    if report.stopped:
        raise SystemExit(130)


def _show_calibration(calibration, fmt: str) -> None:
    data = calibration.to_json()
    if fmt == "json":
        click.echo(json.dumps(data, indent=2, default=float))
        return
    lines = [
        f"verdict: {data['verdict']}  ({data['runs']} runs, {data['failed_runs']} failed; "
        f"{data['stop_reason']})",
        "parameters:",
    ]
    for name, value in data["parameters"].items():
        low, high = data["feasible_extent"].get(name, (None, None))
        extent = f"   feasible {low:.4g} .. {high:.4g}" if low is not None else ""
        lines.append(f"  {name:<22} {value:.4g}{extent}")
    lines.append("predicted:")
    targets = calibration.calibrator.targets
    for name, value in data["predicted"].items():
        t = targets[name]
        verdict = "inside" if abs(value - t.value) <= t.error else "outside"
        lines.append(f"  {name:<22} {value:.4g}   target {t.value:g} +- {t.error:g}: {verdict}")
    if data["advice"]:
        lines.append(f"advice: {data['advice']}")
    lines.append(f"report: {calibration.out_dir / 'calibration'}")
    click.echo("\n".join(lines))


def _rounds_bar():
    """One tqdm bar per round of a calibration (each round is a small sweep)."""
    update_round, close_round = _sweep_bar()
    current = {"progress": None, "close": close_round, "update": update_round}

    def update(p) -> None:
        if current["progress"] is not p:
            current["close"]()
            current["update"], current["close"] = _sweep_bar()
            current["progress"] = p
        current["update"](p)

    return update, lambda: current["close"]()


def _status_text(data: dict) -> str:
    counts = ", ".join(f"{n} {status}" for status, n in data["counts"].items() if n)
    lines = [f"{data['out_dir']}: {counts or 'no runs'}"]
    if "cached" in data:
        lines[0] += f" ({data['ran']} run now, {data['cached']} cached)"
    for f in data["failures"]:
        values = ", ".join(f"{k}={_fmt(v)}" for k, v in f["parameters"].items())
        lines.append(
            f"  failed {f['id'][:12]} {f['label']} [{values}] seed={f['seed']}: "
            f"{f['failure_kind']}: {f['failure_reason']}"
        )
    return "\n".join(lines)


def _sweep_bar():
    """A tqdm bar on stderr over the runs of a sweep: done, failed, running, ETA."""
    from tqdm import tqdm

    bar = None

    def update(p) -> None:
        nonlocal bar
        if bar is None:
            bar = tqdm(total=p.todo, desc="sweep", unit="run", file=sys.stderr, dynamic_ncols=True)
        bar.n = p.finished
        shown = f"done={p.done} failed={p.failed} running={p.running} cached={p.cached}"
        if p.interrupted:
            shown += f" interrupted={p.interrupted}"
        bar.set_postfix_str(shown, refresh=True)

    def close() -> None:
        if bar is not None:
            bar.close()

    return update, close


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status so tests can call it in-process."""
    try:
        cli.main(args=argv, prog_name="demcal", standalone_mode=False)
    except click.exceptions.Abort:
        click.echo("error: aborted", err=True)
        return 130
    except click.ClickException as exc:
        exc.show()
        return exc.exit_code
    except SystemExit as exc:
        return int(exc.code or 0)
    except Error as exc:
        if _State.debug:
            raise
        click.echo(f"error: {exc}", err=True)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
