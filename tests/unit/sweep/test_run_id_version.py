"""A ledger made under an older run-id recipe is said to hold runs that are not reused."""

from __future__ import annotations

import logging

from orchestrator.run.runspec import RUN_ID_VERSION
from orchestrator.sweep import launcher as sweep_module
from orchestrator.sweep.launcher import run_sweep
from orchestrator.sweep.ledger import Ledger, NewRun
from tests.sweep_workflow import workflow_data
from tests.unit.sweep.test_sweep import FakeTask


def old_ledger(out) -> None:
    """A ledger as demcal wrote it before run-id version 2: one run, no version stamp."""
    with Ledger.of(out) as ledger:
        ledger.add([NewRun("f" * 64, "lifting_cylinder", "lifting_cylinder", {}, 1, "runs/x")])


def test_an_old_ledger_is_said_once_and_its_runs_stay(monkeypatch, tmp_path, caplog):
    monkeypatch.setattr(sweep_module, "run_task", FakeTask())
    out = tmp_path / "out"
    old_ledger(out)
    with caplog.at_level(logging.WARNING, logger="orchestrator"):
        run_sweep(workflow_data(), out=out)
    (said,) = [r.getMessage() for r in caplog.records if "run-id version" in r.getMessage()]
    assert "1 recorded run(s) were made under run-id version 1" in said
    assert f"version {RUN_ID_VERSION}" in said
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="orchestrator"):
        run_sweep(workflow_data(), out=out)
    assert not [r for r in caplog.records if "run-id version" in r.getMessage()]
    with Ledger.of(out, create=False) as ledger:
        assert ledger.get("f" * 64) is not None
        assert ledger.meta("run_id_version") == str(RUN_ID_VERSION)


def test_a_new_ledger_says_nothing(monkeypatch, tmp_path, caplog):
    monkeypatch.setattr(sweep_module, "run_task", FakeTask())
    with caplog.at_level(logging.WARNING, logger="orchestrator"):
        run_sweep(workflow_data(), out=tmp_path / "out")
    assert not [r for r in caplog.records if "run-id version" in r.getMessage()]
