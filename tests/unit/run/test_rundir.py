"""Run directories: named by their inputs, checked on open, results apart from inputs."""

import json
import re
import subprocess
import sys

import pytest

from orchestrator.errors import RunDirError
from orchestrator.experiments import get_experiment
from orchestrator.layout import DECK_NAME, FINAL_DUMP, INPUTS_NAME, RUN_RESULT_NAME, SPEC_NAME
from orchestrator.run.rundir import RunDir
from orchestrator.run.runspec import build_specs
from orchestrator.workflow.load import load_workflow
from tests.sweep_workflow import workflow_data


@pytest.fixture
def spec():
    (spec,) = build_specs(load_workflow(workflow_data()), values={"rolling_friction": 0.2})
    return spec


def test_a_new_run_directory_holds_its_inputs_under_its_id(tmp_path, spec):
    run = RunDir.create(tmp_path, spec)
    assert run.path == tmp_path / spec.run_id
    names = {p.name for p in run.path.iterdir()}
    assert {SPEC_NAME, DECK_NAME, INPUTS_NAME, "cylinder.stl"} <= names
    assert json.loads((run.path / SPEC_NAME).read_text()) == spec.canonical()
    assert set(run.manifest()) == names - {INPUTS_NAME}
    assert [p.name for p in tmp_path.iterdir()] == [spec.run_id]  # no scratch left behind


def test_creating_twice_is_safe_and_keeps_the_first_copy(tmp_path, spec):
    first = RunDir.create(tmp_path, spec)
    stamp = (first.path / DECK_NAME).stat().st_mtime_ns
    second = RunDir.create(tmp_path, spec)
    assert second == first
    assert (first.path / DECK_NAME).stat().st_mtime_ns == stamp


@pytest.mark.parametrize("name", [SPEC_NAME, DECK_NAME, "cylinder.stl"])
def test_a_changed_input_is_an_error_on_open(tmp_path, spec, name):
    run = RunDir.create(tmp_path, spec)
    path = run.path / name
    path.write_text(path.read_text().replace("0.2", "0.25", 1) + "\n")
    with pytest.raises(RunDirError, match=re.escape(name) if name != SPEC_NAME else "hashes to"):
        RunDir.open(run.path)


def test_a_directory_under_another_name_is_an_error(tmp_path, spec):
    run = RunDir.create(tmp_path, spec)
    moved = run.path.rename(tmp_path / ("0" * 64))
    with pytest.raises(RunDirError, match="not to the directory's name"):
        RunDir.open(moved)


def test_a_directory_without_inputs_is_an_error(tmp_path, spec):
    (tmp_path / spec.run_id).mkdir()
    with pytest.raises(RunDirError, match=r"spec\.json is missing"):
        RunDir.open(tmp_path / spec.run_id)


def test_an_experiment_changed_without_a_new_version_is_caught(tmp_path, spec, monkeypatch):
    RunDir.create(tmp_path, spec)
    experiment = get_experiment(spec.experiment)
    original = experiment.scene

    def scene(spec, dt):
        changed = original(spec, dt)
        changed.variables["lift_speed"] *= 2
        return changed

    monkeypatch.setattr(experiment, "scene", scene)
    with pytest.raises(RunDirError, match="changed without a new version"):
        RunDir.create(tmp_path, spec)


def test_clearing_results_keeps_exactly_the_inputs(tmp_path, spec):
    run = RunDir.create(tmp_path, spec)
    (run.path / RUN_RESULT_NAME).write_text("{}")
    (run.path / "log.liggghts").write_text("log")
    (run.path / "post").mkdir()
    (run.path / "post" / "dump1000.liggghts").write_text("frame")
    run.clear_results()
    assert {p.name for p in run.path.iterdir()} == run.inputs()
    RunDir.open(run.path)


@pytest.mark.parametrize(("keep", "left"), [("final", set()), ("all", {"frame.dump", "a.vtk"})])
def test_only_the_final_frame_is_kept_unless_all_are_asked_for(tmp_path, spec, keep, left):
    run = RunDir.create(tmp_path, spec)
    for name in (FINAL_DUMP, "frame.dump", "a.vtk", "log.liggghts", RUN_RESULT_NAME):
        (run.path / name).write_text("x" * 10)
    freed = run.prune_dumps(keep)
    names = {p.name for p in run.path.iterdir()} - run.inputs()
    assert names == {FINAL_DUMP, "log.liggghts", RUN_RESULT_NAME} | left
    assert freed == (0 if keep == "all" else 20)
    RunDir.open(run.path)


def test_an_engine_left_running_in_the_directory_is_found_and_stopped(tmp_path, spec):
    run = RunDir.create(tmp_path, spec)
    # a stand-in engine: blocks on stdin with "-in deck.in" on its command line, and says
    # when it runs (on a loaded machine /proc may not show it the moment Popen returns)
    started = "import sys; print('ready', flush=True); sys.stdin.read()"
    engine = subprocess.Popen(
        [sys.executable, "-c", started, "-in", DECK_NAME],
        cwd=run.path,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    bystander = subprocess.Popen(
        [sys.executable, "-c", started],
        cwd=run.path,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert engine.stdout.readline() == "ready\n" and bystander.stdout.readline() == "ready\n"
        assert run.engine_processes() == [engine.pid]
        assert run.stop_engines(grace_s=10) == [engine.pid]
        assert engine.wait(timeout=10) != 0
        assert run.engine_processes() == []
        assert bystander.poll() is None
    finally:
        for proc in (engine, bystander):
            proc.kill()
            proc.wait()


def test_a_worker_runs_the_stored_deck_and_never_renders_again(tmp_path, spec, monkeypatch):
    import orchestrator.run.pipeline as runner
    from orchestrator.errors import SimulationError
    from orchestrator.run.worker import run_task

    run = RunDir.create(tmp_path, spec)
    assert run.prepared().deck == run.path / DECK_NAME
    assert run.prepared().warnings == json.loads((run.path / "render.json").read_text())["warnings"]
    ran = []

    def no_render(*args, **kwargs):
        raise AssertionError("rendered again")

    def engine(deck, config, **kwargs):
        ran.append(deck)
        raise SimulationError("engine_error", "ERROR: stand-in engine")

    monkeypatch.setattr(runner, "render", no_render)
    monkeypatch.setattr(runner, "run_engine", engine)
    outcome = run_task(spec, str(run.path), "final", None)
    assert ran == [run.path / DECK_NAME]
    assert (outcome.result.failure_kind, outcome.result.failure_reason) == (
        "engine_error",
        "ERROR: stand-in engine",
    )
    assert json.loads((run.path / RUN_RESULT_NAME).read_text())["failure_kind"] == "engine_error"
    RunDir.open(run.path)  # the inputs are untouched
