"""Sweeps on the real engine: SIGKILL and resume, Dask LocalCluster, a failing deck, exports.

Four-run factorials of a 150-particle lifting cylinder (about 3 s per run on one core).
"""

import json
import os
import shutil
import sqlite3
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
import pytest

from orchestrator.layout import LEDGER_NAME, RUN_RESULT_NAME, RUNS_DIR
from orchestrator.run.deck import templates_dir
from orchestrator.run.rundir import RunDir
from orchestrator.sweep.launcher import run_sweep
from orchestrator.sweep.ledger import Ledger
from tests.conftest import REPO
from tests.sweep_workflow import write_workflow

pytestmark = pytest.mark.engine

DEADLINE_S = 300.0


def sweep_process(workflow: Path, out: Path, *args: str, env=None) -> subprocess.Popen:
    """``demcal sweep`` in its own interpreter, as a user would start it."""
    argv = [sys.executable, "-m", "orchestrator", "sweep", str(workflow), "--out", str(out)]
    return subprocess.Popen(
        [*argv, *args],
        cwd=out.parent,
        env={**os.environ, "PYTHONPATH": str(REPO), **(env or {})},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def statuses(out: Path) -> dict[str, str]:
    """The ledger's run states, read the way an outside observer would (read-only)."""
    path = out / LEDGER_NAME
    if not path.exists():
        return {}
    db = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=10)
    try:
        return dict(db.execute("SELECT id, status FROM runs"))
    except sqlite3.OperationalError:  # the schema is not written yet
        return {}
    finally:
        db.close()


def wait_until(proc: subprocess.Popen, condition, what: str) -> None:
    """Poll ``condition`` while ``proc`` runs, up to DEADLINE_S; fail if it ends first."""
    deadline = time.monotonic() + DEADLINE_S
    while not condition():
        try:
            proc.wait(timeout=0.2)
        except subprocess.TimeoutExpired:
            pass
        else:
            raise AssertionError(f"the sweep ended before {what}: {proc.stderr.read()[-2000:]}")
        assert time.monotonic() < deadline, f"no {what} within {DEADLINE_S} s"


@dataclass
class Resumed:
    workflow: Path
    out: Path
    at_kill: dict[str, str]
    complete_files: dict[str, tuple[bytes, int]]
    ledger: list[dict]


@pytest.fixture(scope="module")
def resumed(tmp_path_factory) -> Resumed:
    """A 4-run sweep killed with SIGKILL while one run is complete and another running,
    then run again."""
    base = tmp_path_factory.mktemp("killed")
    workflow = write_workflow(base)
    out = base / "out"
    proc = sweep_process(workflow, out, "--workers", "2")
    try:

        def mid_way() -> bool:
            states = list(statuses(out).values())
            return states.count("complete") >= 1 and states.count("running") >= 1

        wait_until(proc, mid_way, "a complete run beside a running one")
        proc.kill()
        proc.wait()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    at_kill = statuses(out)
    complete_files = {}
    for run_id, status in at_kill.items():
        result = out / RUNS_DIR / run_id / RUN_RESULT_NAME
        finished = result.exists() and json.loads(result.read_text())["status"] == "complete"
        if status == "complete" or (status == "running" and finished):
            # a run whose worker wrote its result just before the kill, unrecorded yet,
            # is adopted from its folder on resume, not run again
            complete_files[run_id] = (result.read_bytes(), result.stat().st_mtime_ns)
    report = run_sweep(workflow, out=out, workers=2)
    assert report.ok, report.failures
    with Ledger.of(out, create=False) as ledger:
        rows = ledger.rows()
    return Resumed(workflow, out, at_kill, complete_files, rows)


def test_a_killed_sweep_resumes_and_every_run_completes_exactly_once(resumed):
    assert len(resumed.at_kill) == 4
    assert 1 <= len(resumed.complete_files) < 4
    assert "running" in resumed.at_kill.values()
    rows = {row["id"]: row for row in resumed.ledger}
    assert len(rows) == len(resumed.ledger) == 4
    assert all(row["status"] == "complete" for row in rows.values())
    run_dirs = sorted(p.name for p in (resumed.out / RUNS_DIR).iterdir())
    assert run_dirs == sorted(rows)  # one directory per run, no scratch copies
    for run_id, status in resumed.at_kill.items():
        expected = {"complete": 1, "running": 2, "pending": 1}[status]
        if run_id in resumed.complete_files:
            expected = 1
        assert rows[run_id]["attempts"] == expected, (status, rows[run_id])
    for run_id, (content, mtime) in resumed.complete_files.items():
        result = resumed.out / RUNS_DIR / run_id / RUN_RESULT_NAME
        assert (result.read_bytes(), result.stat().st_mtime_ns) == (content, mtime)
    for run_id in rows:
        run = RunDir.open(resumed.out / RUNS_DIR / run_id)
        assert run.engine_processes() == []
        assert json.loads((run.path / RUN_RESULT_NAME).read_text())["status"] == "complete"


def test_a_resumed_sweep_has_its_measures_and_a_third_run_changes_nothing(resumed):
    for row in resumed.ledger:
        assert row["measures"]["particles"] == 150
        assert 5.0 < row["measures"]["aor_deg"] < 60.0
    report = run_sweep(resumed.workflow, out=resumed.out, workers=2)
    assert report.progress.cached == 4 and report.progress.finished == 0


def test_a_dask_local_cluster_gives_the_same_ledger_as_the_local_pool(resumed, tmp_path):
    out = tmp_path / "dask"
    report = run_sweep(resumed.workflow, out=out, executor="dask", workers=2)
    assert report.ok, report.failures
    with Ledger.of(out, create=False) as ledger:
        dask_rows = {row["id"]: row for row in ledger.rows()}
    local_rows = {row["id"]: row for row in resumed.ledger}
    assert dask_rows.keys() == local_rows.keys()
    for run_id, row in local_rows.items():
        assert dask_rows[run_id]["measures"] == row["measures"]  # bit-identical
        assert dask_rows[run_id]["parameters"] == row["parameters"]


def test_the_results_export_as_csv_and_parquet(resumed, tmp_path):
    from orchestrator.cli.commands import main

    target = tmp_path / "runs.parquet"
    assert main(["results", str(resumed.out), "--format", "parquet", "--output", str(target)]) == 0
    frame = pd.read_parquet(target)
    assert len(frame) == 4 and set(frame["status"]) == {"complete"}
    by_id = {row["id"]: row["measures"]["aor_deg"] for row in resumed.ledger}
    assert dict(zip(frame["run_id"], frame["aor_deg"], strict=True)) == by_id
    csv = tmp_path / "runs.csv"
    assert main(["results", str(resumed.out), "--format", "csv", "--output", str(csv)]) == 0
    pd.testing.assert_frame_equal(
        pd.read_csv(csv)[["run_id", "aor_deg"]], frame[["run_id", "aor_deg"]]
    )


def test_a_deck_that_errors_is_recorded_failed_while_the_others_complete(tmp_path):
    templates = tmp_path / "templates"
    shutil.copytree(templates_dir(), templates)
    deck = templates / "lifting_cylinder.in.j2"
    first, rest = deck.read_text().split("\n", 1)
    broken = "{% if friction[0] > 0.55 %}demcal_no_such_command{% endif %}\n"
    deck.write_text(f"{first}\n{broken}{rest}")
    design = {"kind": "full_factorial", "levels": {"sliding_friction": [0.4, 0.5, 0.6]}}
    workflow = write_workflow(tmp_path, design=design)
    out = tmp_path / "out"
    proc = sweep_process(workflow, out, "--workers", "2", env={"DEMCAL_TEMPLATES": str(templates)})
    stdout, stderr = proc.communicate(timeout=DEADLINE_S)
    assert proc.returncode == 1, stderr[-2000:]
    with Ledger.of(out, create=False) as ledger:
        rows = {row["parameters"]["sliding_friction"]: row for row in ledger.rows()}
    assert {k: r["status"] for k, r in rows.items()} == {
        0.4: "complete",
        0.5: "complete",
        0.6: "failed",
    }
    assert rows[0.6]["failure_kind"] == "engine_error"
    assert "demcal_no_such_command" in rows[0.6]["failure_reason"]
    assert "1 failed" in stdout and "engine_error" in stdout
