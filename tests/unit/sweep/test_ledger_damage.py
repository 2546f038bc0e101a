"""No finished run is lost with the ledger: damaged, deleted or read-only ledgers, lost run
folders and runs recorded without an engine, through the commands, with a fake engine.

The run folders are the source of truth; the ledger is their cache.
"""

import contextlib
import io
import logging
import os
import shutil
import sqlite3
import subprocess
import sys

import pytest

from orchestrator.cli.commands import main
from orchestrator.layout import LEDGER_NAME, RUN_RESULT_NAME, RUNS_DIR
from orchestrator.sweep import launcher as sweep_module
from orchestrator.sweep.ledger import Ledger
from tests.conftest import REPO
from tests.fake_engine import calls, fake_engine, set_mode
from tests.sweep_workflow import write_workflow


def run_cli(*argv) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main([str(a) for a in argv])
    return status, out.getvalue(), err.getvalue()


@pytest.fixture
def swept(tmp_path):
    """A finished four-run sweep by the fake engine; its results, byte for byte."""
    engine = fake_engine(tmp_path / "engine")
    workflow = write_workflow(tmp_path, engine={"executable": str(engine), "timeout_s": 20})
    out = tmp_path / "out"
    code, _, _ = run_cli("sweep", workflow, "--out", out, "--workers", "2")
    assert code == 0 and len(calls(engine)) == 4
    (engine.parent / "calls").unlink()
    return engine, workflow, out, results_of(out)


def results_of(out) -> dict[str, bytes]:
    return {p.parent.name: p.read_bytes() for p in (out / RUNS_DIR).glob(f"*/{RUN_RESULT_NAME}")}


def damage(out, how: str) -> None:
    path = out / LEDGER_NAME
    if how == "truncated":
        data = path.read_bytes()
        path.write_bytes(data[: len(data) // 2])
    elif how == "random bytes":
        path.write_bytes(os.urandom(8192))
    elif how == "deleted":
        path.unlink()
    elif how == "empty":
        path.write_bytes(b"")
    elif how == "another schema":
        db = sqlite3.connect(path)
        db.execute("UPDATE meta SET value = '99' WHERE key = 'schema_version'")
        db.commit()
        db.close()


DAMAGES = ["truncated", "random bytes", "deleted", "empty", "another schema"]


@pytest.mark.parametrize("how", DAMAGES)
def test_a_sweep_on_a_damaged_ledger_rebuilds_it_and_runs_nothing_again(swept, how, caplog):
    """Before: a fresh ledger, every complete run's outputs deleted and run again (here
    with a failing engine: 4 of 4 results gone)."""
    engine, workflow, out, before = swept
    set_mode(engine, "error")
    damage(out, how)
    with caplog.at_level(logging.WARNING, logger="orchestrator"):
        code, stdout, stderr = run_cli("sweep", workflow, "--out", out)
    assert code == 0, stderr
    assert calls(engine) == []
    assert results_of(out) == before
    said = caplog.text
    assert "rebuilt the ledger from 4 run directories (4 complete, 0 failed)" in said
    assert "4 complete (0 run now, 4 cached)" in stdout
    aside = list(out.glob(f"{LEDGER_NAME}.damaged-*"))
    assert bool(aside) == (how not in ("deleted", "empty"))
    with Ledger.of(out, create=False) as ledger:
        rows = ledger.rows()
    assert {r["status"] for r in rows} == {"complete"} and len(rows) == 4
    assert all(set(r["parameters"]) == {"sliding_friction", "rolling_friction"} for r in rows)
    assert all(r["measures"]["aor_deg"] > 0 for r in rows)


@pytest.mark.parametrize("how", ["truncated", "random bytes", "another schema"])
@pytest.mark.parametrize("command", ["status", "results"])
def test_status_and_results_of_a_damaged_ledger_say_so_and_how_to_repair(swept, how, command):
    _, _, out, before = swept
    damage(out, how)
    code, stdout, stderr = run_cli(command, out)
    assert code == 2 and stdout == ""
    assert stderr.startswith("error: ") and stderr.count("\n") == 1
    assert str(out / LEDGER_NAME) in stderr and "demcal status --repair" in stderr
    assert "Traceback" not in stderr
    assert results_of(out) == before


@pytest.mark.parametrize("how", ["random bytes", "deleted", "healthy"])
def test_status_repair_rebuilds_the_ledger_from_the_run_folders(swept, how, caplog):
    _, _, out, before = swept
    damage(out, how)
    with caplog.at_level(logging.WARNING, logger="orchestrator"):
        code, stdout, _ = run_cli("status", out, "--repair")
    assert code == 0 and "4 complete" in stdout
    assert "rebuilt the ledger from 4 run directories (4 complete, 0 failed)" in caplog.text
    tag = {"random bytes": "damaged", "healthy": "replaced"}.get(how)
    assert bool(list(out.glob(f"{LEDGER_NAME}.{tag}-*"))) == (tag is not None)
    assert results_of(out) == before


def test_repair_waits_for_no_running_sweep(swept):
    _, _, out, _ = swept
    with sweep_module._exclusive(out):
        code, _, stderr = run_cli("status", out, "--repair")
    assert code == 2 and "another sweep or run" in stderr


def readonly_argv() -> list[str]:
    """Root writes anything: drop the capabilities that let it ignore file modes."""
    if os.geteuid() != 0:
        return []
    setpriv = shutil.which("setpriv")
    if setpriv is None:
        pytest.skip("running as root without setpriv: cannot make a folder read-only")
    caps = "-dac_override,-dac_read_search,-fowner"
    return [setpriv, f"--bounding-set={caps}", f"--inh-caps={caps}"]


@pytest.mark.parametrize("command", ["status", "results"])
def test_status_and_results_read_a_ledger_in_a_folder_they_cannot_write(swept, command):
    """Before: a traceback (``attempt to write a readonly database``)."""
    _, _, out, _ = swept
    code, expected, _ = run_cli(command, out)
    assert code == 0
    for path in [out, *out.iterdir()]:
        path.chmod(0o555 if path.is_dir() else 0o444)
    try:
        probe = subprocess.run(
            [*readonly_argv(), sys.executable, "-m", "orchestrator", command, str(out)],
            capture_output=True,
            text=True,
            env={**os.environ, "PYTHONPATH": str(REPO)},
            timeout=120,
        )
    finally:
        for path in [out, *out.iterdir()]:
            path.chmod(0o755 if path.is_dir() else 0o644)
    assert probe.returncode == 0, probe.stderr
    assert probe.stdout == expected and "Traceback" not in probe.stderr


def test_a_deleted_run_folder_or_result_is_run_again_not_reported_cached(swept, caplog):
    """Before: "4 complete (0 run now, 4 cached)" and ``view`` failed on the lost run."""
    engine, workflow, out, before = swept
    gone, emptied, changed = sorted(before)[:3]
    shutil.rmtree(out / RUNS_DIR / gone)
    (out / RUNS_DIR / emptied / RUN_RESULT_NAME).unlink()
    with open(out / RUNS_DIR / changed / "deck.in", "a") as deck:
        deck.write("# edited by hand\n")
    with caplog.at_level(logging.WARNING, logger="orchestrator"):
        code, stdout, _ = run_cli("sweep", workflow, "--out", out)
    assert code == 0 and "4 complete (3 run now, 1 cached)" in stdout
    assert sorted(calls(engine)) == sorted([gone, emptied, changed])
    assert caplog.text.count("was recorded complete but") == 3
    (kept,) = (out / RUNS_DIR).glob(f".damaged-{changed[:16]}-*")  # moved aside, not deleted
    assert (kept / RUN_RESULT_NAME).read_bytes() == before[changed]
    code, _, _ = run_cli("view", out / RUNS_DIR / gone)
    assert code == 0


def test_runs_recorded_without_an_engine_run_once_it_is_installed(tmp_path, caplog):
    """Before: the four ``missing_engine`` failures (run ids of engine version
    ``unknown``) stayed in the ledger as failed runs after the engine was installed."""
    engine = tmp_path / "engine" / "liggghts-fake"
    workflow = write_workflow(tmp_path, engine={"executable": str(engine), "timeout_s": 20})
    out = tmp_path / "out"
    code, stdout, _ = run_cli("sweep", workflow, "--out", out)
    assert code == 1 and "4 failed" in stdout
    code, _, _ = run_cli("sweep", workflow, "--out", out)  # still missing: retried, no harm
    assert code == 1
    fake_engine(engine.parent)
    with caplog.at_level(logging.WARNING, logger="orchestrator"):
        code, stdout, _ = run_cli("sweep", workflow, "--out", out)
    assert code == 0 and "4 complete (4 run now, 0 cached)" in stdout
    assert "forgot 4 run(s) recorded while the engine was missing" in caplog.text
    code, stdout, _ = run_cli("status", out)
    assert code == 0 and stdout.strip() == f"{out}: 4 complete"


def test_run_takes_the_same_lock_as_sweep(swept):
    _, workflow, out, _ = swept
    with sweep_module._exclusive(out):
        code, _, stderr = run_cli("run", workflow, "--out", out)
    assert code == 2 and "another sweep or run" in stderr


def calibration_workflow(tmp_path, engine):
    return write_workflow(
        tmp_path,
        "calibrate.yaml",
        engine={"executable": str(engine), "timeout_s": 20},
        experiments=[
            {
                "kind": "lifting_cylinder",
                "geometry": {"particles": 150},
                "targets": {"aor_deg": {"value": 27.0, "error": 1.0}},
            }
        ],
        calibration={"method": "factorial", "levels": 2},
        design=None,
    )


@pytest.mark.parametrize("how", ["truncated", "deleted"])
def test_calibrate_on_a_damaged_ledger_reuses_every_finished_run(tmp_path, how):
    engine = fake_engine(tmp_path / "engine")
    workflow = calibration_workflow(tmp_path, engine)
    out = tmp_path / "out"
    code, first, stderr = run_cli("calibrate", workflow, "--out", out, "--workers", "2")
    assert code == 0, stderr
    ran = calls(engine)
    assert ran
    before = results_of(out)
    set_mode(engine, "error")
    damage(out, how)
    code, again, stderr = run_cli("calibrate", workflow, "--out", out, "--workers", "2")
    assert code == 0, stderr
    assert calls(engine) == ran  # nothing ran again
    assert again == first and results_of(out) == before
