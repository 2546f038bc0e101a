"""Run a smoke workflow through the real CLI in-process and return its JSON entries."""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path

from orchestrator.cli.commands import main


def run_workflow(workflow: Path, out: Path, *overrides: str, command: str = "run") -> list[dict]:
    """``demcal <command> WORKFLOW --format json --out OUT --set ...``; asserts exit 0."""
    argv = [command, str(workflow), "--format", "json", "--out", str(out)]
    for item in overrides:
        argv += ["--set", item]
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        status = main(argv)
    assert status == 0, buffer.getvalue()
    return json.loads(buffer.getvalue())


def run_levels(
    workflow: Path, tmp_path_factory, parameter: str, levels, *overrides: str
) -> dict[float, dict]:
    """One run of a one-experiment WORKFLOW per level of ``parameter`` (plus the
    ``overrides``), each in its own directory: ``{level: JSON entry}``."""
    runs = {}
    for level in levels:
        out = tmp_path_factory.mktemp(f"{parameter}{level}")
        (entry,) = run_workflow(workflow, out, f"{parameter}={level}", *overrides)
        runs[level] = entry
    return runs


def run_paired(
    workflow: Path, tmp_path_factory, settings: dict, seeds, *overrides: str
) -> dict[object, list[dict]]:
    """Each setting (``{label: [override, ...]}``) of a one-experiment WORKFLOW at every
    engine seed of ``seeds`` (the same seeds at every setting, so that differences are
    paired): ``{label: [JSON entry per seed, in the order of seeds]}``."""
    runs: dict[object, list[dict]] = {}
    for label, values in settings.items():
        runs[label] = []
        for seed in seeds:
            out = tmp_path_factory.mktemp(f"{label}-seed{seed}".replace("+", "_"))
            seeded = [*values, *overrides, f"experiments.0.seed={seed}"]
            (entry,) = run_workflow(workflow, out, *seeded)
            runs[label].append(entry)
    return runs


def paired_differences(low: list[dict], high: list[dict], measure: str) -> list[float]:
    """``high - low`` of ``measure``, seed by seed."""
    return [b["measures"][measure] - a["measures"][measure] for a, b in zip(low, high, strict=True)]


def mean(values) -> float:
    values = list(values)
    return sum(values) / len(values)
