"""Judging each rung against its knob's most faithful rung.

Judged measures and their tolerances (the largest acceptable deviation from the most
faithful rung, in the measure's unit): ``fidelity_ladder.tolerance`` first (``null``:
report only), else the target's error, else for a boolean measure (``heap_formed``,
``flowed``) exact agreement of the share of seeds where it holds. When that judges no
float measure (no targets, no tolerances), every float measure is judged at
``relative_tolerance`` (default 5 %) of the most faithful rung's mean. Counts and the
generic ``max_overlap_ratio`` are reported, never judged (an overlap above 5 % of the
radius makes a rung ineligible instead).

A rung is within a tolerance only when the seeds resolve it: the deviation plus
``confidence`` standard errors must fit. The calibration's bands (calibrate/analysis.py)
do the opposite on purpose, widening by what is unknown so as not to exclude a point;
here what is unknown must not make a cheaper rung look good, so the two do not share a
test.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from orchestrator.experiments.base import GENERIC_MEASURES
from orchestrator.fidelity.ladder import Rung
from orchestrator.measures.overlap import OVERLAP_WARNING_RATIO
from orchestrator.workflow.configs import FidelityLadderConfig

#: The costs a rung's runs are timed by, in the order of fidelity.csv.
COSTS = ("wall_time_s", "loop_time_s", "particle_steps")


@dataclass(frozen=True)
class SeedValues:
    """What a rung's runs gave, seed by seed: the complete runs' costs and measures, and
    how many runs failed in which way."""

    complete: int
    failures: dict[str, int]
    wall_time_s: list[float]
    loop_time_s: list[float]
    particle_steps: list[float]
    measures: dict[str, list]

    @classmethod
    def of(cls, rows: Sequence[Mapping[str, Any]], measures: Mapping[str, str]) -> SeedValues:
        """From the rung's ledger rows; only numbers and booleans count as measures."""
        complete = [r for r in rows if r["status"] == "complete"]
        failures: dict[str, int] = {}
        for r in rows:
            if r["status"] != "complete":
                kind = r.get("failure_kind") or r["status"]
                failures[kind] = failures.get(kind, 0) + 1
        per_measure: dict[str, list] = {m: [] for m in measures}
        for r in complete:
            for m in measures:
                v = r["measures"].get(m)
                if isinstance(v, bool | int | float):
                    per_measure[m].append(v)
        return cls(
            complete=len(complete),
            failures=failures,
            wall_time_s=[r["wall_time_s"] for r in complete if r.get("wall_time_s") is not None],
            loop_time_s=[r["loop_time_s"] for r in complete if r.get("loop_time_s") is not None],
            particle_steps=[r["particle_steps"] for r in complete if "particle_steps" in r],
            measures=per_measure,
        )

    @property
    def failure_text(self) -> str:
        return ", ".join(f"{kind} x{n}" for kind, n in sorted(self.failures.items()))


@dataclass(frozen=True)
class Spread:
    """Mean and seed spread (sample standard deviation) of a rung's values."""

    mean: float
    std: float

    @classmethod
    def of(cls, values: Sequence[float]) -> Spread:
        array = np.asarray(values, dtype=float)
        return cls(
            float(array.mean()) if len(array) else math.nan,
            float(array.std(ddof=1)) if len(array) > 1 else math.nan,
        )


@dataclass(frozen=True)
class Judgement:
    """How one measure is judged: an absolute tolerance, or ``relative`` times the most
    faithful rung's mean; ``source`` says where the tolerance came from."""

    tolerance: float | None
    relative: float | None
    source: str

    def tolerance_at(self, reference_mean: float) -> float | None:
        if self.tolerance is not None:
            return float(self.tolerance)
        return self.relative * abs(reference_mean) if math.isfinite(reference_mean) else None

    def to_json(self) -> dict[str, Any]:
        return {"tolerance": self.tolerance, "relative": self.relative, "source": self.source}


def measure_kinds(measures: Mapping[str, str], values: Mapping[str, SeedValues]) -> dict[str, str]:
    """``bool``, ``count`` (integers: scene sizes) or ``float`` for every measure seen."""
    kinds = {}
    for m, unit in measures.items():
        seen = [v for rung in values.values() for v in rung.measures[m]]
        if not seen:
            continue
        if unit == "bool" or all(isinstance(v, bool) for v in seen):
            kinds[m] = "bool"
        elif all(isinstance(v, int) for v in seen):
            kinds[m] = "count"
        else:
            kinds[m] = "float"
    return kinds


def judged_measures(
    kinds: Mapping[str, str], targets: Mapping[str, float], ladder: FidelityLadderConfig
) -> dict[str, Judgement]:
    """The measures that decide a recommendation, each with its tolerance (module
    docstring)."""
    judged: dict[str, Judgement] = {}
    for m, kind in kinds.items():
        if m in ladder.tolerance:
            if ladder.tolerance[m] is not None:
                judged[m] = Judgement(ladder.tolerance[m], None, "ladder")
        elif m in targets:
            judged[m] = Judgement(targets[m], None, "target error")
        elif kind == "bool":
            judged[m] = Judgement(0.0, None, "must agree")
    if not any(kinds.get(m) == "float" for m in judged):
        for m, kind in kinds.items():
            if kind == "float" and m not in ladder.tolerance and m not in GENERIC_MEASURES:
                judged[m] = Judgement(None, ladder.relative_tolerance, "relative")
    return judged


@dataclass(frozen=True)
class Difference:
    """One measure's seeds against the reference's: both means, the seed spread, and the
    deviation of the means with its standard error (0 when the seeds are the same runs)."""

    mean: float
    std: float
    reference_mean: float
    deviation: float
    se: float

    @classmethod
    def of(cls, mine: Sequence[float], reference: Sequence[float]) -> Difference:
        a = np.asarray(mine, dtype=float)
        b = np.asarray(reference, dtype=float)
        mean = float(a.mean()) if len(a) else math.nan
        ref_mean = float(b.mean()) if len(b) else math.nan
        var_a = a.var(ddof=1) / len(a) if len(a) > 1 else math.nan
        var_b = b.var(ddof=1) / len(b) if len(b) > 1 else math.nan
        same = len(a) == len(b) and np.array_equal(a, b)
        return cls(
            mean=mean,
            std=float(a.std(ddof=1)) if len(a) > 1 else math.nan,
            reference_mean=ref_mean,
            deviation=0.0 if same else mean - ref_mean,
            se=0.0 if same else float(math.sqrt(var_a + var_b)),
        )


def within(deviation: float, se: float, tolerance: float | None, confidence: float) -> bool | None:
    """|deviation| + confidence x its standard error <= tolerance (None: not judged).

    A deviation whose standard error exceeds the tolerance is not resolved by the seeds:
    it may be within by chance, so it is not."""
    if tolerance is None or not math.isfinite(deviation):
        return None
    if math.isfinite(se) and se > tolerance:
        return False
    margin = 0.0
    if confidence > 0:
        if not math.isfinite(se):
            return False  # one seed: no standard error to be confident with
        margin = confidence * se
    return bool(abs(deviation) + margin <= tolerance)


@dataclass(frozen=True)
class MeasureDeviation:
    """One measure of one rung against its knob's most faithful rung: mean and seed
    spread, deviation with standard error, the tolerance (None: not judged) and whether
    the deviation is within it."""

    measure: str
    mean: float
    std: float
    deviation: float
    deviation_se: float
    tolerance: float | None
    within: bool | None

    @classmethod
    def judge(
        cls,
        measure: str,
        difference: Difference,
        judgement: Judgement | None,
        confidence: float,
    ) -> MeasureDeviation:
        tolerance = judgement.tolerance_at(difference.reference_mean) if judgement else None
        return cls(
            measure,
            difference.mean,
            difference.std,
            difference.deviation,
            difference.se,
            tolerance,
            within(difference.deviation, difference.se, tolerance, confidence),
        )

    @property
    def unresolved(self) -> bool:
        """The seed noise of the deviation exceeds the tolerance: more seeds are needed."""
        return self.tolerance is not None and self.deviation_se > self.tolerance

    @property
    def near_tolerance(self) -> bool:
        """Within two standard errors of the tolerance: more seeds could decide it."""
        return (
            self.tolerance is not None
            and abs(self.deviation) - 2 * self.deviation_se <= self.tolerance
        )

    def shown(self) -> str:
        return f"{self.measure} {self.deviation:+.3g} +- {self.deviation_se:.2g}"

    def columns(self) -> dict[str, Any]:
        m = self.measure
        return {
            f"{m}_mean": self.mean,
            f"{m}_std": self.std,
            f"{m}_deviation": self.deviation,
            f"{m}_deviation_se": self.deviation_se,
            f"{m}_tolerance": self.tolerance,
            f"{m}_within": self.within,
        }


@dataclass
class RungSummary:
    """One rung of a knob as fidelity.csv shows it: its costs, every measure against the
    knob's most faithful rung, and whether it may be recommended (``acceptable``: all
    seeds complete, every judged measure within, no overlap too large)."""

    knob: str
    rung: str
    value: float | None
    reference: bool
    as_given: bool
    overrides: dict[str, Any]
    seeds: int
    complete: int
    failures: str
    wall_time_s: Spread
    loop_time_s: Spread
    particle_steps: Spread
    measures: dict[str, MeasureDeviation]
    overlap_too_large: bool
    acceptable: bool
    #: Engine work at the knob's mean throughput (``add_runtime``).
    runtime_s: float = math.nan
    #: judged measure -> no other rung of the knob is both faster and closer
    pareto: dict[str, bool] = field(default_factory=dict)
    recommended: bool = False

    def cost(self, name: str) -> float:
        """The mean of one of ``COSTS``."""
        return getattr(self, name).mean

    def row(self) -> dict[str, Any]:
        """The fidelity.csv row."""
        row: dict[str, Any] = {
            "knob": self.knob,
            "rung": self.rung,
            "value": self.value,
            "reference": self.reference,
            "as_given": self.as_given,
            "overrides": json.dumps(self.overrides),
            "seeds": self.seeds,
            "complete": self.complete,
            "failures": self.failures,
        }
        for name in COSTS:
            spread = getattr(self, name)
            row |= {f"{name}_mean": spread.mean, f"{name}_std": spread.std}
        for deviation in self.measures.values():
            row |= deviation.columns()
        row |= {
            "overlap_too_large": self.overlap_too_large,
            "acceptable": self.acceptable,
            "runtime_s": self.runtime_s,
        }
        row |= {f"{m}_pareto": front for m, front in self.pareto.items()}
        row["recommended"] = self.recommended
        return row


def summarise_rung(
    knob: str,
    rung: Rung,
    values: SeedValues,
    reference: SeedValues,
    *,
    is_reference: bool,
    as_given: bool,
    kinds: Mapping[str, str],
    judged: Mapping[str, Judgement],
    seeds: int,
    confidence: float,
) -> RungSummary:
    """One rung against the knob's most faithful rung's values."""
    measures = {
        m: MeasureDeviation.judge(
            m,
            Difference.of(values.measures[m], reference.measures[m]),
            judged.get(m),
            confidence,
        )
        for m in kinds
    }
    all_within = all(measures[m].within is True for m in judged)
    overlaps = values.measures.get("max_overlap_ratio", [])
    overlap_too_large = bool(overlaps) and max(overlaps) > OVERLAP_WARNING_RATIO
    return RungSummary(
        knob=knob,
        rung=rung.name,
        value=rung.value,
        reference=is_reference,
        as_given=as_given,
        overrides=rung.overrides,
        seeds=seeds,
        complete=values.complete,
        failures=values.failure_text,
        wall_time_s=Spread.of(values.wall_time_s),
        loop_time_s=Spread.of(values.loop_time_s),
        particle_steps=Spread.of(values.particle_steps),
        measures=measures,
        overlap_too_large=overlap_too_large,
        acceptable=values.complete == seeds and seeds > 0 and all_within and not overlap_too_large,
    )


def add_runtime(summaries: Sequence[RungSummary]) -> None:
    """``runtime_s``: each rung's engine work at the knob's mean throughput (total wall
    time over total particle-steps), so that rungs compare at equal machine load; the
    measured wall time where particle-steps are unknown."""
    known = [s for s in summaries if s.complete and math.isfinite(s.particle_steps.mean)]
    if known and all(math.isfinite(s.wall_time_s.mean) for s in known):
        seconds_per_step = sum(s.wall_time_s.mean for s in known) / sum(
            s.particle_steps.mean for s in known
        )
        for s in summaries:
            s.runtime_s = s.particle_steps.mean * seconds_per_step
    else:
        for s in summaries:
            s.runtime_s = s.wall_time_s.mean


def mark_pareto(summaries: Sequence[RungSummary], judged: Mapping[str, Judgement]) -> None:
    """``pareto``: per judged measure, no other rung of the knob is both faster and closer."""
    for m in judged:
        points = [
            (s.runtime_s, abs(s.measures[m].deviation))
            if s.complete and math.isfinite(s.measures[m].deviation)
            else None
            for s in summaries
        ]
        for s, p in zip(summaries, points, strict=True):
            s.pareto[m] = p is not None and not any(
                q is not None and q[0] <= p[0] and q[1] <= p[1] and q != p for q in points
            )
