"""A target from lab replicates: value = the mean, error = the Student-t half-width.

A lab repeats a test a few times (five lifting-cylinder angles); the band a calibration
must hit is the confidence interval of their mean,
``t_{(1+c)/2, n-1} * s / sqrt(n)`` with ``s`` the sample standard deviation, or the
instrument's own error (``error_floor``) when that is larger: a tight set of replicates
does not make a protractor read finer than its scale.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import stats

DEFAULT_CONFIDENCE = 0.95


@dataclass(frozen=True)
class Band:
    """The statistics of a set of replicates, as the report shows them."""

    n: int
    mean: float
    std: float  # sample standard deviation (ddof=1)
    t: float
    half_width: float  # t * std / sqrt(n)
    confidence: float
    error_floor: float | None

    @property
    def error(self) -> float:
        """The target's error: the half-width, or the floor when that is larger."""
        return max(self.half_width, self.error_floor or 0.0)

    @property
    def floored(self) -> bool:
        return self.error_floor is not None and self.error_floor > self.half_width


def band(
    replicates, confidence: float = DEFAULT_CONFIDENCE, error_floor: float | None = None
) -> Band:
    """The mean and Student-t half-width of ``replicates`` (at least 2, all finite)."""
    values = np.asarray(list(replicates), dtype=float)
    if values.size < 2:
        raise ValueError(
            f"replicates: a confidence band needs at least 2 replicates, got {values.size}"
        )
    if not np.all(np.isfinite(values)):
        raise ValueError(f"replicates: every replicate must be finite, got {values.tolist()}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence: a probability strictly between 0 and 1, got {confidence}")
    n = int(values.size)
    std = float(np.std(values, ddof=1))
    t = float(stats.t.ppf((1.0 + confidence) / 2.0, n - 1))
    half = t * std / math.sqrt(n)
    return Band(n, float(values.mean()), std, t, half, confidence, error_floor)


def read_replicates_csv(path: str | Path) -> list[float]:
    """One column of numbers; a first row that is not a number is a header and skipped."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ValueError(f"replicates_csv {str(path)!r}: cannot read it ({exc.strerror})") from None
    rows = [row for row in csv.reader(text.splitlines()) if any(c.strip() for c in row)]
    values: list[float] = []
    for k, row in enumerate(rows):
        cells = [c.strip() for c in row if c.strip()]
        if len(cells) != 1:
            raise ValueError(
                f"replicates_csv {str(path)!r}: line {k + 1} has {len(cells)} cells, "
                f"expected one column of numbers: {row!r}"
            )
        try:
            values.append(float(cells[0]))
        except ValueError:
            if k == 0:
                continue  # a header
            raise ValueError(
                f"replicates_csv {str(path)!r}: line {k + 1} is not a number: {cells[0]!r}"
            ) from None
    return values
