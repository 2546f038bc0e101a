"""The ledger: one SQLite database per output directory, a row per run, the sweep's cache.

Only the process that launches a sweep writes it (workers on a cluster never touch it);
every state change is one transaction. WAL mode lets ``demcal status`` and ``demcal
results`` read while a sweep writes; readers open it read-only (``create=False``), so a
ledger they cannot write is still read. A ``complete`` row is never run again.

The ledger is a cache of the run directories, not their master: a damaged one
(``LedgerDamaged``) is rebuilt from them (``sweep.repair``).
"""

from __future__ import annotations

import contextlib
import json
import sqlite3
import urllib.parse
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


class LedgerDamaged(LedgerError):
    """The ledger file is not a readable ledger of this schema (truncated, overwritten,
    another version): rebuild it from the run directories."""

    def __init__(self, path: Path, problem: str):
        super().__init__(
            f"{path}: {problem}; the run directories hold every result: "
            f"`demcal status --repair {path.parent}` rebuilds the ledger from them "
            "(a sweep does it by itself)"
        )
        self.path = path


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
    """``create=False`` opens an existing ledger read-only and never writes to it."""

    def __init__(self, path: Path, *, create: bool = True):
        self.path = Path(path)
        self.readonly = not create
        if not create and not self.path.exists():
            raise LedgerError(
                f"no ledger at {self.path}; run `demcal sweep` to make one (or "
                f"`demcal status --repair {self.path.parent}` if its run folders are there)"
            )
        try:
            self._db = self._connect_readonly() if self.readonly else self._connect()
        except sqlite3.DatabaseError as exc:
            raise LedgerDamaged(self.path, f"not a readable ledger ({exc})") from None
        try:
            self._open(create)
        except sqlite3.DatabaseError as exc:
            self._db.close()
            raise LedgerDamaged(self.path, f"not a readable ledger ({exc})") from None
        except LedgerError:
            self._db.close()
            raise

    def _connect(self) -> sqlite3.Connection:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        db = sqlite3.connect(self.path, isolation_level=None, timeout=30.0)
        db.row_factory = sqlite3.Row
        db.execute("PRAGMA journal_mode=WAL")
        db.execute("PRAGMA synchronous=NORMAL")
        return db

    def _connect_readonly(self) -> sqlite3.Connection:
        """``mode=ro``; in a folder we cannot write and with no write-ahead log left (a
        sweep that ended cleanly), SQLite cannot make the WAL index a reader needs, so
        the file is read as immutable: it holds every committed change."""
        uri = f"file:{urllib.parse.quote(str(self.path.resolve()))}"
        db = sqlite3.connect(f"{uri}?mode=ro", uri=True, isolation_level=None, timeout=30.0)
        try:
            db.execute("SELECT COUNT(*) FROM sqlite_master").fetchone()
        except sqlite3.OperationalError as exc:
            wal = self.path.with_name(self.path.name + "-wal")
            cannot_index = any(w in str(exc) for w in ("readonly", "unable to open"))
            if not cannot_index or wal.exists():
                db.close()
                raise
            db.close()
            db = sqlite3.connect(f"{uri}?immutable=1", uri=True, isolation_level=None)
        db.row_factory = sqlite3.Row
        return db

    def _open(self, create: bool) -> None:
        if create:
            with self.transaction() as db:
                for statement in _SCHEMA.split(";"):
                    if statement.strip():
                        db.execute(statement)
                self._check_version(create)
        else:
            self._check_version(create)
        problem = self._db.execute("PRAGMA quick_check").fetchone()[0]
        if problem != "ok":
            raise LedgerDamaged(self.path, f"the ledger is damaged ({problem})")

    @classmethod
    def of(cls, out_dir: Path, *, create: bool = True) -> Ledger:
        """The ledger of an output directory."""
        return cls(Path(out_dir) / LEDGER_NAME, create=create)

    def _check_version(self, create: bool) -> None:
        try:
            row = self._db.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()
        except sqlite3.OperationalError as exc:  # no meta table: not a ledger
            raise LedgerDamaged(self.path, f"not a ledger ({exc})") from None
        if row is None and create:
            self._db.execute(
                "INSERT INTO meta VALUES ('schema_version', ?)", (str(SCHEMA_VERSION),)
            )
        elif row is None or row[0] != str(SCHEMA_VERSION):
            found = "none" if row is None else row[0]
            raise LedgerDamaged(
                self.path, f"ledger schema version {found}, this demcal reads {SCHEMA_VERSION}"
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
        """Record runs not seen before as ``pending``; known ones keep their state and take
        the experiment's current name (a renamed experiment is the same run)."""
        runs = list(runs)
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
            added = db.total_changes - before
            db.executemany(
                "UPDATE runs SET label = ? WHERE id = ? AND label != ?",
                [(r.label, r.id, r.label) for r in runs],
            )
            return added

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

    def restore(
        self,
        run: NewRun,
        end: Finished,
        *,
        created_at: str,
        started_at: str | None,
        finished_at: str | None,
    ) -> None:
        """Record a run as its run directory says it ended (rebuilding a lost ledger)."""
        with self.transaction() as db:
            db.execute(
                "INSERT OR REPLACE INTO runs (id, experiment, label, parameters, seed, status,"
                " failure_kind, failure_reason, measures, loop_time_s, wall_time_s, attempts,"
                " created_at, started_at, finished_at, host, run_dir)"
                " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, 1, ?, ?, ?, ?, ?)",
                (
                    run.id,
                    run.experiment,
                    run.label,
                    json.dumps(run.parameters),
                    run.seed,
                    end.status,
                    end.failure_kind,
                    end.failure_reason,
                    json.dumps(end.measures, default=float),
                    end.loop_time_s,
                    end.wall_time_s,
                    created_at,
                    started_at,
                    finished_at,
                    end.host,
                    run.run_dir,
                ),
            )

    def mark_missing(self, run_id: str, reason: str) -> None:
        """A recorded run whose result is gone: ``pending`` again, with the reason."""
        with self.transaction() as db:
            self._update(
                db,
                run_id,
                "status = 'pending', measures = NULL, failure_kind = 'missing', "
                "failure_reason = ?, finished_at = NULL",
                (reason,),
            )

    def drop(self, run_ids: Iterable[str]) -> int:
        """Forget runs that never ran (recorded while the engine was missing)."""
        with self.transaction() as db:
            before = db.total_changes
            db.executemany("DELETE FROM runs WHERE id = ?", [(i,) for i in run_ids])
            return db.total_changes - before

    def _update(self, db: sqlite3.Connection, run_id: str, assignments: str, values) -> None:
        # the assignments are literals of this module, never user input
        cursor = db.execute(f"UPDATE runs SET {assignments} WHERE id = ?", (*values, run_id))
        if cursor.rowcount != 1:
            raise LedgerError(f"{self.path}: no run {run_id} in the ledger")

    # --- reads ------------------------------------------------------------------------

    @contextlib.contextmanager
    def _reading(self) -> Iterator[None]:
        """A read that meets a damaged page (past the quick check) says so plainly."""
        try:
            yield
        except sqlite3.DatabaseError as exc:
            raise LedgerDamaged(self.path, f"the ledger is damaged ({exc})") from None

    def get(self, run_id: str) -> dict[str, Any] | None:
        with self._reading():
            row = self._db.execute("SELECT * FROM runs WHERE id = ?", (run_id,)).fetchone()
        return _decode(row) if row is not None else None

    def meta(self, key: str) -> str | None:
        with self._reading():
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
        with self._reading():
            return [_decode(row) for row in self._db.execute(query, args)]

    def counts(self) -> dict[str, int]:
        """Runs by status, every status present (zero when none)."""
        with self._reading():
            found = dict(self._db.execute("SELECT status, COUNT(*) FROM runs GROUP BY status"))
        return {status: int(found.get(status, 0)) for status in STATUSES}


def _decode(row: sqlite3.Row) -> dict[str, Any]:
    out = dict(row)
    for key in _JSON_COLUMNS:
        out[key] = json.loads(out[key]) if out[key] is not None else {}
    return out
