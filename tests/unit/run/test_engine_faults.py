"""Engine faults through a whole run (worker, pipeline, engine) with a fake engine, and
the supervision that keeps engines from outliving their launcher.

The log-only classification is in test_engine.py; the real engine's broken deck,
timeout and missing executable are in tests/smoke/test_engine_failures.py.
"""

import os
import signal
import subprocess
import sys
import time

import pytest

from orchestrator.layout import FINAL_DUMP, LEDGER_NAME, RUN_RESULT_NAME, RUNS_DIR
from orchestrator.run import pipeline
from orchestrator.run.rundir import RunDir
from orchestrator.run.runspec import build_specs
from orchestrator.run.supervise import SUPERVISOR_KILLED, supervised
from orchestrator.run.worker import run_task
from orchestrator.sweep.ledger import Ledger
from orchestrator.workflow.load import load_workflow
from tests.conftest import REPO
from tests.fake_engine import calls, fake_engine, poll, set_mode, sleepers
from tests.sweep_workflow import workflow_data, write_workflow


def prepared(tmp_path, mode: str, timeout_s: float = 20):
    engine = fake_engine(tmp_path / "engine", mode)
    data = workflow_data(engine={"executable": str(engine), "timeout_s": timeout_s})
    (spec,) = build_specs(load_workflow(data))
    return engine, spec, RunDir.create(tmp_path / "runs", spec)


FAULTS = [
    ("error", "engine_error", "Unknown command"),
    ("segv", "nonzero_exit", "SIGSEGV"),
    ("nodump", "engine_error", f"wrote no {FINAL_DUMP}"),
    ("truncated", "measure_error", "truncated"),
    ("nan", "unstable", "non-finite KinEng"),
]


@pytest.mark.parametrize(("mode", "kind", "says"), FAULTS)
def test_each_engine_fault_is_a_failed_result_with_its_kind(tmp_path, mode, kind, says):
    _, spec, run = prepared(tmp_path, mode)
    outcome = run_task(spec, str(run.path), "final", None)
    result = outcome.result
    assert (result.status, result.failure_kind) == ("failed", kind), result.failure_reason
    assert says in result.failure_reason
    assert not result.measures
    assert (run.path / RUN_RESULT_NAME).exists()


def test_a_hang_that_ignores_sigterm_is_killed_at_the_timeout(tmp_path):
    engine, spec, run = prepared(tmp_path, "hang", timeout_s=1.0)
    start = time.monotonic()
    result = run_task(spec, str(run.path), "final", None).result
    assert result.failure_kind == "timeout" and "1 s" in result.failure_reason
    assert time.monotonic() - start < 1.0 + 5.0 + 3.0  # SIGTERM ignored: SIGKILL after 5 s
    assert poll(lambda: not sleepers(engine), 3.0)


def test_a_run_that_writes_no_final_frame_never_measures_an_old_one(tmp_path):
    """Before: the second run "completed" with the first run's measures."""
    engine, spec, run = prepared(tmp_path, "complete")
    first = run_task(spec, str(run.path), "final", None).result
    assert first.status == "complete"
    set_mode(engine, "nodump")
    again = pipeline.execute(spec, run.path, prepared=run.prepared())
    assert (again.status, again.failure_kind) == ("failed", "engine_error")
    assert f"wrote no {FINAL_DUMP}" in again.failure_reason


def test_a_final_frame_older_than_the_engine_start_is_refused(tmp_path):
    dump = tmp_path / FINAL_DUMP
    dump.write_text("old")
    now = time.time()
    os.utime(dump, (now - 60, now - 60))
    with pytest.raises(pipeline.SimulationError, match="older than this run"):
        pipeline._check_fresh(dump, now)
    pipeline._check_fresh(dump, now - 60.5)  # within the clock slack


def test_the_supervisor_holds_the_time_limit_without_the_parent(tmp_path):
    """The limit is kept by ``timeout``, not by this process: a hang ignoring SIGTERM,
    started without any waiting by us, is killed at limit + kill-after."""
    engine = fake_engine(tmp_path / "engine", "hang")
    (tmp_path / "run").mkdir()
    argv = supervised([str(engine), "-in", "deck.in"], 0.5, kill_after_s=0.5, margin_s=0.0)
    start = time.monotonic()
    proc = subprocess.Popen(argv, cwd=tmp_path / "run", start_new_session=True)
    assert poll(lambda: proc.poll() is not None, 10.0)
    assert proc.returncode in SUPERVISOR_KILLED
    assert time.monotonic() - start < 5.0
    assert poll(lambda: not sleepers(engine), 3.0)


def sweep_process(workflow, out) -> subprocess.Popen:
    argv = [sys.executable, "-m", "orchestrator", "sweep", str(workflow), "--out", str(out)]
    return subprocess.Popen(
        [*argv, "--workers", "2"],
        env={**os.environ, "PYTHONPATH": str(REPO)},
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


def statuses(out) -> dict[str, str]:
    if not (out / LEDGER_NAME).exists():
        return {}
    try:
        with Ledger.of(out, create=False) as ledger:
            return {r["id"]: r["status"] for r in ledger.rows()}
    except Exception:  # the schema is not written yet
        return {}


def test_kill_9_of_a_sweep_leaves_no_engine_and_the_resume_runs_only_the_interrupted(tmp_path):
    """Before: the engines kept running under PID 1 (a hung one forever)."""
    engine = fake_engine(tmp_path / "engine", "complete-then-sleep:2")
    workflow = write_workflow(tmp_path, engine={"executable": str(engine), "timeout_s": 600})
    out = tmp_path / "out"
    proc = sweep_process(workflow, out)
    try:
        ready = poll(
            lambda: (
                len(sleepers(engine)) == 2 and list(statuses(out).values()).count("complete") == 2
            ),
            120.0,
        )
        assert ready, f"no two sleeping engines and two complete runs: {statuses(out)}"
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    killed = time.monotonic()
    assert poll(lambda: not sleepers(engine), 3.0), f"engines left: {sleepers(engine)}"
    took = time.monotonic() - killed
    print(f"no engine left {took:.2f} s after kill -9")
    assert took < 2.0
    state = statuses(out)
    interrupted = sorted(i for i, s in state.items() if s == "running")
    done = {
        i: (out / RUNS_DIR / i / RUN_RESULT_NAME).read_bytes()
        for i, s in state.items()
        if s == "complete"
    }
    assert len(interrupted) == 2 and len(done) == 2
    before = calls(engine)
    set_mode(engine, "complete")
    resumed = sweep_process(workflow, out)
    assert resumed.wait(timeout=120) == 0
    assert sorted(calls(engine)[len(before) :]) == interrupted
    assert set(statuses(out).values()) == {"complete"}
    for run_id, text in done.items():
        assert (out / RUNS_DIR / run_id / RUN_RESULT_NAME).read_bytes() == text
