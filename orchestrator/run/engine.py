"""The LIGGGHTS subprocess: command line, timeout, log parsing and failure kinds.

The engine never knows which experiment it runs. Decks talk to it through printed
markers (``DEMCAL_PHASE``, ``DEMCAL_SETTLED``, ``DEMCAL_UNSTABLE``, ``DEMCAL_DONE``) and the
thermo table; failures are read from the log, not only from the exit code, because
LIGGGHTS exits 0 after silently losing particles or under-filling an insertion.
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import re
import shutil
import signal
import subprocess
import tempfile
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from orchestrator.errors import SimulationError
from orchestrator.inputs.engine import EngineConfig
from orchestrator.io.enginelog import LogSummary, parse_log
from orchestrator.layout import LOG_NAME, STDERR_NAME, STDOUT_NAME
from orchestrator.run.supervise import SUPERVISOR_KILLED, die_with_parent, supervised

log = logging.getLogger(__name__)

INSTALL_HINT = "install it with: apt-get update && apt-get install -y liggghts"
POLL_S = 0.25
TAIL_LINES = 30

Progress = Callable[[float, str], None]

_BANNER = re.compile(r"^LIGGGHTS \(Version ([^,)]+)")


@dataclass(frozen=True)
class EngineResult:
    run_dir: Path
    returncode: int
    wall_time_s: float
    summary: LogSummary

    @property
    def loop_time_s(self) -> float:
        return self.summary.loop_time_s

    @property
    def not_settled(self) -> list[str]:
        return self.summary.marker_text("DEMCAL_NOT_SETTLED")


def command(deck: Path, config: EngineConfig) -> list[str]:
    """The argv of one run; ``-screen`` stays on (captured to a file): the engine's mesh
    reader writes to the screen unconditionally and crashes with ``-screen none``."""
    executable = shutil.which(config.executable)
    if executable is None:  # say why: a file that is there but not executable is no "not on PATH"
        name, given = config.executable, Path(config.executable)
        found = given if "/" in name else shutil.which(name, mode=os.F_OK)
        if found is not None and Path(found).is_file():
            at = "" if "/" in name else f"(found at {found}) "
            why = f"{at}is not executable (chmod +x it, or name the engine's binary)"
        elif "/" in name:
            why = "does not exist" if not given.exists() else "is not a file"
        else:
            why = f"is not on PATH; {INSTALL_HINT}"
        raise SimulationError("missing_engine", f"the LIGGGHTS executable {name!r} {why}")
    argv = [executable, "-in", deck.name, "-log", LOG_NAME, "-echo", "none"]
    if config.mpi_ranks > 1:
        mpirun = shutil.which(config.mpirun)
        if mpirun is None:
            raise SimulationError(
                "missing_engine",
                f"engine.mpi_ranks={config.mpi_ranks} needs {config.mpirun!r}, not on PATH",
            )
        argv = [mpirun, "-np", str(config.mpi_ranks), *argv]
    stdbuf = shutil.which("stdbuf")
    return [stdbuf, "-oL", "-eL", *argv] if stdbuf else argv


#: Open MPI's switch that keeps a singleton (one rank, no mpirun) from spawning ``orted``:
#: a trivial deck starts in 0.28 s with it against 0.40 s without (measured on Debian's
#: liggghts, 2 cores).
SINGLETON_ISOLATED = "OMPI_MCA_ess_singleton_isolated"


def environment(config: EngineConfig, base: Mapping[str, str]) -> dict[str, str]:
    """The engine's environment: Open MPI may run as root (CI containers are root), and a
    single-rank run skips the singleton's ``orted`` start-up unless the caller set it."""
    env = {**base, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}
    if config.mpi_ranks == 1:
        env.setdefault(SINGLETON_ISOLATED, "1")
    return env


def run_engine(
    deck: Path,
    config: EngineConfig,
    *,
    on_progress: Progress | None = None,
    stop: threading.Event | None = None,
) -> EngineResult:
    """Run the deck in its own directory; return the parsed log or raise SimulationError."""
    deck = Path(deck).resolve()
    run_dir = deck.parent
    argv = supervised(command(deck, config), config.timeout_s)
    env = environment(config, os.environ)
    log_path = run_dir / LOG_NAME
    log_path.unlink(missing_ok=True)
    start = time.monotonic()
    with (
        open(run_dir / STDOUT_NAME, "wb") as out,
        open(run_dir / STDERR_NAME, "wb") as err,
    ):
        proc = subprocess.Popen(
            argv,
            cwd=run_dir,
            stdout=out,
            stderr=err,
            stdin=subprocess.DEVNULL,
            env=env,
            start_new_session=True,  # its own group: stopping it ends its children too
            preexec_fn=die_with_parent(),
        )
        ended_by = _wait(proc, config.timeout_s, log_path, on_progress, stop)
    wall = time.monotonic() - start
    if ended_by is None and proc.returncode in SUPERVISOR_KILLED and wall >= config.timeout_s:
        ended_by = "timeout"  # the supervisor's limit struck first
    summary = parse_log(_read(log_path))
    result = EngineResult(run_dir, proc.returncode, wall, summary)
    _classify(result, ended_by, config)
    return result


def _wait(proc, timeout_s, log_path, on_progress, stop) -> str | None:
    deadline = time.monotonic() + timeout_s
    follow = _LogFollower(log_path)
    reported = (-1.0, "")
    while True:
        try:
            proc.wait(timeout=POLL_S)
            return None
        except subprocess.TimeoutExpired:
            pass
        if stop is not None and stop.is_set():
            _kill(proc)
            return "interrupted"
        if time.monotonic() > deadline:
            _kill(proc)
            return "timeout"
        if on_progress is not None:
            now = follow.poll()
            if now != reported:
                on_progress(*now)
                reported = now


class _LogFollower:
    """Reads only what the log gained since the last poll (complete lines), so progress
    costs the same at the end of a long run as at its start."""

    def __init__(self, path: Path):
        self.path = path
        self.offset = 0
        self.columns: list[str] = []
        self.sim_time = 0.0
        self.phase = ""

    def poll(self) -> tuple[float, str]:
        try:
            with open(self.path, "rb") as handle:
                handle.seek(self.offset)
                chunk = handle.read()
        except FileNotFoundError:
            return self.sim_time, self.phase
        complete = chunk[: chunk.rfind(b"\n") + 1]
        self.offset += len(complete)
        summary = parse_log(complete.decode(errors="replace"), self.columns)
        self.columns = summary.columns
        if summary.column("simtime"):
            self.sim_time = summary.sim_time
        self.phase = summary.phase or self.phase
        return self.sim_time, self.phase


def _kill(proc: subprocess.Popen) -> None:
    try:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=5)
    except (ProcessLookupError, subprocess.TimeoutExpired):
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def _read(path: Path) -> str:
    try:
        return path.read_text(errors="replace")
    except FileNotFoundError:
        return ""


def _tail(run_dir: Path) -> str:
    parts = []
    for name in (LOG_NAME, STDOUT_NAME, STDERR_NAME):
        lines = _read(run_dir / name).splitlines()[-TAIL_LINES:]
        if lines:
            parts.append(f"--- {name}\n" + "\n".join(lines))
    return "\n".join(parts)


def _classify(result: EngineResult, ended_by: str | None, config: EngineConfig) -> None:
    """Raise SimulationError with a kind and the evidence when the run did not succeed."""
    s = result.summary
    run_dir = result.run_dir

    def fail(kind: str, reason: str):
        raise SimulationError(
            kind, reason, run_dir=run_dir, returncode=result.returncode, log_tail=_tail(run_dir)
        )

    if ended_by == "timeout":
        fail("timeout", f"no result after engine.timeout_s={config.timeout_s:g} s")
    if ended_by == "interrupted":
        fail("interrupted", "stopped on request")
    errors = s.errors or _stream_errors(run_dir)
    if errors:
        first = errors[0]
        if "Lost atoms" in first:
            fail("lost_atoms", first)
        fail("engine_error", first)
    unstable = s.marker_text("DEMCAL_UNSTABLE")
    if unstable:
        fail("unstable", f"speed blow-up: {unstable[0]}")
    for name in s.columns[1:]:
        if any(not math.isfinite(v) for v in s.column(name)):
            fail("unstable", f"non-finite {name} in the thermo output")
    if s.underfilled:
        fail(
            "underfilled",
            f"Less insertions than requested: only {s.inserted} particles were inserted; "
            "the insertion region is too small for the requested count",
        )
    atoms = s.column("Atoms")
    if atoms and atoms[-1] < max(atoms) and not s.has("DEMCAL_DELETE"):
        fail("lost_atoms", f"atom count fell from {int(max(atoms))} to {int(atoms[-1])}")
    if result.returncode != 0:
        reason = f"exit status {result.returncode}"
        if result.returncode < 0:
            reason += f" (signal {signal.Signals(-result.returncode).name})"
        fail("nonzero_exit", reason)
    if not s.has("DEMCAL_DONE"):
        fail("engine_error", "the deck ended before its final dump (no DEMCAL_DONE marker)")


def _stream_errors(run_dir: Path) -> list[str]:
    """ERROR lines (or MPI aborts) that reached only stdout/stderr, not the log."""
    found = []
    for name in (STDOUT_NAME, STDERR_NAME):
        for line in _read(run_dir / name).splitlines():
            if line.startswith("ERROR") or "ORTE_ERROR_LOG" in line or "MPI_ABORT" in line:
                found.append(line.strip())
    return found


def engine_version(executable: str = "liggghts") -> str:
    """The engine's version (``LIGGGHTS-PUBLIC 3.8.0``), part of every run id.

    Read from the banner the engine prints first (``LIGGGHTS (Version ...``), falling
    back to the Debian package version; ``unknown`` when the engine is not installed.
    Asked once per process and executable.
    """
    path = shutil.which(executable)
    return _version_of(path) if path else "unknown"


@cache
def _version_of(path: str) -> str:
    try:
        with tempfile.TemporaryDirectory(prefix="demcal-version-") as scratch:
            probe = subprocess.run(
                [path, "-in", os.devnull, "-log", "none", "-echo", "none"],
                capture_output=True,
                text=True,
                timeout=60,
                stdin=subprocess.DEVNULL,
                cwd=scratch,
            )
        for line in probe.stdout.splitlines():
            if (m := _BANNER.match(line.strip())) is not None:
                return m.group(1).strip()
    except (OSError, subprocess.TimeoutExpired) as exc:
        log.warning("cannot ask %s for its version: %s", path, exc)
    dpkg = shutil.which("dpkg-query")
    if dpkg:
        probe = subprocess.run(
            [dpkg, "-W", "-f", "${Version}", "liggghts"], capture_output=True, text=True
        )
        if probe.returncode == 0 and probe.stdout.strip():
            return f"liggghts {probe.stdout.strip()}"
    log.warning("the version of %s is unknown; run ids will say 'unknown'", path)
    return "unknown"
