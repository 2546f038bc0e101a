"""Failures the engine hides behind exit 0 or garbled output are classified loudly."""

import pytest

from orchestrator.errors import SimulationError
from orchestrator.inputs.engine import EngineConfig
from orchestrator.run.engine import run_engine
from orchestrator.run.pipeline import execute
from orchestrator.run.runspec import build_specs
from orchestrator.workflow.load import load_workflow
from tests.conftest import REPO

pytestmark = pytest.mark.engine

SMOKE = REPO / "workflows" / "lifting_cylinder_smoke.yaml"


def test_a_broken_deck_is_an_engine_error_with_the_liggghts_message(tmp_path):
    deck = tmp_path / "deck.in"
    deck.write_text("atom_style granular\nunits si\nfix nonsense all no/such/style 1\n")
    with pytest.raises(SimulationError) as info:
        run_engine(deck, EngineConfig(timeout_s=60))
    err = info.value
    assert err.kind == "engine_error"
    assert err.reason.startswith("ERROR")
    assert err.run_dir == tmp_path
    assert "ERROR" in err.log_tail


def test_liggghts_missing_from_path_is_missing_engine(tmp_path):
    deck = tmp_path / "deck.in"
    deck.write_text("units si\n")
    with pytest.raises(SimulationError) as info:
        run_engine(deck, EngineConfig(executable="liggghts-not-installed"))
    assert info.value.kind == "missing_engine"


def test_a_time_step_above_the_rayleigh_time_fails_loudly_not_silently(tmp_path):
    """At 2 Rayleigh times LIGGGHTS alone exits 0 after deleting the particles that fly out;
    the deck's checks must turn that into a recorded failure, never a measured angle."""
    workflow = load_workflow(
        SMOKE,
        [
            "fidelity.timestep_fraction=2.0",
            "fidelity.max_timestep_fraction=3.0",
            "experiments.0.geometry.particles=200",
        ],
    )
    (spec,) = build_specs(workflow)
    result = execute(spec, tmp_path / "run")
    assert result.status == "failed"
    assert result.failure_kind in {"engine_error", "lost_atoms", "unstable"}
    assert not result.measures


def test_a_timeout_kills_the_engine_and_says_so(tmp_path):
    workflow = load_workflow(SMOKE, ["engine.timeout_s=1.5"])
    (spec,) = build_specs(workflow)
    result = execute(spec, tmp_path / "run")
    assert result.status == "failed"
    assert result.failure_kind == "timeout"
    assert "1.5 s" in result.failure_reason


def test_two_mpi_ranks_run_the_same_scene(tmp_path):
    """``engine.mpi_ranks > 1`` goes through mpirun (slower here than one process, but a
    large scene on a cluster node needs it); the particles are all inserted and kept."""
    workflow = load_workflow(SMOKE, ["engine.mpi_ranks=2", "experiments.0.geometry.particles=200"])
    (spec,) = build_specs(workflow)
    result = execute(spec, tmp_path / "run")
    assert result.status == "complete", result.failure_reason
    assert result.measures["particles"] == 200
    assert "on 2 procs" in (tmp_path / "run" / "log.liggghts").read_text()
