"""The combination run: every knob's recommendation together, judged like a rung.

Its deviation from the most faithful rungs is its measured offset from the workflow as
given plus the as-given rung's deviation in each knob, so the knobs' interactions are
measured, not assumed away.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from orchestrator.fidelity.judge import Difference, SeedValues, within
from orchestrator.fidelity.recommend import LadderJudgement


@dataclass(frozen=True)
class CombinedDeviation:
    """One judged measure of the combination run: its offset from the workflow as given,
    the as-given rungs' own deviations (``knobs_added``), and their sum, the deviation
    from the most faithful rungs."""

    mean: float
    std: float
    offset_from_as_given: float
    offset_se: float
    knobs_added: float
    deviation: float
    deviation_se: float
    tolerance: float | None
    within: bool | None

    def to_json(self) -> dict[str, Any]:
        return {
            "mean": self.mean,
            "std": self.std,
            "offset_from_as_given": self.offset_from_as_given,
            "offset_se": self.offset_se,
            "knobs_added": self.knobs_added,
            "deviation": self.deviation,
            "deviation_se": self.deviation_se,
            "tolerance": self.tolerance,
            "within": self.within,
        }


@dataclass(frozen=True)
class CombinationRun:
    """What the ``combined`` rung measured against the workflow as given."""

    complete: int
    seeds: int
    measures: dict[str, CombinedDeviation]
    #: as-given cost over the combination's, in ``ranked_by``
    speedup: float
    ranked_by: str
    wall_time_s: float
    as_given_wall_time_s: float
    #: every knob recommends its most faithful rung: the combination is the most faithful scene
    most_faithful: bool
    acceptable: bool
    notes: list[str]

    def to_json(self) -> dict[str, Any]:
        return {
            "complete": self.complete,
            "seeds": self.seeds,
            "measures": {m: d.to_json() for m, d in self.measures.items()},
            "speedup": self.speedup,
            "ranked_by": self.ranked_by,
            "wall_time_s": self.wall_time_s,
            "as_given_wall_time_s": self.as_given_wall_time_s,
            "most_faithful": self.most_faithful,
            "acceptable": self.acceptable,
            "notes": list(self.notes),
        }


def measure_combination(
    combined: SeedValues,
    as_given: SeedValues,
    judgement: LadderJudgement,
    *,
    seeds: int,
    confidence: float,
) -> CombinationRun:
    """What the ``combined`` rung measured against the workflow as given: cost ratio, and
    per judged measure the deviation from the most faithful rungs, i.e. the combination's
    offset from the workflow as given plus, for every knob, the as-given rung's deviation
    from that knob's most faithful rung (pure). When every knob recommends its most
    faithful rung, the combination is the most faithful scene itself: its deviation is 0,
    and the sum says how far the knobs' effects add up."""
    faithful = all(k.recommended == k.reference for k in judgement.knobs.values())
    given = {}
    for s in judgement.summaries:
        if s.as_given:
            given.setdefault(s.knob, s)
    cost_key = (
        "particle_steps" if combined.particle_steps and as_given.particle_steps else "wall_time_s"
    )
    costs = [getattr(v, cost_key) for v in (combined, as_given)]
    cost_combined, cost_given = (float(np.mean(c)) if c else math.nan for c in costs)
    walls = [np.mean(v.wall_time_s) if v.wall_time_s else math.nan for v in (combined, as_given)]
    acceptable = combined.complete == seeds and seeds > 0
    measures, notes = {}, []
    for m, judge in judgement.judgements.items():
        offset = Difference.of(combined.measures.get(m, []), as_given.measures.get(m, []))
        deviation, variance = offset.deviation, offset.se**2
        for knob in judgement.knobs:
            if knob not in given:
                notes.append(
                    f"{knob}: no rung is the workflow as given; its deviation is not counted"
                )
                continue
            deviation += given[knob].measures[m].deviation
            variance += given[knob].measures[m].deviation_se ** 2
        total, total_se = (0.0, 0.0) if faithful else (deviation, math.sqrt(variance))
        tolerance = judge.tolerance_at(offset.reference_mean)
        verdict = within(total, total_se, tolerance, confidence)
        measures[m] = CombinedDeviation(
            mean=offset.mean,
            std=offset.std,
            offset_from_as_given=offset.deviation,
            offset_se=offset.se,
            knobs_added=deviation - offset.deviation,
            deviation=total,
            deviation_se=total_se,
            tolerance=tolerance,
            within=verdict,
        )
        acceptable &= verdict is not False
    return CombinationRun(
        complete=combined.complete,
        seeds=seeds,
        measures=measures,
        speedup=cost_given / cost_combined if cost_combined else math.nan,
        ranked_by=cost_key,
        wall_time_s=float(walls[0]),
        as_given_wall_time_s=float(walls[1]),
        most_faithful=faithful,
        acceptable=bool(acceptable),
        notes=sorted(set(notes)),
    )
