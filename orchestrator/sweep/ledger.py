"""The ledger: one SQLite database per output directory, a row per run, the sweep's cache.

Only the process that launches a sweep writes it (workers on a cluster never touch it);
every state change is one transaction. WAL mode lets ``demcal status`` and ``demcal
results`` read while a sweep writes. A ``complete`` row is never run again.
"""

from __future__ import annotations

import contextlib
import json
import sqlite3
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from orchestrator.errors import Error
from orchestrator.layout import LEDGER_NAME

SCHEMA_VERSION = 1
STATUSES = ("pending", "running", "complete", "failed", "interrupted")

_SCHEMA = f"""
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS runs (
    id TEXT PRIMARY KEY,
    experiment TEXT NOT NULL,
    label TEXT NOT NULL,
    parameters TEXT NOT NULL,
    seed INTEGER NOT NULL,
    status TEXT NOT NULL CHECK (status IN ({", ".join(repr(s) for s in STATUSES)})),
    failure_kind TEXT,
    failure_reason TEXT,
    measures TEXT,
    loop_time_s REAL,
    wall_time_s REAL,
    attempts INTEGER NOT NULL DEFAULT 0,
    created_at TEXT NOT NULL,
    started_at TEXT,
    finished_at TEXT,
    host TEXT,
    run_dir TEXT NOT NULL
);
CREATE INDEX IF NOT EXISTS runs_status ON runs (status);
"""

_JSON_COLUMNS = ("parameters", "measures")


class LedgerError(Error, RuntimeError):
    """The ledger cannot be opened or does not hold what was asked for."""


def now() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


@dataclass(frozen=True)
class NewRun:
    """What the ledger learns about a run before it starts."""

    id: str
    experiment: str
    label: str
    parameters: dict[str, float]
    seed: int
    run_dir: str


@dataclass(frozen=True)
class Finished:
    """How a run ended, as the launcher reports it."""

    status: str  # complete, failed or interrupted
    measures: dict[str, Any]
    failure_kind: str | None = None
    failure_reason: str | None = None
    loop_time_s: float | None = None
    wall_time_s: float | None = None
    host: str | None = None


class Ledger:
    def __init__(self, path: Path, *, create: bool = True):
        self.path = Path(path)
        if not create and not self.path.exists():
            raise LedgerError(f"no ledger at {self.path}; run `demcal sweep` to make one")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._db = sqlite3.connect(self.path, isolation_level=None, timeout=30.0)
        self._db.row_factory = sqlite3.Row
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=NORMAL")
        if create:
            with self.transaction() as db:
                for statement in _SCHEMA.split(";"):
                    if statement.strip():
                        db.execute(statement)
                self._check_version(create)
        else:
            self._check_version(create)

    @classmethod
    def of(cls, out_dir: Path, *, create: bool = True) -> Ledger:
        """The ledger of an output directory."""
        return cls(Path(out_dir) / LEDGER_NAME, create=create)

    def _check_version(self, create: bool) -> None:
        row = self._db.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()
        if row is None and create:
            self._db.execute(
                "INSERT INTO meta VALUES ('schema_version', ?)", (str(SCHEMA_VERSION),)
            )
        elif row is None or int(row[0]) != SCHEMA_VERSION:
            found = "none" if row is None else row[0]
            raise LedgerError(
                f"{self.path}: ledger schema version {found}, this demcal reads "
                f"{SCHEMA_VERSION}; use a new output directory"
            )

    @contextlib.contextmanager
    def transaction(self) -> Iterator[sqlite3.Connection]:
        """One atomic state change (BEGIN IMMEDIATE ... COMMIT, rolled back on error)."""
        self._db.execute("BEGIN IMMEDIATE")
        try:
            yield self._db
        except BaseException:
            self._db.execute("ROLLBACK")
            raise
        self._db.execute("COMMIT")

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> Ledger:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # --- writes (the launching process only) ------------------------------------------

    def add(self, runs: Iterable[NewRun]) -> int:
        """Record runs not seen before as ``pending``; known ones keep their state."""
        stamp = now()
        with self.transaction() as db:
            before = db.total_changes
            db.executemany(
                "INSERT OR IGNORE INTO runs (id, experiment, label, parameters, seed, status,"
                " created_at, run_dir) VALUES (?, ?, ?, ?, ?, 'pending', ?, ?)",
                [
                    (
                        r.id,
                        r.experiment,
                        r.label,
                        json.dumps(r.parameters),  # in design order, for tables
                        r.seed,
                        stamp,
                        r.run_dir,
                    )
                    for r in runs
                ],
            )
            return db.total_changes - before

    def start(self, run_id: str) -> None:
        """The run was handed to a worker: ``running``, one more attempt.

        A complete run is refused: the ledger is the cache, identical inputs never run twice.
        """
        with self.transaction() as db:
            row = db.execute("SELECT status FROM runs WHERE id = ?", (run_id,)).fetchone()
            if row is not None and row[0] == "complete":
                raise LedgerError(f"run {run_id} is complete; a complete run is never run again")
            self._update(
                db,
                run_id,
                "status = 'running', attempts = attempts + 1, started_at = ?, "
                "finished_at = NULL, failure_kind = NULL, failure_reason = NULL",
                (now(),),
            )

    def finish(self, run_id: str, end: Finished) -> None:
        if end.status not in ("complete", "failed", "interrupted"):
            raise LedgerError(f"a run cannot finish as {end.status!r}")
        with self.transaction() as db:
            self._update(
                db,
                run_id,
                "status = ?, measures = ?, failure_kind = ?, failure_reason = ?, "
                "loop_time_s = ?, wall_time_s = ?, host = ?, finished_at = ?",
                (
                    end.status,
                    json.dumps(end.measures, default=float),
                    end.failure_kind,
                    end.failure_reason,
                    end.loop_time_s,
                    end.wall_time_s,
                    end.host,
                    now(),
                ),
            )

    def _update(self, db: sqlite3.Connection, run_id: str, assignments: str, values) -> None:
        # the assignments are literals of this module, never user input
        cursor = db.execute(f"UPDATE runs SET {assignments} WHERE id = ?", (*values, run_id))
        if cursor.rowcount != 1:
            raise LedgerError(f"{self.path}: no run {run_id} in the ledger")

    # --- reads ------------------------------------------------------------------------

    def get(self, run_id: str) -> dict[str, Any] | None:
        row = self._db.execute("SELECT * FROM runs WHERE id = ?", (run_id,)).fetchone()
        return _decode(row) if row is not None else None

    def meta(self, key: str) -> str | None:
        row = self._db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return None if row is None else row[0]

    def set_meta(self, key: str, value: str) -> None:
        with self.transaction() as db:
            db.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (key, value))

    def rows(self, status: str | None = None) -> list[dict[str, Any]]:
        """Every run (or those in ``status``), in the order they were first recorded."""
        query = "SELECT * FROM runs"
        args: tuple = ()
        if status is not None:
            query += " WHERE status = ?"
            args = (status,)
        query += " ORDER BY created_at, rowid"
        return [_decode(row) for row in self._db.execute(query, args)]

    def counts(self) -> dict[str, int]:
        """Runs by status, every status present (zero when none)."""
        found = dict(self._db.execute("SELECT status, COUNT(*) FROM runs GROUP BY status"))
        return {status: int(found.get(status, 0)) for status in STATUSES}


def _decode(row: sqlite3.Row) -> dict[str, Any]:
    out = dict(row)
    for key in _JSON_COLUMNS:
        out[key] = json.loads(out[key]) if out[key] is not None else {}
    return out
