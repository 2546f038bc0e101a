"""Failure kinds the log alone does not show (issue 20, item 6): a stop on request, a
positive exit status after a clean log, and errors or MPI aborts that reach only the
engine's stdout or stderr. The log-only kinds are in test_engine.py; the real engine's
in tests/smoke/test_engine_failures.py."""

import threading

import pytest

from orchestrator.errors import SimulationError
from orchestrator.inputs.engine import EngineConfig
from orchestrator.layout import LOG_NAME, STDERR_NAME, STDOUT_NAME
from orchestrator.run.engine import run_engine
from tests.unit.run.test_engine import classify, failure, log_text


def test_a_positive_exit_status_after_a_clean_log_is_nonzero_exit_with_the_status(tmp_path):
    err = failure(tmp_path, log_text(), returncode=3)
    assert err.kind == "nonzero_exit"
    assert err.reason == "exit status 3"
    assert err.returncode == 3


def test_a_clean_log_with_exit_0_is_no_failure(tmp_path):
    assert classify(tmp_path, log_text(), returncode=0).returncode == 0


@pytest.mark.parametrize("stream", [STDOUT_NAME, STDERR_NAME])
def test_an_error_line_only_on_an_engine_stream_is_an_engine_error(tmp_path, stream):
    """A deck that closed its log (``log none``) still prints its ERROR to the screen."""
    (tmp_path / stream).write_text("ERROR: Illegal fix insert/pack command (fix_insert.cpp:92)\n")
    err = failure(tmp_path, log_text(), returncode=1)
    assert err.kind == "engine_error"
    assert err.reason == "ERROR: Illegal fix insert/pack command (fix_insert.cpp:92)"
    assert f"--- {stream}" in err.log_tail


def test_an_mpi_abort_only_on_stderr_is_an_engine_error_not_an_exit_status(tmp_path):
    (tmp_path / STDERR_NAME).write_text(
        "--------------------------------------------------------------------------\n"
        "MPI_ABORT was invoked on rank 1 in communicator MPI_COMM_WORLD\n"
        "with errorcode 1.\n"
    )
    err = failure(tmp_path, log_text(done=False), returncode=1)
    assert err.kind == "engine_error"
    assert err.reason.startswith("MPI_ABORT was invoked on rank 1")


def test_the_logs_own_error_is_named_before_what_the_streams_say(tmp_path):
    (tmp_path / STDOUT_NAME).write_text("ERROR: something the screen said\n")
    text = log_text("ERROR: Lost atoms: original 500 current 12 (thermo.cpp:400)", done=False)
    err = failure(tmp_path, text, returncode=1)
    assert err.kind == "lost_atoms"
    assert "original 500 current 12" in err.reason


def test_a_stop_on_request_is_interrupted_whatever_the_log_says(tmp_path):
    err = failure(tmp_path, log_text("ERROR: half-written"), returncode=-15, ended_by="interrupted")
    assert err.kind == "interrupted"
    assert err.reason == "stopped on request"


def script_engine(directory, body: str):
    """An executable standing in for LIGGGHTS: ``body`` is shell run in the run folder."""
    path = directory / "engine.sh"
    path.write_text(f"#!/bin/sh\n{body}\n")
    path.chmod(0o755)
    return EngineConfig(executable=str(path), timeout_s=60)


def test_an_engine_stopped_on_request_is_ended_and_reported_interrupted(tmp_path):
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    (run_dir / "deck.in").write_text("run 1\n")
    config = script_engine(tmp_path, "echo started > log.liggghts\nexec sleep 60")
    stop = threading.Event()
    stop.set()  # asked to stop before the first poll: no waiting on a clock in the test
    with pytest.raises(SimulationError) as info:
        run_engine(run_dir / "deck.in", config, stop=stop)
    assert info.value.kind == "interrupted"
    assert info.value.returncode != 0  # it was ended, not left to finish


def test_an_engine_exiting_3_after_a_complete_log_is_nonzero_exit(tmp_path):
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    (run_dir / "deck.in").write_text("run 1\n")
    (tmp_path / "good.log").write_text(log_text())
    config = script_engine(tmp_path, f"cp {tmp_path / 'good.log'} {LOG_NAME}\nexit 3")
    with pytest.raises(SimulationError) as info:
        run_engine(run_dir / "deck.in", config)
    assert info.value.kind == "nonzero_exit"
    assert info.value.reason == "exit status 3"
