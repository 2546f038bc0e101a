"""The recommendation: per knob the cheapest acceptable rung, then all knobs together.

Per knob, the recommended rung is the acceptable one (judge.py) of least engine work;
equally cheap rungs go to the most faithful, then to the workflow as given. The knobs'
recommendations together are estimated here (deviations added, cost ratios multiplied);
combination.py judges them once run.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import pandas as pd
import yaml

from orchestrator.fidelity.judge import (
    Judgement,
    RungSummary,
    SeedValues,
    add_runtime,
    judged_measures,
    mark_pareto,
    measure_kinds,
    summarise_rung,
)
from orchestrator.fidelity.ladder import Rung, reference_rung
from orchestrator.workflow.configs import FidelityLadderConfig
from orchestrator.workflow.schema import Workflow

#: Rungs whose cost differs by less than this fraction count as equally cheap.
COST_TIE = 0.01


@dataclass(frozen=True)
class KnobRecommendation:
    """One knob's most faithful rung and the rung recommended instead, with what it saves
    (None throughout, and ``reason``, when the most faithful rung is itself not usable)."""

    reference: str
    reference_wall_time_s: float
    reference_runtime_s: float
    recommended: str | None = None
    recommended_wall_time_s: float | None = None
    speedup: float | None = None
    reason: str = ""
    notes: list[str] = field(default_factory=list)
    recommended_runtime_s: float | None = None
    wall_time_ratio: float | None = None
    work_ratio: float | None = None
    #: The cost the rungs were ranked by: ``particle_steps``, else ``wall_time_s``.
    ranked_by: str | None = None
    recommended_overrides: dict[str, Any] | None = None
    as_given_wall_time_s: float | None = None
    #: The as-given rung's cost over the recommended rung's, in ``ranked_by``.
    as_given_cost_ratio: float | None = None
    #: judged measure -> the recommended rung's deviation
    deviations: dict[str, float] | None = None

    def to_json(self) -> dict[str, Any]:
        out = {
            "reference": self.reference,
            "reference_wall_time_s": self.reference_wall_time_s,
            "reference_runtime_s": self.reference_runtime_s,
            "recommended": self.recommended,
            "recommended_wall_time_s": self.recommended_wall_time_s,
            "speedup": self.speedup,
            "reason": self.reason,
            "notes": list(self.notes),
        }
        if self.recommended is not None:
            out |= {
                "recommended_runtime_s": self.recommended_runtime_s,
                "wall_time_ratio": self.wall_time_ratio,
                "work_ratio": self.work_ratio,
                "ranked_by": self.ranked_by,
                "recommended_overrides": self.recommended_overrides,
                "as_given_wall_time_s": self.as_given_wall_time_s,
                "as_given_cost_ratio": self.as_given_cost_ratio,
                "deviations": self.deviations,
            }
        return out


def cheapest(summaries: Sequence[RungSummary]) -> tuple[RungSummary, str]:
    """The acceptable rung of least engine work (particle-steps: the same whatever the
    machine's load; wall time when unknown). Equally cheap rungs go to the most faithful,
    then to the workflow as given, then to the least wall time. Returns the rung and the
    cost it was ranked by (one of ``judge.COSTS``)."""
    eligible = [s for s in summaries if s.acceptable]
    known = all(math.isfinite(s.particle_steps.mean) for s in eligible)
    cost = "particle_steps" if eligible and known else "wall_time_s"
    least = min(s.cost(cost) for s in eligible)
    tied = [s for s in eligible if s.cost(cost) <= least * (1 + COST_TIE)]
    best = min(tied, key=lambda s: (not s.reference, not s.as_given, s.wall_time_s.mean))
    return best, cost


def recommend(
    summaries: Sequence[RungSummary], reference: str, judged: Mapping[str, Judgement]
) -> KnobRecommendation:
    """The knob's recommendation, with notes on the rungs that were not eligible or not
    resolved by the seeds."""
    ref = next(s for s in summaries if s.rung == reference)
    if not ref.acceptable:
        return KnobRecommendation(
            reference,
            ref.wall_time_s.mean,
            ref.runtime_s,
            reason=(
                f"the most faithful rung {reference} is itself not usable "
                f"({ref.complete}/{ref.seeds} complete"
                + (f"; {ref.failures}" if ref.failures else "")
                + ("; overlap_too_large" if ref.overlap_too_large else "")
                + ")"
            ),
        )
    best, cost = cheapest(summaries)
    return KnobRecommendation(
        reference,
        ref.wall_time_s.mean,
        ref.runtime_s,
        recommended=best.rung,
        recommended_wall_time_s=best.wall_time_s.mean,
        speedup=ref.runtime_s / best.runtime_s,
        notes=_rung_notes(summaries, judged),
        recommended_runtime_s=best.runtime_s,
        wall_time_ratio=ref.wall_time_s.mean / best.wall_time_s.mean,
        work_ratio=ref.cost(cost) / best.cost(cost),
        ranked_by=cost,
        recommended_overrides=json.loads(json.dumps(best.overrides)),
        as_given_wall_time_s=next((s.wall_time_s.mean for s in summaries if s.as_given), None),
        as_given_cost_ratio=next(
            (s.cost(cost) / best.cost(cost) for s in summaries if s.as_given), None
        ),
        deviations={m: best.measures[m].deviation for m in judged},
    )


def _rung_notes(summaries: Sequence[RungSummary], judged: Mapping[str, Judgement]) -> list[str]:
    """Why rungs were not eligible, and which rejections more seeds could overturn."""
    notes = []
    for s in summaries:
        if s.complete < s.seeds:
            notes.append(f"{s.rung}: {s.complete}/{s.seeds} complete ({s.failures})")
        elif s.overlap_too_large:
            notes.append(f"{s.rung}: overlap_too_large, not eligible")
        elif not s.acceptable:
            deviations = [s.measures[m] for m in judged]
            noisy = [d.shown() for d in deviations if d.unresolved and d.near_tolerance]
            if noisy:
                notes.append(
                    f"{s.rung}: not resolved, the seed noise of its deviation exceeds the "
                    f"tolerance ({'; '.join(noisy)}); more seeds are needed to tell it from "
                    "the most faithful rung"
                )
                continue
            close = [d.shown() for d in deviations if d.within is False and d.near_tolerance]
            if close:
                notes.append(
                    f"{s.rung}: rejected, but within two standard errors of the tolerance "
                    f"({'; '.join(close)}): more seeds would tell"
                )
    return notes


@dataclass
class Combination:
    """Every knob's recommendation together: the overrides, and what they are estimated
    to save and deviate (knobs taken as independent)."""

    overrides: dict[str, Any]
    estimated_speedup: float | None
    estimated_deviation: dict[str, float]
    notes: list[str]

    def to_json(self) -> dict[str, Any]:
        return {
            "overrides": dict(self.overrides),
            "estimated_speedup": self.estimated_speedup,
            "estimated_deviation": dict(self.estimated_deviation),
            "notes": list(self.notes),
        }


@dataclass
class LadderJudgement:
    """Everything judged from a ladder's runs: per measure how it is judged, per rung its
    summary, per knob its recommendation, and the combination."""

    judgements: dict[str, Judgement]
    #: measure -> bool, count or float
    kinds: dict[str, str]
    summaries: list[RungSummary]
    knobs: dict[str, KnobRecommendation]
    combination: Combination

    @property
    def table(self) -> pd.DataFrame:
        """fidelity.csv: one row per rung."""
        return pd.DataFrame.from_records([s.row() for s in self.summaries])


def judge_ladder(
    rungs: Sequence[Rung],
    values: Mapping[str, SeedValues],
    workflows: Mapping[str, Workflow] | None,
    *,
    measures: Mapping[str, str],
    targets: Mapping[str, float],
    ladder: FidelityLadderConfig,
    seeds: int,
    as_given: set[str] = frozenset(),
    experiment_index: int = 0,
) -> LadderJudgement:
    """Summaries and recommendations of every knob (pure). Without ``workflows``, a
    knob's most faithful rung is the flagged one, else its last."""
    kinds = measure_kinds(measures, values)
    judged = judged_measures(kinds, targets, ladder)
    groups: dict[str, list[Rung]] = {}
    for rung in rungs:
        groups.setdefault(rung.knob, []).append(rung)
    summaries: list[RungSummary] = []
    knobs: dict[str, KnobRecommendation] = {}
    for knob, group in groups.items():
        reference = (
            reference_rung(group, workflows)
            if workflows is not None
            else next((r for r in group if r.reference), group[-1])
        )
        knob_summaries = [
            summarise_rung(
                knob,
                rung,
                values[rung.name],
                values[reference.name],
                is_reference=rung is reference,
                as_given=rung.name in as_given,
                kinds=kinds,
                judged=judged,
                seeds=seeds,
                confidence=ladder.confidence,
            )
            for rung in group
        ]
        add_runtime(knob_summaries)
        mark_pareto(knob_summaries, judged)
        knobs[knob] = recommend(knob_summaries, reference.name, judged)
        for s in knob_summaries:
            s.recommended = s.rung == knobs[knob].recommended
        summaries += knob_summaries
    combination = combine(rungs, knobs, summaries, judged, experiment_index)
    return LadderJudgement(judged, kinds, summaries, knobs, combination)


def combine(
    rungs: Sequence[Rung],
    knobs: Mapping[str, KnobRecommendation],
    summaries: Sequence[RungSummary],
    judged: Mapping[str, Judgement],
    experiment_index: int,
) -> Combination:
    """The recommended rungs of all knobs together, with an estimate of what the
    combination deviates (the knobs' deviations added) and saves (the product of each
    knob's cost ratio, as-given over recommended, in the ranked cost); it is not run."""
    by_name = {r.name: r for r in rungs}
    overrides: dict[str, Any] = {}
    notes = []
    for knob, k in knobs.items():
        if k.recommended is None:
            notes.append(f"{knob}: no recommendation, left as the workflow gives it")
            continue
        for item in by_name[k.recommended].items(experiment_index):
            path, _, raw = item.partition("=")
            value = yaml.safe_load(raw)
            if path in overrides and overrides[path] != value:
                notes.append(f"{path}: knobs disagree ({overrides[path]} vs {value}); {knob} wins")
            overrides[path] = value
    speedup = 1.0
    for k in knobs.values():
        if k.recommended is None or not k.as_given_cost_ratio:
            speedup = None
            break
        speedup *= k.as_given_cost_ratio
    deviation = {}
    for m in judged:
        parts = [
            s.measures[m].deviation
            for s in summaries
            if s.recommended and math.isfinite(s.measures[m].deviation)
        ]
        deviation[m] = float(sum(parts)) if parts else math.nan
    return Combination(overrides, speedup, deviation, notes)
