"""Full-factorial calibration (chapter §1.7.2, Roessler et al. 2019): run the whole grid,
fit a surface per measure, and judge it with the same analysis as GSMC (``analysis``:
the in-band probability, the region where it is likely, the answer and verdict)."""

from __future__ import annotations

from collections.abc import Mapping

from orchestrator.calibrate.base import Calibrator, Result
from orchestrator.sweep.design import full_factorial


class Factorial(Calibrator):
    """The calibrator that asks once: every combination of ``levels`` per parameter."""

    method = "factorial"

    def __init__(self, space, targets, *, levels: int | Mapping[str, int] = 8, **options):
        super().__init__(space, targets, **options)
        per_parameter = (
            dict.fromkeys(self.space.names, levels) if isinstance(levels, int) else dict(levels)
        )
        bounds = {
            n: (float(lo), float(hi))
            for n, lo, hi in zip(self.space.names, self.space.low, self.space.high, strict=True)
        }
        self.grid = full_factorial(per_parameter, bounds)
        self._asked = False

    def ask(self, n: int | None = None) -> list[dict[str, float]]:
        """The whole grid the first time, nothing after (``n`` is ignored: one batch)."""
        if self._asked:
            return []
        self._asked = True
        return [dict(p) for p in self.grid]

    @property
    def done(self) -> bool:
        return self._asked and self.runs >= len(self.grid)

    def result(self) -> Result:
        analysis = self.analyse()
        return Result(
            method=self.method,
            analysis=analysis,
            runs=self.runs,
            failed=self.failures,
            stop_reason="grid complete" if self.done else "grid incomplete",
            extra={"grid_points": len(self.grid), **self.result_extra()},
        )
