"""What the ``demcal`` commands print: pure functions from API results to text.

Each function returns exactly what its command writes, final newline included, so the
wording users script against is unit-tested on constructed results without running
anything. ``fmt`` is the command's ``--format``: ``json`` or ``table`` (text).
Heavy modules are imported inside the functions (or only for typing) so that
``demcal --help`` starts fast.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from orchestrator.layout import CALIBRATION_DIR

if TYPE_CHECKING:
    from orchestrator.calibrate.density import DensitySolution
    from orchestrator.calibrate.loop import Calibration
    from orchestrator.experiments.describe import ExperimentDescription
    from orchestrator.fidelity.qualify_run import Qualification
    from orchestrator.fidelity.report import LadderReport
    from orchestrator.run.pipeline import RunResult
    from orchestrator.stages import StagedCalibration
    from orchestrator.workflow.schema import Workflow


def to_json(data: Any) -> str:
    """Indented JSON; numpy numbers become floats."""
    return json.dumps(data, indent=2, default=float) + "\n"


def number(value: Any) -> str:
    """A float to four significant digits; anything else as ``str``."""
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def _values(values: dict[str, Any]) -> str:
    return ", ".join(f"{k}={number(v)}" for k, v in values.items())


def paths(written: Iterable[Path]) -> str:
    """One path a line (decks rendered, files written); nothing for none."""
    return "".join(f"{p}\n" for p in written)


def warning(message: str) -> str:
    return f"warning: {message}\n"


def checked(workflow: Workflow) -> str:
    return f"ok: {workflow.name}: {len(workflow.experiments)} experiment(s)\n"


def told(count: int, state: Path) -> str:
    return f"told: {count} result(s) in {state}\n"


def wrote(path: Path) -> str:
    return f"wrote {path}\n"


def output_folder(path: Path) -> str:
    """Where a command that runs the engine writes, said before it writes anything."""
    return f"output: {path}\n"


def run_failures(results: list[RunResult]) -> str:
    """One ``error:`` line per failed run, for stderr (the table on stdout says FAILED)."""
    return "".join(
        f"error: {r.label} failed ({r.failure_kind or 'unknown'}): "
        f"{' '.join(str(r.failure_reason or 'no reason recorded').split())}\n"
        for r in results
        if r.status != "complete"
    )


# --- single runs ------------------------------------------------------------------------


def runs(results: list[RunResult], fmt: str) -> str:
    """``demcal run``: each run's measures, and their comparison with the targets."""
    if fmt == "json":
        return to_json([r.summary() for r in results])
    return run_table(results)


def run_table(results: list[RunResult]) -> str:
    lines = []
    for r in results:
        if r.status != "complete":
            lines.append(f"{r.label}: FAILED ({r.failure_kind}) {r.failure_reason}")
            continue
        took = f" in {r.wall_time_s:.1f} s" if r.wall_time_s is not None else ""
        lines.append(f"{r.label}: complete{took} ({r.run_dir})")
        experiment_units = units(r.experiment)
        for name, value in r.measures.items():
            line = f"  {name:<16} {number(value):>10} {experiment_units.get(name, '')}"
            if name in r.targets:
                t = r.targets[name]
                verdict = "inside" if t["within"] else "outside"
                line += (
                    f"   target {number(t['target'])} +- {number(t['error'])}: {verdict} "
                    f"({t['normalised']:+.1f} errors)"
                )
            lines.append(line)
    return "\n".join(lines) + "\n"


def units(kind: str) -> dict[str, str]:
    """The units an experiment kind's measures are shown with (none for 1 and bool)."""
    from orchestrator.experiments import get_experiment

    measures = get_experiment(kind).measures
    return {name: unit for name, unit in measures.items() if unit not in ("1", "bool")}


def photo_measures(measures: dict[str, float | None], fmt: str) -> str:
    """``demcal measure-photo``: one measure a line, ``-`` where none was found."""
    if fmt == "json":
        return to_json(measures)
    return "".join(
        f"{name:<16} {number(value) if value is not None else '-'}\n"
        for name, value in measures.items()
    )


def density(solution: DensitySolution, fmt: str) -> str:
    return to_json(solution.to_json()) if fmt == "json" else solution.describe() + "\n"


def ladder(report: LadderReport, fmt: str) -> str:
    return to_json(report.to_json()) if fmt == "json" else report.describe() + "\n"


def qualification(result: Qualification, fmt: str) -> str:
    """``demcal qualify``: the verdict and cost tables, and where the report is."""
    if fmt == "json":
        return to_json(result.to_json())
    where = f"report: {result.report_dir}\n" if result.files else ""
    stopped = "stopped: rerun the same command to resume\n" if result.stopped else ""
    return result.markdown() + stopped + where


# --- sweeps -------------------------------------------------------------------------


def sweep_status(data: dict[str, Any], fmt: str) -> str:
    """``demcal status`` and ``demcal sweep``: counts by status, then each failure."""
    if fmt == "json":
        return to_json(data)
    counts = ", ".join(f"{n} {status}" for status, n in data["counts"].items() if n)
    lines = [f"{data['out_dir']}: {counts or 'no runs'}"]
    if "cached" in data:
        lines[0] += f" ({data['ran']} run now, {data['cached']} cached)"
    for f in data["failures"]:
        lines.append(
            f"  failed {f['id'][:12]} {f['label']} [{_values(f['parameters'])}] "
            f"seed={f['seed']}: {f['failure_kind']}: {f['failure_reason']}"
        )
    return "\n".join(lines) + "\n"


def exported(rendered: str | Path) -> str:
    """``demcal results``: the table as text, or the path it was written to."""
    text = str(rendered)
    if isinstance(rendered, Path) or not text.endswith("\n"):
        text += "\n"
    return text


# --- calibrations -----------------------------------------------------------------------


def calibration(result: Calibration, fmt: str) -> str:
    """``demcal calibrate`` (one calibration) and ``demcal analyse``."""
    data = result.to_json()
    if fmt == "json":
        return to_json(data)
    lines = [
        f"verdict: {data['verdict']}  ({data['runs']} runs, {data['failed_runs']} failed; "
        f"{data['stop_reason']})",
        "parameters:",
    ]
    open_extent = (data.get("not_excluded") or {}).get("extent", {})
    for name, value in data["parameters"].items():
        low, high = data["feasible_extent"].get(name, (None, None))
        extent = f"   feasible {low:.4g} .. {high:.4g}" if low is not None else ""
        if name in open_extent and list(open_extent[name]) != [low, high]:
            extent += "   not excluded {:.4g} .. {:.4g}".format(*open_extent[name])
        lines.append(f"  {name:<22} {value:.4g}{extent}")
    lines.append("predicted:")
    targets = result.calibrator.targets
    for name, value in data["predicted"].items():
        t = targets[name]
        verdict = "inside" if abs(value - t.value) <= t.error else "outside"
        lines.append(f"  {name:<22} {value:.4g}   target {t.value:g} +- {t.error:g}: {verdict}")
    if data.get("probability_in_band") is not None:
        lines.append(
            f"probability that the answer's noise-free measures are in every band: "
            f"{data['probability_in_band']:.2f}"
        )
    if data["advice"]:
        lines.append(f"advice: {data['advice']}")
    for kind, w in data.get("warnings", {}).items():
        lines.append(f"warning: {kind} in {w['runs']} engine runs ({w['meaning']})")
    lines.append(f"report: {result.out_dir / CALIBRATION_DIR}")
    return "\n".join(lines) + "\n"


def staged(result: StagedCalibration, fmt: str) -> str:
    """``demcal calibrate`` on a workflow with stages: one line a stage, then the final."""
    data = result.to_json()
    if fmt == "json":
        return to_json(data)
    lines = []
    for stage in data["stages"]:
        values = _values(stage["values"]) or "-"
        wall = f"  ({stage['wall_s']:.0f} s)" if stage.get("wall_s") is not None else ""
        lines.append(
            f"stage {stage['name']:<14} {stage['method']:<9} {stage['verdict']:<13} {values}{wall}"
        )
    lines.append("final: " + _values(data["final_parameters"]))
    if data["message"]:
        lines.append(f"stopped: {data['message']}")
    lines.append(f"report: demcal report {data['out_dir']}")
    return "\n".join(lines) + "\n"


def description(d: ExperimentDescription, fmt: str) -> str:
    """``demcal describe``: the experiment's summary, chapter section, geometry keys and
    measures, as text or JSON."""
    if fmt == "json":
        from dataclasses import asdict

        return to_json(asdict(d))
    rows = [
        (k.name, "derived" if k.default is None else number(k.default), k.unit or "-", k.meaning)
        for k in d.geometry
    ]
    widths = [max(len(r[i]) for r in [("key", "default", "unit", ""), *rows]) for i in range(3)]
    import textwrap

    lines = [f"{d.kind}: {d.summary}", f"chapter: {d.chapter}", ""]
    for paragraph in d.details.split("\n\n") if d.details else []:
        for item in paragraph.splitlines():
            lines += textwrap.wrap(item, 88, subsequent_indent="  " if item[:2] == "- " else "")
        lines.append("")
    lines.append("geometry:")
    for row in [("key", "default", "unit", "meaning"), *rows]:
        cells = [c.ljust(w) for c, w in zip(row[:3], widths, strict=True)]
        lines.append("  " + "  ".join([*cells, row[3]]))
    lines += ["", "measures:"]
    width = max(len(m) for m in d.measures)
    lines += [f"  {m.ljust(width)}  {u}" for m, u in d.measures.items()]
    if d.takes_periodic_depth:
        lines += ["", "fidelity.periodic_depth: true is allowed (a periodic slice of the rig)"]
    return "\n".join(lines) + "\n"
