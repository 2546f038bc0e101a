"""A stand-in for LIGGGHTS: a shell script that answers the version probe like the real
engine and then does what its ``mode`` file says, so tests can fault every step of a run
without the engine's cost. The mode can change between sweeps while the executable (and
so every run id) stays the same.

Modes: ``complete`` (log with DEMCAL_DONE and a final frame), ``error`` (an ERROR line),
``hang`` (ignores SIGTERM), ``sleep`` (``exec sleep``), ``segv``, ``nodump``, ``truncated``
(half a dump), ``nan`` (nan in the thermo table), ``complete-then-sleep:N`` (the first N
runs complete, the later ones sleep). Each run appends its folder name to ``calls``.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

from tests.conftest import REPO

DUMP = REPO / "tests" / "data" / "heap_363.dump"
BANNER = "LIGGGHTS (Version FAKE 1.0, compiled 2024-01-01)"

SCRIPT = r"""#!/bin/sh
here=$(dirname "$0")
if [ "$2" = /dev/null ]; then echo "BANNER"; exit 0; fi
mode=$(cat "$here/mode" 2>/dev/null || echo complete)
basename "$PWD" >> "$here/calls"
L=log.liggghts
good_log() {
  echo "BANNER" > $L
  echo "INFO: Particle insertion fill: inserted 363 particle templates at step 1" >> $L
  echo "Step Atoms KinEng rotational_ke vrms vmax simtime" >> $L
  echo "1 363 0 0 0 0 6e-05" >> $L
  echo "5000 363 $1 3.1e-07 0.004 0.02 0.3" >> $L
  echo "Loop time of 0.0123 on 1 procs for 5000 steps with 363 atoms" >> $L
}
done_marker() { echo "DEMCAL_DONE atoms=363 time=0.3" >> $L; }
case "$mode" in
  complete-then-sleep:*)
    if [ "$(wc -l < "$here/calls")" -gt "${mode#*:}" ]; then exec sleep 300; fi
    mode=complete ;;
esac
case "$mode" in
  complete) good_log 1.2e-06; cp "DUMP" final.dump; done_marker ;;
  nan) good_log nan; cp "DUMP" final.dump; done_marker ;;
  nodump) good_log 1.2e-06; done_marker ;;
  truncated) good_log 1.2e-06; head -c 900 "DUMP" > final.dump; done_marker ;;
  error) good_log 1.2e-06; echo "ERROR: Unknown command: fix nonsense (input.cpp:245)" >> $L
    exit 1 ;;
  segv) good_log 1.2e-06; kill -SEGV $$ ;;
  hang) trap '' TERM; exec sleep 300 ;;
  sleep) exec sleep 300 ;;
esac
exit 0
"""


def fake_engine(directory: Path, mode: str = "complete") -> Path:
    """Write the fake engine into ``directory`` (its own folder) and return its path."""
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / "liggghts-fake"
    path.write_text(SCRIPT.replace("BANNER", BANNER).replace("DUMP", str(DUMP)))
    path.chmod(0o755)
    set_mode(path, mode)
    return path


def set_mode(engine: Path, mode: str) -> None:
    (engine.parent / "mode").write_text(mode + "\n")


def calls(engine: Path) -> list[str]:
    """The run folders the fake engine ran in, in order."""
    path = engine.parent / "calls"
    return path.read_text().split() if path.exists() else []


def sleepers(engine: Path) -> list[int]:
    """Processes still running a deck the fake engine started (``sleep 300`` in a run
    folder under the engine's tmp directory), from /proc."""
    found = []
    root = str(engine.parent.parent)
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            argv = (entry / "cmdline").read_bytes().split(b"\0")
            cwd = os.readlink(entry / "cwd")
        except OSError:
            continue
        if argv[:2] == [b"sleep", b"300"] and cwd.startswith(root):
            found.append(int(entry.name))
    return found


def poll(condition, timeout_s: float, step_s: float = 0.05):
    """``condition()`` once it is truthy, polling up to ``timeout_s``; else its last value."""
    deadline = time.monotonic() + timeout_s
    while True:
        value = condition()
        if value or time.monotonic() > deadline:
            return value
        time.sleep(step_s)
