"""The sweep launcher without the engine: a stand-in task returns outcomes.

The real engine path (kill and resume, Dask, a failing deck) is in tests/smoke/test_sweep.py.
"""

import contextlib
import io
import json
import sys
import threading
from pathlib import Path

import pandas as pd
import pytest

from orchestrator.cli.commands import main
from orchestrator.errors import ConfigError, MissingExtraError
from orchestrator.experiments import get_experiment
from orchestrator.run.executors import open_backend
from orchestrator.run.pipeline import RunResult, write_result
from orchestrator.run.worker import Outcome
from orchestrator.sweep import launcher as sweep_module
from orchestrator.sweep.launcher import run_sweep
from orchestrator.sweep.ledger import Ledger, LedgerError
from orchestrator.sweep.plan import executor_config
from orchestrator.sweep.results import render_results, results_frame, sweep_status
from orchestrator.workflow.configs import ExecutorConfig
from orchestrator.workflow.load import load_workflow
from tests.sweep_workflow import workflow_data, write_workflow


def measured(spec) -> float:
    """The stand-in measure: a known function of the values and the seed."""
    return 20.0 + 10.0 * spec.values.get("rolling_friction", 0.0) + spec.seed


def outcome(spec, run_dir, status="complete", kind=None, reason=None) -> Outcome:
    result = RunResult(
        run_id=spec.run_id,
        experiment=spec.experiment,
        label=spec.label,
        parameters=dict(spec.values),
        seed=spec.seed,
        status=status,
        measures={"aor_deg": measured(spec), "heap_formed": True} if status == "complete" else {},
        failure_kind=kind,
        failure_reason=reason,
        loop_time_s=0.5,
        run_dir=run_dir,
    )
    write_result(Path(run_dir), result)  # as the worker does: the run folder holds it
    return Outcome(result, "testhost", 0.75)


class FakeTask:
    """Records its calls; fails the sets ``fail`` picks; can wait for the stop flag."""

    def __init__(self, fail=lambda spec: False, block=False):
        self.calls = []
        self.fail = fail
        self.block = block
        self.lock = threading.Lock()

    def __call__(self, spec, run_dir, keep_dumps, stop):
        with self.lock:
            self.calls.append(spec.run_id)
        if self.block:
            stop.wait(timeout=60)
            return outcome(spec, run_dir, "failed", "interrupted", "stopped on request")
        if self.fail(spec):
            return outcome(spec, run_dir, "failed", "engine_error", "ERROR: Unknown command")
        return outcome(spec, run_dir)


@pytest.fixture
def fake(monkeypatch):
    def install(**kwargs) -> FakeTask:
        task = FakeTask(**kwargs)
        monkeypatch.setattr(sweep_module, "run_task", task)
        return task

    return install


def sweep(tmp_path, data=None, **kwargs):
    return run_sweep(data or workflow_data(), out=tmp_path / "out", workers=2, **kwargs)


def test_a_sweep_runs_each_run_once_and_a_rerun_runs_nothing(tmp_path, fake):
    task = fake()
    report = sweep(tmp_path)
    assert report.ok and report.counts["complete"] == 4
    assert len(task.calls) == len(set(task.calls)) == 4
    assert {p.name for p in (tmp_path / "out" / "runs").iterdir()} == set(task.calls)
    again = fake()
    report = sweep(tmp_path)
    assert again.calls == []
    assert (report.progress.cached, report.counts["complete"]) == (4, 4)


def test_the_ledger_records_measures_host_times_and_parameters(tmp_path, fake):
    fake()
    sweep(tmp_path)
    with Ledger.of(tmp_path / "out", create=False) as ledger:
        rows = ledger.rows()
    assert {
        (r["parameters"]["sliding_friction"], r["parameters"]["rolling_friction"]) for r in rows
    } == {
        (0.3, 0.1),
        (0.3, 0.4),
        (0.6, 0.1),
        (0.6, 0.4),
    }
    for r in rows:
        assert r["measures"]["aor_deg"] == pytest.approx(
            21.0 + 10.0 * r["parameters"]["rolling_friction"]
        )
        assert (r["host"], r["wall_time_s"], r["loop_time_s"], r["attempts"]) == (
            "testhost",
            0.75,
            0.5,
            1,
        )


def test_repeats_run_every_set_with_other_seeds_and_aggregate_to_mean_and_std(tmp_path, fake):
    fake()
    design = {"kind": "full_factorial", "levels": {"rolling_friction": [0.1, 0.3]}, "repeats": 3}
    sweep(tmp_path, workflow_data(design=design))
    frame = results_frame(tmp_path / "out")
    assert len(frame) == 6
    assert sorted(frame["seed"]) == [1, 1, 2, 2, 3, 3]
    grouped = results_frame(tmp_path / "out", aggregate=True)
    assert list(grouped["rolling_friction"]) == [0.1, 0.3]
    assert list(grouped["runs"]) == list(grouped["complete"]) == [3, 3]
    # seeds 1, 2, 3 add 1, 2, 3 to the stand-in measure: mean +2, std 1
    assert list(grouped["aor_deg_mean"]) == pytest.approx([23.0, 25.0])
    assert list(grouped["aor_deg_std"]) == pytest.approx([1.0, 1.0])
    assert list(grouped["heap_formed_mean"]) == [1.0, 1.0]


def test_a_failed_run_is_recorded_with_its_kind_and_the_others_complete(tmp_path, fake):
    fake(
        fail=lambda spec: (
            spec.values["rolling_friction"] > 0.3 and spec.values["sliding_friction"] > 0.5
        )
    )
    report = sweep(tmp_path)
    assert not report.ok
    assert (report.counts["complete"], report.counts["failed"]) == (3, 1)
    (failure,) = report.failures
    assert failure["failure_kind"] == "engine_error"
    assert failure["parameters"] == {"sliding_friction": 0.6, "rolling_friction": 0.4}
    status = sweep_status(tmp_path / "out")
    assert status["counts"]["failed"] == 1 and status["failures"] == [failure]
    rerun = fake()
    sweep(tmp_path)
    assert rerun.calls == []  # a failure is data: not run again by default
    retry = fake()
    report = sweep(tmp_path, retry_failed=True)
    assert retry.calls == [failure["id"]] and report.ok


def test_a_parameter_set_that_cannot_be_rendered_is_refused_as_failed(tmp_path, fake, monkeypatch):
    task = fake()
    experiment = get_experiment("lifting_cylinder")
    original = experiment.scene

    def scene(spec, dt):
        if spec.contact.rolling_friction > 0.3:
            raise ConfigError("unsafe: rolling friction above 0.3 in this test", field="x")
        return original(spec, dt)

    monkeypatch.setattr(experiment, "scene", scene)
    report = sweep(tmp_path)
    assert (report.counts["complete"], report.counts["failed"]) == (2, 2)
    assert {f["failure_kind"] for f in report.failures} == {"config_error"}
    assert "unsafe" in report.failures[0]["failure_reason"]
    assert len(task.calls) == 2


def test_a_stop_request_interrupts_the_running_runs_and_a_rerun_resumes(tmp_path, fake):
    blocked = fake(block=True)
    stop = threading.Event()

    def on_progress(p):
        if p.running == 2:
            stop.set()

    report = sweep(tmp_path, stop=stop, on_progress=on_progress)
    assert report.stopped and not report.ok
    assert report.counts == {
        "pending": 2,
        "running": 0,
        "complete": 0,
        "failed": 0,
        "interrupted": 2,
    }
    task = fake()
    report = sweep(tmp_path)
    assert report.ok and report.counts["complete"] == 4
    assert sorted(task.calls) == sorted({row for row in task.calls})  # each once
    assert set(blocked.calls) <= set(task.calls)
    with Ledger.of(tmp_path / "out", create=False) as ledger:
        attempts = {r["id"]: r["attempts"] for r in ledger.rows()}
    assert sorted(attempts.values()) == [1, 1, 2, 2]
    assert {i for i, n in attempts.items() if n == 2} == set(blocked.calls)


def test_a_second_sweep_on_the_same_directory_is_refused(tmp_path, fake):
    fake()
    with (
        sweep_module._exclusive(tmp_path / "out"),
        pytest.raises(LedgerError, match="another sweep"),
    ):
        sweep(tmp_path)


def test_the_command_line_overrides_the_workflow_executor():
    data = workflow_data(
        executor={"kind": "dask", "cluster": "local", "cluster_kwargs": {"n_workers": 3}}
    )
    workflow = load_workflow(data)
    assert executor_config(workflow) == workflow.executor
    local = executor_config(workflow, kind="local", workers=2)
    assert local == ExecutorConfig(kind="local", workers=2)
    remote = executor_config(workflow, scheduler="tcp://10.0.0.1:8786")
    assert (remote.kind, remote.scheduler, remote.cluster) == ("dask", "tcp://10.0.0.1:8786", None)
    with pytest.raises(ConfigError, match=r"executor\.scheduler"):
        executor_config(workflow, kind="local", scheduler="tcp://10.0.0.1:8786")


def test_a_missing_dask_extra_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)
    with (
        pytest.raises(MissingExtraError, match=r"pip install 'demcal\[dask\]'"),
        open_backend(ExecutorConfig(kind="dask")),
    ):
        pass


def test_the_results_table_exports_as_csv_json_and_parquet(tmp_path, fake):
    fake(
        fail=lambda spec: (
            spec.values["rolling_friction"] > 0.3 and spec.values["sliding_friction"] > 0.5
        )
    )
    sweep(tmp_path)
    frame = results_frame(tmp_path / "out")
    head = [
        "run_id",
        "experiment",
        "label",
        "sliding_friction",
        "rolling_friction",
        "seed",
        "status",
        "aor_deg",
    ]
    assert list(frame.columns[: len(head)]) == head
    assert "wall_time_s" in frame.columns and len(frame) == 4
    csv = pd.read_csv(io.StringIO(render_results(frame, "csv")))
    assert list(csv["run_id"]) == list(frame["run_id"])
    records = json.loads(render_results(frame, "json"))
    assert [r["status"] for r in records] == list(frame["status"])
    path = render_results(frame, "parquet", tmp_path / "runs.parquet")
    back = pd.read_parquet(path)
    pd.testing.assert_frame_equal(back[head], frame[head], check_dtype=False)
    with pytest.raises(ConfigError, match="--output"):
        render_results(frame, "parquet")
    table = render_results(frame, "table")
    assert frame["run_id"][0][:12] in table and "failure_reason" not in table


def run_cli(*argv) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(list(argv))
    return status, out.getvalue(), err.getvalue()


def test_the_cli_sweeps_reports_status_and_exports(tmp_path, fake):
    fake(
        fail=lambda spec: (
            spec.values["rolling_friction"] > 0.3 and spec.values["sliding_friction"] > 0.5
        )
    )
    workflow = write_workflow(tmp_path)
    out = tmp_path / "out"
    code, stdout, _ = run_cli(
        "sweep", str(workflow), "--out", str(out), "--workers", "2", "--format", "json"
    )
    assert code == 1  # one run failed
    report = json.loads(stdout)
    assert (
        report["counts"]["complete"] == 3
        and report["failures"][0]["failure_kind"] == "engine_error"
    )
    code, stdout, _ = run_cli("status", str(out))
    assert code == 0 and "3 complete, 1 failed" in stdout and "engine_error" in stdout
    code, stdout, _ = run_cli("results", str(out), "--format", "csv")
    assert code == 0 and len(pd.read_csv(io.StringIO(stdout))) == 4
    target = tmp_path / "r.parquet"
    code, stdout, _ = run_cli("results", str(out), "--format", "parquet", "--output", str(target))
    assert code == 0 and len(pd.read_parquet(target)) == 4
    code, _, stderr = run_cli("results", str(tmp_path / "out"), "--format", "parquet")
    assert code == 2 and "--output" in stderr


def test_status_of_a_directory_without_a_ledger_is_an_error(tmp_path):
    code, _, stderr = run_cli("status", str(tmp_path))
    assert code == 2 and "no ledger" in stderr


def pooled_task(spec, run_dir, keep_dumps, stop):
    return outcome(spec, run_dir)


def test_a_process_pool_gives_the_same_ledger_as_threads(tmp_path, monkeypatch):
    monkeypatch.setattr(sweep_module, "run_task", pooled_task)
    threads = run_sweep(workflow_data(), out=tmp_path / "t", workers=2)
    data = workflow_data(executor={"kind": "local", "pool": "process", "workers": 2})
    processes = run_sweep(data, out=tmp_path / "p")
    assert threads.ok and processes.ok
    a, b = results_frame(tmp_path / "t"), results_frame(tmp_path / "p")
    assert list(a["run_id"]) == list(b["run_id"]) and list(a["aor_deg"]) == list(b["aor_deg"])


def test_a_sweep_goes_through_a_running_dask_scheduler_given_its_address(tmp_path, monkeypatch):
    from distributed import LocalCluster

    monkeypatch.setattr(sweep_module, "run_task", pooled_task)
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=False, dashboard_address=":0"
    ) as cluster:
        report = run_sweep(workflow_data(), out=tmp_path / "d", scheduler=cluster.scheduler_address)
    assert report.ok and report.counts["complete"] == 4
    frame = results_frame(tmp_path / "d")
    assert sorted(frame["aor_deg"]) == sorted(21.0 + 10.0 * frame["rolling_friction"])


def blocking_task(spec, run_dir, keep_dumps, stop):
    stop.wait(60)
    return outcome(spec, run_dir, "failed", "interrupted", "stopped on request")


def test_a_stop_reaches_dask_workers_and_marks_their_runs_interrupted(tmp_path, monkeypatch):
    monkeypatch.setattr(sweep_module, "run_task", blocking_task)
    stop = threading.Event()
    data = workflow_data(
        executor={"kind": "dask", "cluster": "local", "cluster_kwargs": {"processes": False}}
    )

    def on_progress(p):
        if p.running == 2:
            stop.set()

    report = run_sweep(data, out=tmp_path / "d", workers=2, stop=stop, on_progress=on_progress)
    assert report.stopped
    assert (report.counts["interrupted"], report.counts["pending"]) == (2, 2)
