import pytest

from orchestrator.errors import SimulationError
from orchestrator.inputs.engine import EngineConfig
from orchestrator.io.enginelog import parse_log
from orchestrator.run.engine import (
    SINGLETON_ISOLATED,
    EngineResult,
    _classify,
    command,
    environment,
)

HEADER = (
    "    Step    Atoms         KinEng  rotational_ke           vrms           vmax        simtime"
)


def log_text(*lines: str, done: bool = True) -> str:
    body = [
        "LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, compiled 2018-08-22)",
        "INFO: Particle insertion fill: inserted 500 particle templates (mass 1e-01) at step 1",
        HEADER,
        "       1      500        0        0        0        0    6e-05",
        "Loop time of 0.0123 on 1 procs for 1 steps with 500 atoms",
        *lines,
    ]
    if done:
        body.append("DEMCAL_DONE atoms=500 time=2.5")
    return "\n".join(body) + "\n"


def classify(tmp_path, text: str, returncode: int = 0, ended_by=None):
    (tmp_path / "log.liggghts").write_text(text)
    result = EngineResult(tmp_path, returncode, 1.0, parse_log(text))
    _classify(result, ended_by, EngineConfig())
    return result


def failure(tmp_path, text, **kw) -> SimulationError:
    with pytest.raises(SimulationError) as info:
        classify(tmp_path, text, **kw)
    return info.value


def test_a_clean_log_is_a_success_with_its_numbers(tmp_path):
    result = classify(
        tmp_path,
        log_text(
            HEADER,
            "    5000      500      1.2e-06      3.1e-07     0.004      0.02       0.3",
            "Loop time of 2.5 on 1 procs for 4999 steps with 500 atoms",
            "DEMCAL_SETTLED phase=heap time=0.3 vrms=0.004",
        ),
    )
    assert result.loop_time_s == pytest.approx(2.5123)
    assert result.summary.atoms == 500
    assert result.summary.inserted == 500
    assert result.summary.sim_time == pytest.approx(0.3)
    assert result.summary.steps == 5000


def test_an_error_line_is_engine_error_with_the_message(tmp_path):
    err = failure(tmp_path, log_text("ERROR: Unknown command: fix nonsense (../input.cpp:245)"))
    assert err.kind == "engine_error"
    assert "Unknown command" in err.reason
    assert "Unknown command" in err.log_tail


def test_lost_atoms_error_is_its_own_kind(tmp_path):
    err = failure(
        tmp_path, log_text("ERROR: Lost atoms: original 500 current 312 (thermo.cpp:400)")
    )
    assert err.kind == "lost_atoms"


def test_a_falling_atom_count_without_a_deletion_marker_is_lost_atoms(tmp_path):
    text = log_text(HEADER, "  100  420  1e-3  1e-4  0.1  0.2  0.01")
    assert failure(tmp_path, text).kind == "lost_atoms"


def test_a_falling_atom_count_after_a_declared_deletion_is_fine(tmp_path):
    text = log_text("DEMCAL_DELETE n=80", HEADER, "  100  420  1e-3  1e-4  0.1  0.2  0.01")
    assert classify(tmp_path, text).summary.atoms == 420


def test_underfilled_insertion_is_caught_although_the_engine_exits_0(tmp_path):
    text = log_text(
        "WARNING: Particle insertion: Less insertions than requested (fix_insert.cpp:814)"
    )
    err = failure(tmp_path, text)
    assert err.kind == "underfilled"
    assert "only 500 particles were inserted" in err.reason


def test_speed_blow_up_marker_is_unstable(tmp_path):
    text = log_text("DEMCAL_UNSTABLE phase=fill vmax=1e5 bound=30")
    assert failure(tmp_path, text).kind == "unstable"


def test_nan_in_thermo_is_unstable(tmp_path):
    text = log_text(HEADER, "  100  500  nan  1e-4  0.1  0.2  0.01")
    assert failure(tmp_path, text).kind == "unstable"


def test_a_deck_that_stops_early_is_an_engine_error(tmp_path):
    assert failure(tmp_path, log_text(done=False)).kind == "engine_error"


def test_nonzero_exit_without_a_message_names_the_signal(tmp_path):
    err = failure(tmp_path, log_text(), returncode=-11)
    assert err.kind == "nonzero_exit"
    assert "SIGSEGV" in err.reason


def test_mpi_abort_seen_only_on_stdout_is_an_engine_error(tmp_path):
    (tmp_path / "engine.stdout").write_text("[vm:123] [[1,0],0] ORTE_ERROR_LOG: Not found\n")
    err = failure(tmp_path, log_text(done=False), returncode=1)
    assert err.kind == "engine_error"
    assert "ORTE_ERROR_LOG" in err.reason


def test_timeout_is_reported_as_such(tmp_path):
    err = failure(tmp_path, log_text(done=False), returncode=-15, ended_by="timeout")
    assert err.kind == "timeout"


def test_missing_engine_says_how_to_install_it(tmp_path):
    with pytest.raises(SimulationError) as info:
        command(tmp_path / "deck.in", EngineConfig(executable="liggghts-that-is-not-here"))
    assert info.value.kind == "missing_engine"
    assert "apt-get install -y liggghts" in str(info.value)


def test_mpi_ranks_prefix_mpirun(tmp_path, monkeypatch):
    import orchestrator.run.engine as engine

    monkeypatch.setattr(engine.shutil, "which", lambda name: f"/usr/bin/{name}")
    argv = command(tmp_path / "deck.in", EngineConfig(mpi_ranks=2))
    assert argv[:3] == ["/usr/bin/stdbuf", "-oL", "-eL"]
    assert argv[3:6] == ["/usr/bin/mpirun", "-np", "2"]
    assert argv[6:] == [
        "/usr/bin/liggghts",
        "-in",
        "deck.in",
        "-log",
        "log.liggghts",
        "-echo",
        "none",
    ]


def test_a_single_rank_run_skips_the_mpi_singleton_start_up_unless_the_user_chose():
    assert environment(EngineConfig(), {})[SINGLETON_ISOLATED] == "1"
    assert environment(EngineConfig(), {SINGLETON_ISOLATED: "0"})[SINGLETON_ISOLATED] == "0"
    assert SINGLETON_ISOLATED not in environment(EngineConfig(mpi_ranks=2), {})
    assert environment(EngineConfig(), {"PATH": "/x"})["PATH"] == "/x"


def test_progress_follows_the_log_incrementally(tmp_path):
    from orchestrator.run.engine import _LogFollower

    log = tmp_path / "log.liggghts"
    log.write_text(log_text(done=False) + "DEMCAL_PHASE fill\n")
    follower = _LogFollower(log)
    assert follower.poll() == (pytest.approx(6e-05), "fill")
    with open(log, "a") as handle:
        handle.write("     900      500   1e-3  1e-4  0.1  0.2  0.054\nDEMCAL_PHASE li")
    assert follower.poll() == (pytest.approx(0.054), "fill")  # half a line is not read yet
    with open(log, "a") as handle:
        handle.write("ft\n")
    assert follower.poll() == (pytest.approx(0.054), "lift")
