"""Renaming an experiment is not a new run: the name is in no deck and in no run id."""

from __future__ import annotations

from orchestrator.sweep import launcher as sweep_module
from orchestrator.sweep.launcher import run_sweep
from orchestrator.sweep.results import results_frame
from tests.sweep_workflow import workflow_data
from tests.unit.sweep.test_sweep import FakeTask


def named(name: str) -> dict:
    data = workflow_data()
    data["experiments"][0]["name"] = name
    return data


def test_a_renamed_experiment_resumes_its_runs_under_the_new_name(monkeypatch, tmp_path):
    task = FakeTask()
    monkeypatch.setattr(sweep_module, "run_task", task)
    out = tmp_path / "out"
    first = run_sweep(named("cylinder"), out=out)
    assert first.ok and len(task.calls) == 4
    again = run_sweep(named("heap_test"), out=out)
    assert again.ok and again.progress.cached == 4
    assert len(task.calls) == 4
    assert set(results_frame(out)["label"]) == {"heap_test"}
