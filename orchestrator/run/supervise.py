"""Engines never outlive their launcher, and their time limit holds without it.

Two guards, both set up on the child's side so that they hold when the launching
process is gone (SIGKILL, OOM killer, a lost terminal):

* the engine runs under coreutils ``timeout --kill-after``: a supervisor that ends the
  engine (its whole process group) after ``timeout_s`` plus a margin, SIGKILL
  ``KILL_AFTER_S`` later if it ignores SIGTERM, whatever happens to the launcher;
* the supervisor gets a parent-death signal (Linux ``prctl(PR_SET_PDEATHSIG,
  SIGTERM)`` in the forked child before exec): when the launcher dies, the kernel sends
  it SIGTERM, which ``timeout`` passes on to the engine's group (and SIGKILL after
  ``KILL_AFTER_S``).

The parent-death signal fires when the *thread* that forked the child ends, not the
process. Engines are started by ``run_engine`` from the thread that then waits for them
(a sweep's pool thread, which lives as long as the pool, i.e. the sweep): that thread
cannot end while its engine runs, except with the whole process, which is the point.
"""

from __future__ import annotations

import ctypes
import logging
import os
import shutil
import signal
import sys
from collections.abc import Callable
from functools import cache

log = logging.getLogger(__name__)

#: SIGKILL this long after SIGTERM when the engine ignores it.
KILL_AFTER_S = 5.0
#: The supervisor's limit is the engine timeout plus this: the launcher, when alive,
#: ends a late engine first and says ``timeout``; the supervisor is the backstop.
MARGIN_S = 2.0
#: Exit statuses of a run the supervisor ended (SIGTERM worked: 124; SIGKILL: 137/-9).
SUPERVISOR_KILLED = (124, 137, -signal.SIGKILL)

PR_SET_PDEATHSIG = 1  # linux/prctl.h


def supervised(
    argv: list[str], timeout_s: float, kill_after_s: float = KILL_AFTER_S, margin_s=MARGIN_S
) -> list[str]:
    """``argv`` under ``timeout``, which holds the limit by itself (unchanged if the
    platform has no coreutils ``timeout``)."""
    supervisor = shutil.which("timeout")
    if supervisor is None:
        log.debug("no coreutils timeout: the engine's limit lives in the launcher only")
        return list(argv)
    return [
        supervisor,
        f"--kill-after={kill_after_s:.3f}s",
        f"{timeout_s + margin_s:.3f}s",
        *argv,
    ]


@cache
def _prctl():
    if not sys.platform.startswith("linux"):
        return None
    try:
        return ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None


def die_with_parent() -> Callable[[], None] | None:
    """A ``preexec_fn`` that makes the child get SIGTERM when this process's calling
    thread ends (None where the platform cannot). Everything it calls is resolved here,
    before the fork, so the child runs no import and takes no lock."""
    prctl = _prctl()
    if prctl is None:
        return None
    parent = os.getpid()
    term = int(signal.SIGTERM)
    getppid, kill, getpid = os.getppid, os.kill, os.getpid

    def preexec() -> None:
        prctl(PR_SET_PDEATHSIG, term, 0, 0, 0)
        if getppid() != parent:  # the parent died between fork and prctl
            kill(getpid(), term)

    return preexec


def set_parent_death_signal() -> None:
    """The same, for the calling process itself (a pool worker process)."""
    prctl = _prctl()
    if prctl is not None:
        prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
