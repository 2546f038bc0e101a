"""``demcal report OUT``: one self-contained HTML file (images embedded, opens offline),
plus a short Markdown and JSON summary for scripts.

It reads what the calibration wrote, never runs anything: the staged summary
(``stages.json`` and each ``stages/<name>/stage.json``) or a single calibration
(``calibration/calibration.json``), the figures beside them, the run ledgers for the
run statistics, and any figure under ``fidelity/``.
"""

from __future__ import annotations

import base64
import json
from collections import Counter
from dataclasses import asdict
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import jinja2

from orchestrator.errors import ConfigError
from orchestrator.layout import (
    CALIBRATION_DIR,
    CALIBRATION_RESULT_NAME,
    FIDELITY_DIR,
    REPORT_NAME,
    STAGES_SUMMARY,
    SUMMARY_JSON,
    SUMMARY_MD,
    WORKFLOW_COPY,
    ledger_path,
)
from orchestrator.sweep.ledger import Ledger
from orchestrator.sweep.run_warnings import folder_warnings
from orchestrator.workflow.replicates import DEFAULT_CONFIDENCE, band

TEMPLATE_NAME = "report.html.j2"


def write_report(out_dir: str | Path) -> list[Path]:
    out_dir = Path(out_dir)
    sections = _sections(out_dir)
    if not sections:
        raise ConfigError(
            f"{out_dir}: nothing to report: no {STAGES_SUMMARY} and no "
            f"{CALIBRATION_DIR}/{CALIBRATION_RESULT_NAME}"
            " (run demcal calibrate first)"
        )
    workflow = _workflow_copy(out_dir, sections)
    final = _final(out_dir, sections)
    statistics = _statistics([Path(s["dir"]) for s in sections])
    context = {
        "title": workflow.get("name", out_dir.name),
        "generated": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "workflow_json": json.dumps(workflow, indent=2),
        "material": workflow.get("material", {}),
        "contact": workflow.get("contact", {}),
        "sections": sections,
        "final": final,
        "statistics": statistics,
        "fidelity": [_embed(p) for p in sorted((out_dir / FIDELITY_DIR).glob("*.png"))],
        "replicate_targets": replicate_targets(workflow),
    }
    html = _environment().get_template(TEMPLATE_NAME).render(**context)
    paths = [out_dir / REPORT_NAME, out_dir / SUMMARY_MD, out_dir / SUMMARY_JSON]
    paths[0].write_text(html)
    summary = {
        "workflow": context["title"],
        "final_parameters": final["values"],
        "uncertainty": final["extents"],
        "stages": [
            {
                "name": s["name"],
                "method": s["method"],
                "verdict": s["verdict"],
                "values": s["values"],
                "wall_s": s["wall_s"],
                "warnings": {w["kind"]: w["runs"] for w in s["warnings"]},
            }
            for s in sections
        ],
        "statistics": statistics,
    }
    paths[2].write_text(json.dumps(summary, indent=2, default=float))
    paths[1].write_text(_markdown(summary))
    return paths


def _sections(out_dir: Path) -> list[dict[str, Any]]:
    staged = out_dir / STAGES_SUMMARY
    if staged.exists():
        data = json.loads(staged.read_text())
        return [_stage_section(s) for s in data["stages"]]
    single = out_dir / CALIBRATION_DIR / CALIBRATION_RESULT_NAME
    if single.exists():
        result = json.loads(single.read_text())
        return [
            _stage_section(
                {
                    "name": "calibration",
                    "method": result.get("method", "calibration"),
                    "verdict": result["verdict"],
                    "values": result["parameters"],
                    "fixed": {},
                    "details": result,
                    "out_dir": str(out_dir),
                }
            )
        ]
    return []


def _stage_section(stage: dict[str, Any]) -> dict[str, Any]:
    directory = Path(stage["out_dir"])
    details = stage.get("details", {})
    figures = [_embed(p) for p in sorted((directory / CALIBRATION_DIR).glob("*.png"))]
    checks = []
    for label, check in details.get("checks", {}).items():
        for measure, c in check.get("targets", {}).items():
            checks.append({"experiment": label, "measure": measure, **c})
        if check.get("status") != "complete":
            checks.append({"experiment": label, "measure": "-", "failure": check.get("failure")})
    solution = details.get("solution")
    return {
        "name": stage["name"],
        "method": stage["method"],
        "verdict": stage["verdict"],
        "values": stage.get("values", {}),
        "fixed": stage.get("fixed", {}),
        "wall_s": stage.get("wall_s"),
        "extents": details.get("feasible_extent", {}),
        "predicted": details.get("predicted", {}),
        "advice": details.get("advice", ""),
        "stop_reason": details.get("stop_reason", ""),
        "checks": checks,
        "density_runs": solution["runs"] if solution else [],
        "figures": figures,
        "warnings": [asdict(w) for w in folder_warnings(directory)],
        "dir": str(directory),
    }


def _workflow_copy(out_dir: Path, sections) -> dict:
    for candidate in [out_dir / WORKFLOW_COPY, out_dir / CALIBRATION_DIR / WORKFLOW_COPY] + [
        Path(s["dir"]) / CALIBRATION_DIR / WORKFLOW_COPY for s in sections
    ]:
        if candidate.exists():
            return json.loads(candidate.read_text())
    return {}


def replicate_targets(workflow: dict) -> list[dict[str, Any]]:
    """The targets given as lab replicates, with the statistics of their band."""
    rows = []
    for experiment in workflow.get("experiments", []):
        for measure, target in (experiment.get("targets") or {}).items():
            if not isinstance(target, dict) or not target.get("replicates"):
                continue
            b = band(
                target["replicates"],
                target.get("confidence") or DEFAULT_CONFIDENCE,
                target.get("error_floor"),
            )
            rows.append(
                {
                    "experiment": experiment.get("name") or experiment.get("kind", "?"),
                    "measure": measure,
                    "n": b.n,
                    "mean": b.mean,
                    "std": b.std,
                    "t": b.t,
                    "half_width": b.half_width,
                    "confidence": b.confidence,
                    "error_floor": b.error_floor,
                    "floored": b.floored,
                    "error": b.error,
                    "replicates": list(target["replicates"]),
                    "measured_from": target.get("measured_from") or "",
                }
            )
    return rows


def _final(out_dir: Path, sections) -> dict[str, Any]:
    values, extents = {}, {}
    for s in sections:
        values.update(s["values"])
        extents.update({k: v for k, v in s["extents"].items() if k in s["values"]})
    staged = out_dir / STAGES_SUMMARY
    if staged.exists():
        data = json.loads(staged.read_text())
        values = data.get("final_parameters", values)
        stopped = data.get("message", "")
    else:
        stopped = ""
    return {"values": values, "extents": extents, "stopped": stopped}


def _statistics(directories: list[Path]) -> dict[str, Any]:
    """Runs, failures by kind and CPU time over the ledgers of the sections' folders."""
    statuses: Counter = Counter()
    failures: Counter = Counter()
    cpu = 0.0
    for directory in directories:
        if not ledger_path(directory).exists():
            continue
        with Ledger.of(directory, create=False) as ledger:
            rows = ledger.rows()
        for row in rows:
            statuses[row["status"]] += 1
            if row["status"] == "failed":
                failures[row["failure_kind"] or "unknown"] += 1
            cpu += row["wall_time_s"] or 0.0
    return {
        "runs": sum(statuses.values()),
        "by_status": dict(statuses),
        "failures_by_kind": dict(failures),
        "cpu_time_s": cpu,
    }


def _embed(path: Path) -> dict[str, str]:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return {"name": path.name, "src": f"data:image/png;base64,{data}"}


def _markdown(summary: dict) -> str:
    lines = [
        f"# {summary['workflow']}",
        "",
        "| stage | method | verdict | values | wall s |",
        "| --- | --- | --- | --- | --- |",
    ]
    for s in summary["stages"]:
        values = ", ".join(f"{k}={v:.4g}" for k, v in s["values"].items()) or "-"
        wall = "-" if s.get("wall_s") is None else f"{s['wall_s']:.0f}"
        lines.append(f"| {s['name']} | {s['method']} | {s['verdict']} | {values} | {wall} |")
    for s in summary["stages"]:
        if s["warnings"]:
            counts = ", ".join(f"{k} in {n} runs" for k, n in s["warnings"].items())
            lines += ["", f"Warnings of {s['name']}: {counts}"]
    lines += ["", "Final parameters:", ""]
    for name, value in summary["final_parameters"].items():
        extent = summary["uncertainty"].get(name)
        span = f" (feasible {extent[0]:.4g} .. {extent[1]:.4g})" if extent else ""
        lines.append(f"- {name} = {value:.4g}{span}")
    st = summary["statistics"]
    lines += [
        "",
        f"{st['runs']} runs, failures {st['failures_by_kind'] or 'none'}, "
        f"CPU time {st['cpu_time_s']:.0f} s",
        "",
    ]
    return "\n".join(lines)


def _environment() -> jinja2.Environment:
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(Path(__file__).parent)),
        undefined=jinja2.StrictUndefined,
        autoescape=True,
    )
    env.filters["num"] = lambda v: f"{v:.4g}" if isinstance(v, int | float) else str(v)
    return env
