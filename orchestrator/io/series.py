"""Reader for time series a deck writes with ``fix print`` or ``fix ave/time``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from orchestrator.errors import ReadError


def read_series(path: str | Path, columns: list[str] | None = None) -> dict[str, np.ndarray]:
    """Columns of a whitespace table as arrays.

    Column names come from ``columns`` or from the last ``#`` comment line before the
    data (``fix print ... title "# time mass"`` or ``fix ave/time``'s ``# TimeStep v_a``).
    """
    path = Path(path)
    try:
        lines = path.read_text().splitlines()
    except FileNotFoundError:
        raise ReadError(f"time-series file {path} does not exist", path) from None
    header: list[str] | None = None
    rows: list[list[float]] = []
    for number, line in enumerate(lines, start=1):
        text = line.strip()
        if not text:
            continue
        if text.startswith("#"):
            if not rows:
                header = text.lstrip("#").split()
            continue
        try:
            rows.append([float(v) for v in text.split()])
        except ValueError:
            raise ReadError(f"{path}:{number}: not a row of numbers: {text!r}", path) from None
    names = columns or header
    if not rows:
        raise ReadError(f"time-series file {path} has no data rows", path)
    if names is None:
        raise ReadError(f"{path}: no column names (no '#' header and none given)", path)
    width = len(names)
    if any(len(r) != width for r in rows[:-1]):
        raise ReadError(f"{path}: rows do not all have {width} values ({', '.join(names)})", path)
    if len(rows[-1]) != width:
        rows = rows[:-1]  # a run cut short may leave a partial last line
        if not rows:
            raise ReadError(f"{path}: truncated: no complete row", path)
    data = np.asarray(rows, dtype=float)
    return {name: data[:, k] for k, name in enumerate(names)}
