"""Progress bars on stderr (tqdm), kept off stdout so scripts can read the data.

Each bar is a context manager that yields the ``on_progress`` callback the API takes
and closes the bar however the command ends.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from orchestrator.sweep.launcher import Progress

OnProgress = Callable[["Progress"], None]


@contextmanager
def sweep_bar() -> Iterator[OnProgress]:
    """One bar over the runs of a sweep: done, failed, running, cached, ETA."""
    update, close = _sweep_bar()
    try:
        yield update
    finally:
        close()


@contextmanager
def rounds_bar() -> Iterator[OnProgress]:
    """A fresh sweep bar per round of a calibration or fidelity ladder (each round is a
    small sweep with its own ``Progress``)."""
    current: dict = {"progress": None}
    current["update"], current["close"] = _sweep_bar()

    def update(p: Progress) -> None:
        if current["progress"] is not p:
            current["close"]()
            current["update"], current["close"] = _sweep_bar()
            current["progress"] = p
        current["update"](p)

    try:
        yield update
    finally:
        current["close"]()


def _sweep_bar() -> tuple[OnProgress, Callable[[], None]]:
    """The bar is made on the first report, when the number of runs to do is known."""
    from tqdm import tqdm

    bar = None

    def update(p: Progress) -> None:
        nonlocal bar
        if bar is None:
            bar = tqdm(total=p.todo, desc="sweep", unit="run", file=sys.stderr, dynamic_ncols=True)
        bar.n = p.finished
        shown = f"done={p.done} failed={p.failed} running={p.running} cached={p.cached}"
        if p.interrupted:
            shown += f" interrupted={p.interrupted}"
        bar.set_postfix_str(shown, refresh=True)

    def close() -> None:
        if bar is not None:
            bar.close()

    return update, close
