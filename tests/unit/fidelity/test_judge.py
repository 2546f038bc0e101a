"""The fidelity judge's records: how a deviation is judged, and the rows and keys the
report files are rendered from."""

import math

import pytest

from orchestrator.fidelity.judge import (
    Difference,
    Judgement,
    MeasureDeviation,
    SeedValues,
    add_runtime,
    summarise_rung,
    within,
)
from orchestrator.fidelity.ladder import Rung
from orchestrator.fidelity.recommend import KnobRecommendation, cheapest


def seed_values(aor, wall=1.0, steps=None, **extra):
    rows = [
        {
            "status": "complete",
            "wall_time_s": wall,
            "loop_time_s": wall,
            "measures": {"aor_deg": a, **extra},
            **({} if steps is None else {"particle_steps": steps}),
        }
        for a in aor
    ]
    return SeedValues.of(rows, {"aor_deg": "deg", **dict.fromkeys(extra, "1")})


def summary(name, aor, reference_aor, *, wall=1.0, steps=None, is_reference=False):
    return summarise_rung(
        "k",
        Rung(name, "k", {"a": name}),
        seed_values(aor, wall, steps),
        seed_values(reference_aor),
        is_reference=is_reference,
        as_given=False,
        kinds={"aor_deg": "float"},
        judged={"aor_deg": Judgement(1.0, None, "target error")},
        seeds=len(aor),
        confidence=0.0,
    )


def test_a_rung_compared_with_itself_deviates_by_exactly_nothing():
    same = Difference.of([30.0, 30.2, 30.4], [30.0, 30.2, 30.4])
    assert (same.deviation, same.se) == (0.0, 0.0)
    other = Difference.of([31.0, 31.2, 31.4], [30.0, 30.2, 30.4])
    assert other.deviation == pytest.approx(1.0)
    assert other.se == pytest.approx(math.sqrt(2 * 0.04 / 3))


def test_a_deviation_the_seeds_do_not_resolve_is_never_within():
    assert within(0.0, 1.5, 1.0, confidence=0.0) is False  # noise larger than tolerance
    assert within(0.5, math.nan, 1.0, confidence=0.0) is True  # one seed, no confidence
    assert within(0.5, math.nan, 1.0, confidence=2.0) is False  # one seed, no se to trust
    assert within(0.5, 0.3, 1.0, confidence=2.0) is False  # 0.5 + 0.6 > 1
    assert within(0.5, 0.3, None, confidence=0.0) is None  # not judged


def test_a_relative_tolerance_scales_with_the_most_faithful_mean():
    relative = Judgement(None, 0.05, "relative")
    assert relative.tolerance_at(-0.6) == pytest.approx(0.03)
    assert relative.tolerance_at(math.nan) is None
    assert Judgement(2.0, None, "ladder").tolerance_at(100.0) == 2.0


def test_more_seeds_could_tell_only_within_two_standard_errors_of_the_tolerance():
    def deviation(value, se):
        return MeasureDeviation("aor_deg", 30.0, 0.1, value, se, 1.0, within(value, se, 1.0, 0))

    noisy = deviation(1.5, 1.2)
    assert noisy.unresolved and noisy.near_tolerance and noisy.within is False
    close = deviation(1.5, 0.4)
    assert not close.unresolved and close.near_tolerance
    far = deviation(3.0, 0.4)
    assert not far.near_tolerance
    assert close.shown() == "aor_deg +1.5 +- 0.4"


def test_a_rung_row_has_the_columns_of_fidelity_csv_in_their_order():
    s = summary("coarse", [30.4, 30.5, 30.6], [30.0, 30.1, 30.2])
    add_runtime([s])
    s.pareto["aor_deg"] = True
    assert list(s.row()) == [
        "knob",
        "rung",
        "value",
        "reference",
        "as_given",
        "overrides",
        "seeds",
        "complete",
        "failures",
        "wall_time_s_mean",
        "wall_time_s_std",
        "loop_time_s_mean",
        "loop_time_s_std",
        "particle_steps_mean",
        "particle_steps_std",
        "aor_deg_mean",
        "aor_deg_std",
        "aor_deg_deviation",
        "aor_deg_deviation_se",
        "aor_deg_tolerance",
        "aor_deg_within",
        "overlap_too_large",
        "acceptable",
        "runtime_s",
        "aor_deg_pareto",
        "recommended",
    ]
    assert s.row()["overrides"] == '{"a": "coarse"}'
    assert s.measures["aor_deg"].deviation == pytest.approx(0.4)
    assert s.acceptable


def test_failed_and_overlapping_runs_make_a_rung_unacceptable():
    rows = [
        {"status": "complete", "wall_time_s": 1.0, "measures": {"max_overlap_ratio": 0.08}},
        {"status": "failed", "failure_kind": "lost_atoms", "measures": {}},
    ]
    values = SeedValues.of(rows, {"max_overlap_ratio": "1"})
    assert values.complete == 1 and values.failure_text == "lost_atoms x1"
    s = summarise_rung(
        "k",
        Rung("p", "k", {}),
        values,
        values,
        is_reference=True,
        as_given=False,
        kinds={"max_overlap_ratio": "float"},
        judged={},
        seeds=2,
        confidence=0.0,
    )
    assert s.overlap_too_large and not s.acceptable


def test_equally_cheap_rungs_go_to_the_most_faithful():
    cheap = summary("cheap", [30.0, 30.1, 30.2], [30.0, 30.1, 30.2], steps=1000)
    faithful = summary(
        "faithful", [30.0, 30.1, 30.2], [30.0, 30.1, 30.2], steps=1005, is_reference=True
    )
    best, cost = cheapest([cheap, faithful])
    assert (best.rung, cost) == ("faithful", "particle_steps")
    faithful = summary(
        "faithful", [30.0, 30.1, 30.2], [30.0, 30.1, 30.2], steps=2000, is_reference=True
    )
    assert cheapest([cheap, faithful])[0].rung == "cheap"


def test_without_a_recommendation_the_summary_keeps_only_the_reason():
    keys = KnobRecommendation("p800", 8.0, 8.0, reason="not usable").to_json()
    assert list(keys) == [
        "reference",
        "reference_wall_time_s",
        "reference_runtime_s",
        "recommended",
        "recommended_wall_time_s",
        "speedup",
        "reason",
        "notes",
    ]
