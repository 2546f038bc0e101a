"""Judging each rung against its knob's most faithful rung, and recommending.

Judged measures and their tolerances (the largest acceptable deviation from the most
faithful rung, in the measure's unit): ``fidelity_ladder.tolerance`` first (``null``:
report only), else the target's error, else for a boolean measure (``heap_formed``,
``flowed``) exact agreement of the share of seeds where it holds. When that judges no
float measure (no targets, no tolerances), every float measure is judged at
``relative_tolerance`` (default 5 %) of the most faithful rung's mean. Counts and the
generic ``max_overlap_ratio`` are reported, never judged (an overlap above 5 % of the
radius makes a rung ineligible instead).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from orchestrator.experiments.base import GENERIC_MEASURES
from orchestrator.fidelity.ladder import Rung, reference_rung
from orchestrator.fidelity.report import LadderReport
from orchestrator.measures.overlap import OVERLAP_WARNING_RATIO
from orchestrator.workflow.schema import FidelityLadderConfig, Workflow


def summarise(
    rungs: list[Rung],
    rows: dict[str, list[dict]],
    workflows: dict[str, Workflow] | None,
    *,
    measures: dict[str, str],
    targets: dict[str, float],
    ladder: FidelityLadderConfig,
    seeds: int,
    as_given: set[str] = frozenset(),
    experiment_index: int = 0,
) -> LadderReport:
    """The table, the judged measures and the per-knob recommendation (pure: ledger rows
    in, no engine, no files)."""

    values = {r.name: _values(rows.get(r.name, []), measures) for r in rungs}
    kinds = _measure_kinds(measures, values)
    judged = judged_measures(kinds, targets, ladder)
    records, knobs = [], {}
    groups: dict[str, list[Rung]] = {}
    for rung in rungs:
        groups.setdefault(rung.knob, []).append(rung)
    for knob, group in groups.items():
        reference = (
            reference_rung(group, workflows)
            if workflows is not None
            else next((r for r in group if r.reference), group[-1])
        )
        ref = values[reference.name]
        knob_records = []
        for rung in group:
            mine = values[rung.name]
            record = {
                "knob": knob,
                "rung": rung.name,
                "value": rung.value,
                "reference": rung is reference,
                "as_given": rung.name in as_given,
                "overrides": json.dumps(rung.overrides),
                "seeds": seeds,
                "complete": mine["complete"],
                "failures": ", ".join(f"{k} x{n}" for k, n in sorted(mine["failures"].items())),
                **_mean_std("wall_time_s", mine["wall_time_s"]),
                **_mean_std("loop_time_s", mine["loop_time_s"]),
                **_mean_std("particle_steps", mine["particle_steps"]),
            }
            within_all = mine["complete"] == seeds and seeds > 0
            for m in kinds:
                stats = _compare(mine["measures"][m], ref["measures"][m])
                tolerance = _tolerance(judged.get(m), stats["reference_mean"])
                within = _within(stats, tolerance, ladder.confidence)
                record |= {
                    f"{m}_mean": stats["mean"],
                    f"{m}_std": stats["std"],
                    f"{m}_deviation": stats["deviation"],
                    f"{m}_deviation_se": stats["se"],
                    f"{m}_tolerance": tolerance,
                    f"{m}_within": within,
                }
                if m in judged and within is not True:
                    within_all = False
            overlaps = mine["measures"].get("max_overlap_ratio", [])
            record["overlap_too_large"] = bool(overlaps) and max(overlaps) > OVERLAP_WARNING_RATIO
            record["acceptable"] = within_all and not record["overlap_too_large"]
            knob_records.append(record)
        _add_runtime(knob_records)
        _mark_pareto(knob_records, judged)
        knobs[knob] = _recommend(knob_records, reference.name, judged)
        for record in knob_records:
            record["recommended"] = record["rung"] == knobs[knob]["recommended"]
        records += knob_records
    table = pd.DataFrame.from_records(records)
    combined = _combine(rungs, knobs, records, judged, experiment_index)
    return LadderReport(
        workflow="",
        experiment="",
        kind="",
        seeds=seeds,
        out_dir=Path("."),
        table=table,
        judged=judged,
        knobs=knobs,
        combined=combined,
        kinds=kinds,
    )


def _values(rows: list[dict], measures: dict[str, str]) -> dict[str, Any]:
    """Per-seed wall and loop times and measure values of a rung's complete runs."""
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
            if isinstance(v, bool | int | float) and v is not None:
                per_measure[m].append(v)
    return {
        "complete": len(complete),
        "failures": failures,
        "wall_time_s": [r["wall_time_s"] for r in complete if r.get("wall_time_s") is not None],
        "loop_time_s": [r["loop_time_s"] for r in complete if r.get("loop_time_s") is not None],
        "particle_steps": [r["particle_steps"] for r in complete if "particle_steps" in r],
        "measures": per_measure,
    }


def _measure_kinds(measures: dict[str, str], values: dict[str, dict]) -> dict[str, str]:
    """``bool``, ``count`` (integers: scene sizes) or ``float`` for every measure seen."""
    kinds = {}
    for m, unit in measures.items():
        seen = [v for rung in values.values() for v in rung["measures"][m]]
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
    kinds: dict[str, str], targets: dict[str, float], ladder: FidelityLadderConfig
) -> dict[str, dict[str, Any]]:
    """measure -> {tolerance (absolute, or None with ``relative``), source}."""
    judged: dict[str, dict[str, Any]] = {}
    for m, kind in kinds.items():
        if m in ladder.tolerance:
            if ladder.tolerance[m] is not None:
                judged[m] = {"tolerance": ladder.tolerance[m], "relative": None, "source": "ladder"}
        elif m in targets:
            judged[m] = {"tolerance": targets[m], "relative": None, "source": "target error"}
        elif kind == "bool":
            judged[m] = {"tolerance": 0.0, "relative": None, "source": "must agree"}
    if not any(kinds.get(m) == "float" for m in judged):
        for m, kind in kinds.items():
            if kind == "float" and m not in ladder.tolerance and m not in GENERIC_MEASURES:
                judged[m] = {
                    "tolerance": None,
                    "relative": ladder.relative_tolerance,
                    "source": "relative",
                }
    return judged


def _within(stats: dict[str, float], tolerance: float | None, confidence: float) -> bool | None:
    """|deviation| + confidence x its standard error <= tolerance (None: not judged).

    A deviation whose standard error exceeds the tolerance is not resolved by the seeds:
    it may be within by chance, so it is not."""
    if tolerance is None or not math.isfinite(stats["deviation"]):
        return None
    if math.isfinite(stats["se"]) and stats["se"] > tolerance:
        return False
    margin = 0.0
    if confidence > 0:
        if not math.isfinite(stats["se"]):
            return False  # one seed: no standard error to be confident with
        margin = confidence * stats["se"]
    return bool(abs(stats["deviation"]) + margin <= tolerance)


def _tolerance(judge: dict | None, reference_mean: float) -> float | None:
    if judge is None:
        return None
    if judge["tolerance"] is not None:
        return float(judge["tolerance"])
    return judge["relative"] * abs(reference_mean) if math.isfinite(reference_mean) else None


def _mean_std(name: str, values: list) -> dict[str, float]:
    array = np.asarray(values, dtype=float)
    return {
        f"{name}_mean": float(array.mean()) if len(array) else math.nan,
        f"{name}_std": float(array.std(ddof=1)) if len(array) > 1 else math.nan,
    }


def _compare(mine: list, reference: list) -> dict[str, float]:
    """Mean, seed spread, deviation from the reference mean and its standard error."""
    a = np.asarray(mine, dtype=float)
    b = np.asarray(reference, dtype=float)
    mean = float(a.mean()) if len(a) else math.nan
    ref_mean = float(b.mean()) if len(b) else math.nan
    var_a = a.var(ddof=1) / len(a) if len(a) > 1 else math.nan
    var_b = b.var(ddof=1) / len(b) if len(b) > 1 else math.nan
    same = len(a) == len(b) and np.array_equal(a, b)
    return {
        "mean": mean,
        "std": float(a.std(ddof=1)) if len(a) > 1 else math.nan,
        "reference_mean": ref_mean,
        "deviation": 0.0 if same else mean - ref_mean,
        "se": 0.0 if same else float(math.sqrt(var_a + var_b)),
    }


def _add_runtime(records: list[dict]) -> None:
    """``runtime_s``: each rung's engine work at the knob's mean throughput (total wall
    time over total particle-steps), so that rungs compare at equal machine load; the
    measured wall time where particle-steps are unknown."""
    known = [r for r in records if r["complete"] and math.isfinite(r["particle_steps_mean"])]
    if known and all(math.isfinite(r["wall_time_s_mean"]) for r in known):
        seconds_per_step = sum(r["wall_time_s_mean"] for r in known) / sum(
            r["particle_steps_mean"] for r in known
        )
        for r in records:
            r["runtime_s"] = r["particle_steps_mean"] * seconds_per_step
    else:
        for r in records:
            r["runtime_s"] = r["wall_time_s_mean"]


def _mark_pareto(records: list[dict], judged: dict) -> None:
    """``<measure>_pareto``: no other rung of the knob is both faster and closer."""
    for m in judged:
        points = [
            (r["runtime_s"], abs(r[f"{m}_deviation"]))
            if r["complete"] and math.isfinite(r[f"{m}_deviation"])
            else None
            for r in records
        ]
        for r, p in zip(records, points, strict=True):
            r[f"{m}_pareto"] = p is not None and not any(
                q is not None and q[0] <= p[0] and q[1] <= p[1] and q != p for q in points
            )


def _recommend(records: list[dict], reference: str, judged: dict) -> dict[str, Any]:
    ref = next(r for r in records if r["rung"] == reference)
    out = {
        "reference": reference,
        "reference_wall_time_s": ref["wall_time_s_mean"],
        "reference_runtime_s": ref["runtime_s"],
        "recommended": None,
        "recommended_wall_time_s": None,
        "speedup": None,
        "reason": "",
        "notes": [],
    }
    if not ref["acceptable"]:
        out["reason"] = (
            f"the most faithful rung {reference} is itself not usable "
            f"({ref['complete']}/{ref['seeds']} complete"
            + (f"; {ref['failures']}" if ref["failures"] else "")
            + ("; overlap_too_large" if ref["overlap_too_large"] else "")
            + ")"
        )
        return out
    best, cost = cheapest(records)
    out |= {
        "recommended": best["rung"],
        "recommended_wall_time_s": best["wall_time_s_mean"],
        "recommended_runtime_s": best["runtime_s"],
        "speedup": ref["runtime_s"] / best["runtime_s"],
        "wall_time_ratio": ref["wall_time_s_mean"] / best["wall_time_s_mean"],
        "work_ratio": ref[cost] / best[cost],
        "ranked_by": cost.removesuffix("_mean"),
        "recommended_overrides": json.loads(best["overrides"]),
        "as_given_wall_time_s": next(
            (r["wall_time_s_mean"] for r in records if r["as_given"]), None
        ),
        "as_given_cost_ratio": next((r[cost] / best[cost] for r in records if r["as_given"]), None),
        "deviations": {m: best[f"{m}_deviation"] for m in judged},
    }
    for r in records:
        if r["complete"] < r["seeds"]:
            out["notes"].append(
                f"{r['rung']}: {r['complete']}/{r['seeds']} complete ({r['failures']})"
            )
        elif r["overlap_too_large"]:
            out["notes"].append(f"{r['rung']}: overlap_too_large, not eligible")
        elif not r["acceptable"]:
            noisy = [
                f"{m} {r[f'{m}_deviation']:+.3g} +- {r[f'{m}_deviation_se']:.2g}"
                for m in judged
                if r[f"{m}_tolerance"] is not None
                and r[f"{m}_deviation_se"] > r[f"{m}_tolerance"]
                and abs(r[f"{m}_deviation"]) - 2 * r[f"{m}_deviation_se"] <= r[f"{m}_tolerance"]
            ]
            if noisy:
                out["notes"].append(
                    f"{r['rung']}: not resolved, the seed noise of its deviation exceeds the "
                    f"tolerance ({'; '.join(noisy)}); more seeds are needed to tell it from "
                    "the most faithful rung"
                )
                continue
            unresolved = [
                f"{m} {r[f'{m}_deviation']:+.3g} +- {r[f'{m}_deviation_se']:.2g}"
                for m in judged
                if r[f"{m}_within"] is False
                and r[f"{m}_tolerance"] is not None
                and abs(r[f"{m}_deviation"]) - 2 * r[f"{m}_deviation_se"] <= r[f"{m}_tolerance"]
            ]
            if unresolved:
                out["notes"].append(
                    f"{r['rung']}: rejected, but within two standard errors of the tolerance "
                    f"({'; '.join(unresolved)}): more seeds would tell"
                )
    return out


#: Rungs whose cost differs by less than this fraction count as equally cheap.
COST_TIE = 0.01


def cheapest(records: list[dict]) -> tuple[dict, str]:
    """The acceptable rung of least engine work (particle-steps: the same whatever the
    machine's load; wall time when unknown). Equally cheap rungs go to the most faithful,
    then to the workflow as given, then to the least wall time. Returns the rung's record
    and the cost column used."""
    eligible = [r for r in records if r["acceptable"]]
    cost = "particle_steps_mean" if _known(eligible, "particle_steps_mean") else "wall_time_s_mean"
    least = min(r[cost] for r in eligible)
    tied = [r for r in eligible if r[cost] <= least * (1 + COST_TIE)]
    best = min(tied, key=lambda r: (not r["reference"], not r["as_given"], r["wall_time_s_mean"]))
    return best, cost


def _known(records: list[dict], column: str) -> bool:
    return bool(records) and all(math.isfinite(_number(r.get(column))) for r in records)


def _number(value) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def _combine(rungs, knobs, records, judged, experiment_index: int) -> dict[str, Any]:
    """The recommended rungs of all knobs together, with an estimate of what the
    combination deviates (the knobs' deviations added) and saves (the product of each
    knob's cost ratio, as-given over recommended, in the ranked cost); it is not run."""
    by_name = {r.name: r for r in rungs}
    overrides: dict[str, Any] = {}
    notes = []
    for knob, k in knobs.items():
        if k["recommended"] is None:
            notes.append(f"{knob}: no recommendation, left as the workflow gives it")
            continue
        for item in by_name[k["recommended"]].items(experiment_index):
            path, _, raw = item.partition("=")
            value = yaml.safe_load(raw)
            if path in overrides and overrides[path] != value:
                notes.append(f"{path}: knobs disagree ({overrides[path]} vs {value}); {knob} wins")
            overrides[path] = value
    speedup = 1.0
    for k in knobs.values():
        if k["recommended"] is None or not k.get("as_given_cost_ratio"):
            speedup = None
            break
        speedup *= k["as_given_cost_ratio"]
    deviation = {}
    for m in judged:
        parts = [
            r[f"{m}_deviation"]
            for r in records
            if r["recommended"] and math.isfinite(r[f"{m}_deviation"])
        ]
        deviation[m] = float(sum(parts)) if parts else math.nan
    return {
        "overrides": overrides,
        "estimated_speedup": speedup,
        "estimated_deviation": deviation,
        "notes": notes,
    }


def measure_combination(
    combined: dict[str, Any],
    as_given: dict[str, Any],
    report: LadderReport,
    *,
    ladder: FidelityLadderConfig,
) -> dict[str, Any]:
    """What the ``combined`` rung measured against the workflow as given (both from
    ``_values``): cost ratio, and per judged measure the deviation from the most faithful
    rungs, i.e. the combination's offset from the workflow as given plus, for every knob,
    the as-given rung's deviation from that knob's most faithful rung (pure). When every
    knob recommends its most faithful rung, the combination is the most faithful scene
    itself: its deviation is 0, and the sum says how far the knobs' effects add up."""
    seeds = report.seeds
    faithful = all(k["recommended"] == k["reference"] for k in report.knobs.values())
    table = report.table
    given_rows = table[table["as_given"]] if "as_given" in table else table.iloc[0:0]
    out: dict[str, Any] = {"complete": combined["complete"], "seeds": seeds, "measures": {}}
    cost_key = (
        "particle_steps"
        if combined["particle_steps"] and as_given["particle_steps"]
        else ("wall_time_s")
    )
    cost = {
        k: float(np.mean(v[cost_key])) if v[cost_key] else math.nan
        for k, v in (("combined", combined), ("as_given", as_given))
    }
    out["speedup"] = cost["as_given"] / cost["combined"] if cost["combined"] else math.nan
    out["ranked_by"] = cost_key
    walls = [
        np.mean(v["wall_time_s"]) if v["wall_time_s"] else math.nan for v in (combined, as_given)
    ]
    out["wall_time_s"], out["as_given_wall_time_s"] = map(float, walls)
    out["most_faithful"] = faithful
    acceptable = combined["complete"] == seeds and seeds > 0
    notes = []
    for m, judge in report.judged.items():
        offset = _compare(combined["measures"].get(m, []), as_given["measures"].get(m, []))
        deviation, variance = offset["deviation"], offset["se"] ** 2
        for knob in report.knobs:
            mine = given_rows[given_rows["knob"] == knob]
            if mine.empty:
                notes.append(
                    f"{knob}: no rung is the workflow as given; its deviation is not counted"
                )
                continue
            deviation += float(mine[f"{m}_deviation"].iloc[0])
            variance += float(mine[f"{m}_deviation_se"].iloc[0]) ** 2
        stats = {"deviation": deviation, "se": math.sqrt(variance)}
        tolerance = _tolerance(judge, offset["reference_mean"])
        if faithful:
            stats = {"deviation": 0.0, "se": 0.0}
        within = _within(stats, tolerance, ladder.confidence)
        out["measures"][m] = {
            "mean": offset["mean"],
            "std": offset["std"],
            "offset_from_as_given": offset["deviation"],
            "offset_se": offset["se"],
            "knobs_added": deviation - offset["deviation"],
            "deviation": stats["deviation"],
            "deviation_se": stats["se"],
            "tolerance": tolerance,
            "within": within,
        }
        acceptable &= within is not False
    out["acceptable"] = bool(acceptable)
    out["notes"] = sorted(set(notes))
    return out
