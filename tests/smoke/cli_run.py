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
