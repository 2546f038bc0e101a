"""The ledger rebuilt from the run directories, which are the source of truth.

A run directory holds its inputs (checked by ``RunDir.open``) and, once it ran, its
``result.json``: status, measures, failure kind and reason, times. A ledger that is
missing, truncated, overwritten or of another schema is moved aside
(``ledger.sqlite.damaged-<UTC time>``, never deleted) and rebuilt from them, so no
finished run is ever run again or loses its outputs because the cache was lost.
Callers hold the output folder's lock (``sweep.lock``).
"""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from orchestrator.errors import RunDirError
from orchestrator.layout import LEDGER_NAME, RUN_RESULT_NAME, RUNS_DIR, SPEC_NAME
from orchestrator.run.rundir import RunDir
from orchestrator.run.runspec import RUN_ID_VERSION
from orchestrator.sweep.ledger import Finished, Ledger, LedgerDamaged, NewRun

log = logging.getLogger(__name__)

#: Failure kinds of runs that never started an engine: not results, run them again.
NOT_RUN_KINDS = ("missing_engine",)


@dataclass
class Rebuilt:
    """What a rebuild found: runs recorded by status, folders left out, the old file."""

    counts: dict[str, int] = field(default_factory=dict)
    skipped: list[str] = field(default_factory=list)  # run folders whose inputs are damaged
    moved_aside: list[Path] = field(default_factory=list)

    @property
    def runs(self) -> int:
        return sum(self.counts.values())

    def summary(self) -> str:
        counts = self.counts
        text = (
            f"rebuilt the ledger from {self.runs} run directories "
            f"({counts.get('complete', 0)} complete, {counts.get('failed', 0)} failed"
        )
        if counts.get("interrupted"):
            text += f", {counts['interrupted']} interrupted"
        text += ")"
        if self.skipped:
            text += f"; {len(self.skipped)} damaged run folder(s) left out"
        if self.moved_aside:
            text += "; the old ledger is kept as " + ", ".join(p.name for p in self.moved_aside)
        return text

    def to_json(self) -> dict[str, Any]:
        return {
            "runs": self.runs,
            "counts": self.counts,
            "skipped": self.skipped,
            "moved_aside": [str(p) for p in self.moved_aside],
        }


def open_ledger(out_dir: Path) -> Ledger:
    """The writable ledger of ``out_dir``, rebuilt first when it is missing (while run
    folders hold results) or damaged; the rebuild is said on stderr."""
    path = Path(out_dir) / LEDGER_NAME
    if not path.exists() or path.stat().st_size == 0:
        if _recorded(Path(out_dir)):
            log.warning("%s is missing; rebuilding it from the run directories", path)
            rebuild(out_dir)
        return Ledger(path)
    try:
        return Ledger(path)
    except LedgerDamaged as exc:
        log.warning("%s", exc)
    rebuild(out_dir)
    return Ledger(path)


def rebuild(out_dir: Path, tag: str = "damaged") -> Rebuilt:
    """Replace ``out_dir``'s ledger by one made from its run directories; the old file
    is kept as ``ledger.sqlite.<tag>-<UTC time>``."""
    out_dir = Path(out_dir)
    path = out_dir / LEDGER_NAME
    report = Rebuilt()
    scratch = out_dir / f".{LEDGER_NAME}.rebuild-{os.getpid()}"
    _remove(scratch)
    with Ledger(scratch) as fresh:
        for run_dir in _run_folders(out_dir):
            try:
                run = RunDir.open(run_dir)
            except RunDirError as exc:
                log.warning("left out of the rebuilt ledger: %s", exc)
                report.skipped.append(str(run_dir))
                continue
            found = entry(run)
            if found is None:
                continue
            new, end, times = found
            fresh.restore(new, end, **times)
            report.counts[end.status] = report.counts.get(end.status, 0) + 1
        fresh.set_meta("run_id_version", str(RUN_ID_VERSION))
    report.moved_aside = _move_aside(path, tag)
    os.replace(scratch, path)
    log.warning("%s", report.summary())
    return report


def _run_folders(out_dir: Path) -> list[Path]:
    root = out_dir / RUNS_DIR
    if not root.is_dir():
        return []
    return sorted(p for p in root.iterdir() if p.is_dir() and not p.name.startswith("."))


def _recorded(out_dir: Path) -> bool:
    """Whether any run folder holds a result (a ledger lost there loses work)."""
    return any((p / RUN_RESULT_NAME).is_file() for p in _run_folders(out_dir))


def entry(run: RunDir):
    """The ledger row of a run folder that holds a result; None when it holds none, or
    only a run that never started (no engine)."""
    result = run.result()
    if result is None or result.get("failure_kind") in NOT_RUN_KINDS:
        return None
    status = result.get("status")
    if status != "complete":
        status = "interrupted" if result.get("failure_kind") == "interrupted" else "failed"
    new = NewRun(
        id=run.run_id,
        experiment=str(result.get("experiment", "")),
        label=str(result.get("label", "")),
        parameters=dict(result.get("values") or result.get("parameters") or {}),
        seed=int(result.get("seed", 0)),
        run_dir=f"{RUNS_DIR}/{run.run_id}",
    )
    end = Finished(
        status,
        result.get("measures") or {},
        result.get("failure_kind"),
        result.get("failure_reason"),
        result.get("loop_time_s"),
        result.get("wall_time_s"),
    )
    finished = (run.path / RUN_RESULT_NAME).stat().st_mtime
    wall = result.get("wall_time_s")
    times = {
        "created_at": _stamp((run.path / SPEC_NAME).stat().st_mtime),
        "started_at": _stamp(finished - wall) if isinstance(wall, int | float) else None,
        "finished_at": _stamp(finished),
    }
    return new, end, times


def _stamp(seconds: float) -> str:
    return datetime.fromtimestamp(seconds, UTC).isoformat(timespec="milliseconds")


def _move_aside(path: Path, tag: str) -> list[Path]:
    """The ledger file (and its WAL files) renamed ``<name>.<tag>-<UTC time>``."""
    stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%S.%fZ")
    moved = []
    for suffix in ("", "-wal", "-shm"):
        source = path.with_name(path.name + suffix)
        if source.exists():
            if suffix == "" and source.stat().st_size == 0:
                source.unlink()  # an empty file holds nothing to keep
                continue
            target = path.with_name(f"{path.name}.{tag}-{stamp}{suffix}")
            os.replace(source, target)
            moved.append(target)
    return moved


def _remove(path: Path) -> None:
    for suffix in ("", "-wal", "-shm", "-journal"):
        path.with_name(path.name + suffix).unlink(missing_ok=True)
