"""The SQLite ledger: states, transactions, the cache rule, reopening."""

import sqlite3

import pytest

from orchestrator.layout import LEDGER_NAME
from orchestrator.sweep.ledger import Finished, Ledger, LedgerError, NewRun


def new(run_id: str, value: float = 0.1) -> NewRun:
    return NewRun(
        run_id, "lifting_cylinder", "lc", {"rolling_friction": value}, 1, f"runs/{run_id}"
    )


@pytest.fixture
def ledger(tmp_path):
    with Ledger.of(tmp_path) as ledger:
        yield ledger


def test_new_runs_are_pending_and_adding_them_again_changes_nothing(ledger):
    assert ledger.add([new("a"), new("b", 0.2)]) == 2
    ledger.start("a")
    assert ledger.add([new("a"), new("b", 0.2), new("c", 0.3)]) == 1
    assert ledger.counts() == {
        "pending": 2,
        "running": 1,
        "complete": 0,
        "failed": 0,
        "interrupted": 0,
    }
    assert [r["id"] for r in ledger.rows()] == ["a", "b", "c"]
    assert ledger.get("b")["parameters"] == {"rolling_friction": 0.2}


def test_a_finished_run_keeps_its_measures_failure_and_times(ledger):
    ledger.add([new("a"), new("b")])
    ledger.start("a")
    ledger.finish("a", Finished("complete", {"aor_deg": 31.5}, None, None, 2.0, 2.5, "node1"))
    ledger.start("b")
    ledger.finish("b", Finished("failed", {}, "lost_atoms", "atom count fell from 9 to 3"))
    a, b = ledger.get("a"), ledger.get("b")
    assert a["status"] == "complete" and a["measures"] == {"aor_deg": 31.5}
    assert (a["loop_time_s"], a["wall_time_s"], a["host"], a["attempts"]) == (2.0, 2.5, "node1", 1)
    assert a["started_at"] <= a["finished_at"]
    assert (b["failure_kind"], b["failure_reason"]) == ("lost_atoms", "atom count fell from 9 to 3")
    assert [r["id"] for r in ledger.rows("failed")] == ["b"]


def test_a_complete_run_is_never_started_again(ledger):
    ledger.add([new("a")])
    ledger.start("a")
    ledger.finish("a", Finished("complete", {"aor_deg": 30.0}))
    with pytest.raises(LedgerError, match="never run again"):
        ledger.start("a")
    assert ledger.get("a")["attempts"] == 1


def test_a_restarted_run_counts_its_attempts_and_forgets_its_old_failure(ledger):
    ledger.add([new("a")])
    ledger.start("a")
    ledger.finish("a", Finished("interrupted", {}, "interrupted", "stopped"))
    ledger.start("a")
    row = ledger.get("a")
    assert (row["status"], row["attempts"], row["failure_kind"]) == ("running", 2, None)


def test_unknown_runs_and_states_are_refused(ledger):
    with pytest.raises(LedgerError, match="no run"):
        ledger.start("missing")
    ledger.add([new("a")])
    with pytest.raises(LedgerError, match="cannot finish as 'pending'"):
        ledger.finish("a", Finished("pending", {}))


def test_a_failed_transaction_leaves_no_trace(ledger):
    ledger.add([new("a")])
    with pytest.raises(RuntimeError), ledger.transaction() as db:
        db.execute("UPDATE runs SET status = 'running' WHERE id = 'a'")
        raise RuntimeError("crash in the middle")
    assert ledger.get("a")["status"] == "pending"


def test_the_ledger_persists_in_wal_mode_and_reads_without_creating(tmp_path):
    with Ledger.of(tmp_path) as ledger:
        ledger.add([new("a")])
        ledger.start("a")
    with Ledger.of(tmp_path, create=False) as reader:
        assert reader.get("a")["status"] == "running"
    mode = sqlite3.connect(tmp_path / LEDGER_NAME).execute("PRAGMA journal_mode").fetchone()[0]
    assert mode == "wal"
    with pytest.raises(LedgerError, match="no ledger"):
        Ledger.of(tmp_path / "elsewhere", create=False)
    assert not (tmp_path / "elsewhere").exists()


def test_a_ledger_of_another_schema_version_is_refused(tmp_path):
    Ledger.of(tmp_path).close()
    db = sqlite3.connect(tmp_path / LEDGER_NAME)
    db.execute("UPDATE meta SET value = '99' WHERE key = 'schema_version'")
    db.commit()
    db.close()
    with pytest.raises(LedgerError, match="schema version 99"):
        Ledger.of(tmp_path)
