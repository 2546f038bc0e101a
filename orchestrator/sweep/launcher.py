"""The sweep launcher: plan runs from a design, submit them, collect, record.

Planning turns a workflow's design into RunSpecs and their run directories; the ledger
decides which still need to run (``complete`` ones never do); runs go to an executor
with at most ``slots`` in flight; each outcome becomes one ledger transaction. A stop
request (SIGINT/SIGTERM through ``stop_on_signals``) ends the running engines, marks
their runs ``interrupted`` and returns; the next sweep on the same directory resumes.
Only this process writes the ledger.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import logging
import os
import signal
import threading
import uuid
from collections import deque
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from orchestrator.errors import ConfigError, RunDirError
from orchestrator.layout import LEDGER_NAME, LOCK_NAME, RUN_RESULT_NAME, RUNS_DIR, SPEC_NAME
from orchestrator.run.executors import open_backend
from orchestrator.run.rundir import RunDir
from orchestrator.run.runspec import RUN_ID_VERSION, RunSpec
from orchestrator.run.worker import Outcome, run_task
from orchestrator.sweep.ledger import STATUSES, Finished, Ledger, LedgerDamaged, LedgerError, NewRun
from orchestrator.sweep.plan import executor_config, plan
from orchestrator.sweep.repair import NOT_RUN_KINDS, Rebuilt, open_ledger, rebuild
from orchestrator.sweep.repair import entry as ledger_entry
from orchestrator.sweep.results import failure_summary
from orchestrator.workflow.load import load_workflow

log = logging.getLogger(__name__)

POLL_S = 0.5
#: How long to wait for running engines to stop after a stop request.
STOP_GRACE_S = 60.0


@dataclass
class Progress:
    """Counts of one sweep session, passed to ``on_progress`` after every change."""

    total: int  # runs in the design
    cached: int  # already complete (or failed, not retried) before this session
    todo: int  # runs this session executes
    done: int = 0
    failed: int = 0
    interrupted: int = 0
    running: int = 0

    @property
    def finished(self) -> int:
        return self.done + self.failed + self.interrupted


@dataclass
class SweepReport:
    out_dir: Path
    progress: Progress
    counts: dict[str, int]  # ledger status counts over this design's runs
    failures: list[dict[str, Any]] = field(default_factory=list)
    stopped: bool = False
    rows: list[dict[str, Any]] = field(default_factory=list)  # ledger rows of these runs

    @property
    def ok(self) -> bool:
        return not self.stopped and self.counts.get("failed", 0) == 0

    def to_json(self) -> dict[str, Any]:
        p = self.progress
        return {
            "out_dir": str(self.out_dir),
            "runs": p.total,
            "cached": p.cached,
            "ran": p.finished,
            "counts": self.counts,
            "stopped": self.stopped,
            "failures": self.failures,
        }


# --- the launcher --------------------------------------------------------------------------


def run_sweep(
    source,
    overrides: list[str] | None = None,
    *,
    out: Path | None = None,
    executor: str | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    retry_failed: bool = False,
    stop: threading.Event | None = None,
    on_progress: Callable[[Progress], None] | None = None,
    handle_signals: bool = False,
    points: list[dict[str, float]] | None = None,
    repeats: int | None = None,
    experiments: list[str] | None = None,
) -> SweepReport:
    """Run (or resume) the sweep of a workflow into ``out`` and report how it ended.

    ``stop`` ends the sweep cleanly when set; ``handle_signals`` sets it on SIGINT and
    SIGTERM (the command line does this; it needs the main thread). ``points`` replaces
    the workflow's design with explicit parameter sets, each run ``repeats`` times;
    ``experiments`` runs only the experiments of those names.
    """
    workflow = load_workflow(source, overrides)
    config = executor_config(workflow, executor, workers, scheduler)
    out_dir = Path(out) if out is not None else workflow.output_dir
    stop = stop or threading.Event()
    signals = stop_on_signals(stop) if handle_signals else contextlib.nullcontext()
    with signals, _exclusive(out_dir), open_ledger(out_dir) as ledger:
        _note_run_id_version(ledger, out_dir)
        specs = plan(workflow, points, repeats, experiments)
        ledger.add(_new_run(spec) for spec in specs)
        _forget_never_run(ledger, out_dir, specs)
        _check_cached(ledger, out_dir / RUNS_DIR, specs)
        runs, refused = _prepare(specs, out_dir / RUNS_DIR)
        _adopt_results(ledger, runs, specs)
        rows = {row["id"]: row for row in ledger.rows()}
        todo = [spec for spec in specs if not _cached(rows[spec.run_id], retry_failed)]
        progress = Progress(total=len(specs), cached=len(specs) - len(todo), todo=len(todo))
        launcher = _Launcher(ledger, runs, workflow.keep_dumps, progress, on_progress)
        for spec in todo:
            if spec.run_id in refused:
                launcher.refuse(spec, refused[spec.run_id])
            else:
                runs[spec.run_id].stop_engines()
                runs[spec.run_id].clear_results()
        todo = [spec for spec in todo if spec.run_id not in refused]
        log.info(
            "sweep %s: %d run(s), %d to run, %d cached, %d refused, in %s",
            workflow.name,
            progress.total,
            len(todo),
            progress.cached,
            len(refused),
            out_dir,
        )
        if todo and not stop.is_set():
            with open_backend(config) as backend:
                launcher.run(backend, todo, stop)
        ids = {spec.run_id for spec in specs}
        rows = [row for row in ledger.rows() if row["id"] in ids]
    counts = dict.fromkeys(STATUSES, 0)
    for row in rows:
        counts[row["status"]] += 1
    failures = [failure_summary(row) for row in rows if row["status"] == "failed"]
    return SweepReport(out_dir, progress, counts, failures, stopped=launcher.stopped, rows=rows)


def _cached(row: dict[str, Any], retry_failed: bool) -> bool:
    """Whether a run stays as the ledger has it: complete, or failed (unless retried);
    a failure that never started an engine (``missing_engine``) is no result."""
    if row["status"] == "complete":
        return True
    if row["status"] == "failed":
        return not retry_failed and row["failure_kind"] not in NOT_RUN_KINDS
    return False


def _check_cached(ledger: Ledger, root: Path, specs: list[RunSpec]) -> None:
    """A complete run whose folder lost its result (or whose inputs were changed) is
    marked missing and runs again; a damaged folder is moved aside, never deleted."""
    states = {row["id"]: row["status"] for row in ledger.rows("complete")}
    for spec in specs:
        if spec.run_id not in states:
            continue
        path = root / spec.run_id
        try:
            stored = RunDir.open(path).result()
        except RunDirError as exc:
            if path.is_dir():
                aside = root / f".damaged-{spec.run_id[:16]}-{uuid.uuid4().hex[:8]}"
                path.rename(aside)
                problem = f"{exc}; moved to {aside.name}"
            else:
                problem = f"its run directory {path} is gone"
        else:
            if stored is not None and stored.get("status") == "complete":
                continue
            problem = f"{path / RUN_RESULT_NAME} is missing"
        log.warning("%s was recorded complete but %s: running it again", spec.label, problem)
        ledger.mark_missing(spec.run_id, problem)


def _adopt_results(ledger: Ledger, runs: dict[str, RunDir], specs: list[RunSpec]) -> None:
    """A run folder that holds a complete result the ledger does not know (a ledger
    lost or replaced since) is recorded from its folder instead of being run again."""
    rows = {row["id"]: row for row in ledger.rows()}
    for spec in specs:
        run = runs.get(spec.run_id)
        if run is None or rows[spec.run_id]["status"] == "complete":
            continue
        stored = run.result()
        if stored is None or stored.get("status") != "complete":
            continue
        entry = ledger_entry(run)
        if entry is not None:
            _, end, times = entry
            log.info("%s: complete in %s; recorded from its folder", spec.label, run.path)
            ledger.restore(_new_run(spec), end, **times)


def _forget_never_run(ledger: Ledger, out_dir: Path, specs: list[RunSpec]) -> None:
    """Runs recorded while the engine was missing (run id made for engine version
    ``unknown``) never ran; once the engine is found their ids are no longer planned,
    so they would stay as failures forever: the ledger forgets them."""
    found = {s.engine.executable for s in specs if s.engine_version != "unknown"}
    planned = {s.run_id for s in specs}
    if not found:
        return
    phantoms = []
    for row in ledger.rows("failed"):
        if row["failure_kind"] not in NOT_RUN_KINDS or row["id"] in planned:
            continue
        try:
            engine = json.loads((out_dir / row["run_dir"] / SPEC_NAME).read_text())["engine"]
        except (OSError, ValueError, KeyError, TypeError):
            continue
        if engine.get("version") == "unknown" and engine.get("executable") in found:
            phantoms.append(row["id"])
    if phantoms:
        ledger.drop(phantoms)
        log.warning(
            "forgot %d run(s) recorded while the engine was missing (they never ran; "
            "the engine is found now)",
            len(phantoms),
        )


def _prepare(specs: list[RunSpec], root: Path) -> tuple[dict[str, RunDir], dict[str, str]]:
    """The run directory of every spec; a spec whose deck cannot be rendered (an unsafe
    parameter set, a rig too small) is refused with the reason, and the sweep goes on."""
    runs, refused = {}, {}
    for spec in specs:
        try:
            runs[spec.run_id] = RunDir.create(root, spec)
        except ConfigError as exc:  # a damaged run directory (RunDirError) is not refused
            log.info("%s at %s: refused: %s", spec.label, spec.values, exc)
            refused[spec.run_id] = str(exc)
    return runs, refused


class _Launcher:
    """Keeps ``slots`` runs in flight and turns each outcome into a ledger transaction."""

    def __init__(self, ledger, runs, keep_dumps, progress, on_progress):
        self.ledger = ledger
        self.runs = runs
        self.keep_dumps = keep_dumps
        self.progress = progress
        self.on_progress = on_progress or (lambda progress: None)
        self.stopped = False

    def run(self, backend, todo: list[RunSpec], stop: threading.Event) -> None:
        queue = deque(todo)
        inflight: dict[Future, RunSpec] = {}
        try:
            while queue or inflight:
                if stop.is_set():
                    break
                while queue and len(inflight) < backend.slots:
                    spec = queue.popleft()
                    self.ledger.start(spec.run_id)
                    future = backend.executor.submit(
                        run_task,
                        spec,
                        str(self.runs[spec.run_id].path),
                        self.keep_dumps,
                        backend.stop,
                    )
                    inflight[future] = spec
                    self._report(running=+1)
                finished, _ = wait(inflight, timeout=POLL_S, return_when=FIRST_COMPLETED)
                for future in finished:
                    self._record(inflight.pop(future), future)
        finally:
            if inflight or stop.is_set():
                self.stopped = True
                log.warning("stopping: %d running engine(s) will be ended", len(inflight))
                backend.stop.set()
                finished, _ = wait(inflight, timeout=STOP_GRACE_S)
                for future in finished:
                    self._record(inflight.pop(future), future, stopping=True)
                for future, spec in inflight.items():
                    future.cancel()
                    self._finish(spec, Finished("interrupted", {}, "interrupted", "stopped"))

    def refuse(self, spec: RunSpec, reason: str) -> None:
        """A run whose deck could not be rendered: failed before it started."""
        self._report(running=+1)
        self._finish(spec, Finished("failed", {}, "config_error", reason))

    def _record(self, spec: RunSpec, future: Future, stopping: bool = False) -> None:
        try:
            outcome: Outcome = future.result()
        except Exception as exc:  # the worker itself died (a killed process, a lost node)
            kind = "interrupted" if stopping else "worker_error"
            end = Finished(
                "interrupted" if stopping else "failed", {}, kind, f"{type(exc).__name__}: {exc}"
            )
        else:
            r = outcome.result
            status = r.status
            if status != "complete":
                status = "interrupted" if r.failure_kind == "interrupted" else "failed"
            end = Finished(
                status,
                r.measures,
                r.failure_kind,
                r.failure_reason,
                r.loop_time_s,
                outcome.wall_time_s,
                outcome.host,
            )
        if end.status == "failed":
            log.info("%s failed (%s): %s", spec.label, end.failure_kind, end.failure_reason)
        self._finish(spec, end)

    def _finish(self, spec: RunSpec, end: Finished) -> None:
        self.ledger.finish(spec.run_id, end)
        key = {"complete": "done", "failed": "failed", "interrupted": "interrupted"}[end.status]
        self._report(running=-1, **{key: +1})

    def _report(self, **changes: int) -> None:
        for name, delta in changes.items():
            setattr(self.progress, name, getattr(self.progress, name) + delta)
        self.on_progress(self.progress)


def _note_run_id_version(ledger: Ledger, out_dir: Path) -> None:
    """Say once when a ledger's runs were hashed by another run-id recipe: none of them
    can be reused, and a silent rerun of everything would look like a lost cache."""
    found = ledger.meta("run_id_version") or "1"
    if found == str(RUN_ID_VERSION):
        return
    recorded = len(ledger.rows())
    if recorded:
        log.warning(
            "%s: its %d recorded run(s) were made under run-id version %s and this demcal "
            "hashes runs with version %d, so none of them is reused; they stay in %s "
            "(use a new output folder to keep them apart)",
            out_dir,
            recorded,
            found,
            RUN_ID_VERSION,
            out_dir / RUNS_DIR,
        )
    ledger.set_meta("run_id_version", str(RUN_ID_VERSION))


def _new_run(spec: RunSpec) -> NewRun:
    return NewRun(
        id=spec.run_id,
        experiment=spec.experiment,
        label=spec.label,
        parameters=dict(spec.values),
        seed=spec.seed,
        run_dir=f"{RUNS_DIR}/{spec.run_id}",
    )


def repair_ledger(out_dir: Path) -> Rebuilt:
    """Rebuild ``out_dir``'s ledger from its run directories (``demcal status --repair``),
    holding the folder's lock; a readable old ledger is kept as ``.replaced-<time>``."""
    out_dir = Path(out_dir)
    with _exclusive(out_dir):
        tag = "damaged"
        if (out_dir / LEDGER_NAME).exists():
            with contextlib.suppress(LedgerDamaged):
                Ledger.of(out_dir, create=False).close()
                tag = "replaced"
        return rebuild(out_dir, tag)


@contextlib.contextmanager
def _exclusive(out_dir: Path) -> Iterator[None]:
    """One writer at a time per output folder: ``sweep``, ``run`` (a one-set sweep),
    ``calibrate``, ``fidelity`` and ``status --repair`` all take this lock (the kernel
    drops it if the holder dies)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    with open(out_dir / LOCK_NAME, "a+") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            holder = handle.read().strip() or "?"
            raise LedgerError(
                f"another sweep or run (pid {holder}) is using {out_dir}; wait for it to "
                "end or stop it first"
            ) from None
        handle.seek(0)
        handle.truncate()
        handle.write(str(os.getpid()))
        handle.flush()
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


@contextlib.contextmanager
def stop_on_signals(stop: threading.Event) -> Iterator[None]:
    """SIGINT and SIGTERM set ``stop`` (a second one aborts at once); main thread only."""
    previous = {}

    def handler(signum, frame):
        if stop.is_set():
            raise KeyboardInterrupt
        log.warning("%s: stopping the sweep; send it again to abort", signal.Signals(signum).name)
        stop.set()

    for sig in (signal.SIGINT, signal.SIGTERM):
        previous[sig] = signal.signal(sig, handler)
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)
