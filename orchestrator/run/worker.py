"""What a worker does with one run of a sweep, wherever it runs (thread, process, Dask).

It executes the run's stored deck (never rendering again, so a template edited during
a sweep cannot change a run behind its id), prunes dumps, and returns an Outcome to
the launcher. It never touches the ledger, so a cluster needs no shared database.
Every failure comes back as a failed result with a kind; nothing raises.
"""

from __future__ import annotations

import logging
import socket
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from orchestrator.errors import ConfigError, Error, ReadError, RunDirError
from orchestrator.run.engine import engine_version
from orchestrator.run.paraview import write_series
from orchestrator.run.pipeline import RunResult, execute, unfinished_result, write_result
from orchestrator.run.rundir import RunDir
from orchestrator.run.runspec import RunSpec

if TYPE_CHECKING:
    from orchestrator.run.executors import StopFlag

log = logging.getLogger(__name__)

#: Error classes raised around a run -> the failure kind recorded for it.
ERROR_KINDS = (
    (ConfigError, "config_error"),
    (ReadError, "read_error"),
    (RunDirError, "rundir_error"),
    (Error, "error"),
)


@dataclass(frozen=True)
class Outcome:
    result: RunResult
    host: str
    wall_time_s: float


def run_task(spec: RunSpec, run_dir: str, keep_dumps: str, stop: StopFlag | None) -> Outcome:
    """Run ``spec`` in ``run_dir`` (made by the launcher) and report how it went."""
    start = time.monotonic()
    path = Path(run_dir)
    if stop is not None and stop.is_set():
        result = _failed(spec, path, "interrupted", "stopped before it started")
    elif (found := engine_version(spec.engine.executable)) != spec.engine_version:
        result = _failed(
            spec,
            path,
            "engine_mismatch",
            f"this worker's engine is {found!r}, the run id was made for "
            f"{spec.engine_version!r}; install the same LIGGGHTS on every worker",
        )
    else:
        try:
            run = RunDir.open(path)
            result = execute(spec, path, stop=stop, prepared=run.prepared())
            RunDir.open(path)  # the inputs are still those the run id names
        except Error as exc:
            kind = next(k for cls, k in ERROR_KINDS if isinstance(exc, cls))
            result = _failed(spec, path, kind, str(exc))
        except Exception as exc:  # a bug must not end the sweep: it is data too
            log.exception("%s: unexpected error", spec.label)
            result = _failed(spec, path, "worker_error", f"{type(exc).__name__}: {exc}")
        if keep_dumps == "all" and result.status == "complete":
            _paraview_series(path)
        RunDir(path).prune_dumps(keep_dumps)
    return Outcome(result, socket.gethostname(), time.monotonic() - start)


def _paraview_series(path: Path) -> None:
    """The run's dump series for ParaView; a failure here costs the files, not the run."""
    try:
        write_series(path, RunDir(path).prepared().timestep)
    except (Error, OSError, KeyError, ValueError) as exc:
        log.warning("%s: no ParaView series: %s", path.name[:12], exc)


def _failed(spec: RunSpec, path: Path, kind: str, reason: str) -> RunResult:
    result = unfinished_result(spec, path)
    result.failure_kind, result.failure_reason = kind, reason
    write_result(path, result)
    return result
