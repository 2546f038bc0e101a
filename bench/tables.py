"""Plain-text tables the benchmarks print (standard library only: both Python
environments, demcal's and the peers', may import it)."""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path


def aligned(heads: Sequence[str], body: Sequence[Sequence[str]]) -> str:
    """Columns padded to their widest cell, a rule under the header."""
    widths = [max(len(h), *(len(b[i]) for b in body)) for i, h in enumerate(heads)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(heads, widths, strict=True))]
    lines.append("-" * len(lines[0]))
    for b in body:
        lines.append("  ".join(c.ljust(w) for c, w in zip(b, widths, strict=True)).rstrip())
    return "\n".join(lines)


def markdown(heads: Sequence[str], body: Sequence[Sequence[str]]) -> str:
    """A GitHub-flavoured markdown table (the READMEs take these as they are)."""
    lines = ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    lines += ["| " + " | ".join(row) + " |" for row in body]
    return "\n".join(lines)


def write_csv(path: Path, heads: Sequence[str], rows: Sequence[Sequence[object]]) -> None:
    """A CSV file: floats to 4 significant digits, None as an empty cell."""
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(heads)
        for row in rows:
            writer.writerow(
                "" if v is None else (f"{v:.4g}" if isinstance(v, float) else v) for v in row
            )
