"""Shared pieces of the issue-8 benchmarks: a smoke workflow with an explicit fidelity
ladder, run through ``orchestrator.fidelity.run.run_ladder`` (so every run is cached in a
ledger and a rerun only redraws), and its report copied to bench/out/<name>/.

Runs go to a scratch ledger (default /tmp/demcal-bench/<name>), never into the repo.
"""

from __future__ import annotations

import json
import logging
import shutil
import sys
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
BENCH_OUT = REPO / "bench" / "out"
SCRATCH = Path("/tmp/demcal-bench")


def smoke_data(kind: str = "lifting_cylinder") -> dict:
    return yaml.safe_load((REPO / "workflows" / f"{kind}_smoke.yaml").read_text())


def rung(name: str, knob: str, reference: bool = False, **overrides) -> dict:
    """A rung; ``overrides`` use ``__`` for dots (``experiment__geometry__particles=300``)."""
    paths = {key.replace("__", "."): value for key, value in overrides.items()}
    return {"name": name, "knob": knob, "overrides": paths, "reference": reference}


def run(data: dict, name: str, seeds: int, *, out: Path | None = None, **ladder):
    """Run ``data`` with ``fidelity_ladder = ladder``; copy the report to bench/out/name/."""
    from orchestrator.fidelity.run import run_ladder

    logging.basicConfig(level=logging.WARNING, format="%(levelname)s: %(message)s")
    data = {**data, "fidelity_ladder": ladder}
    report = run_ladder(data, out=out or SCRATCH / name, seeds=seeds)
    publish(report, name)
    return report


def publish(report, name: str) -> Path:
    """Copy the table, the summary and the charts of a ladder to bench/out/<name>/."""
    target = BENCH_OUT / name
    target.mkdir(parents=True, exist_ok=True)
    for path in report.files:
        shutil.copy2(path, target / path.name)
    return target


def run_dirs(report, rung_name: str) -> list[Path]:
    """The run directories of one rung."""
    return [report.out_dir / d for d in report.runs.get(rung_name, [])]


def write_json(name: str, data) -> Path:
    path = BENCH_OUT / f"{name}.json"
    path.write_text(json.dumps(data, indent=2, default=float))
    return path


def markdown(rows: list[dict], columns: list[str]) -> str:
    """A GitHub table of ``rows`` (floats to 4 significant digits)."""

    def cell(value):
        if isinstance(value, float):
            return f"{value:.4g}"
        return "" if value is None else str(value)

    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(cell(r.get(c)) for c in columns) + " |" for r in rows]
    return "\n".join(lines)
