import numpy as np
import pytest

from orchestrator.calibrate.factorial import Factorial
from orchestrator.workflow.targets import Target
from tests.unit.analytic import SPACE, TRUTH, angle, drive, mass

CELL = {"sliding_friction": 0.8 / 7, "rolling_friction": 0.5 / 7}


def targets(*names, errors=None):
    values = {"aor_deg": angle(TRUTH), "mass_kg": mass(TRUTH)}
    errors = errors or {"aor_deg": 0.5, "mass_kg": 0.1}
    return {n: Target(value=values[n], error=errors[n]) for n in names}


def test_asks_the_whole_grid_once():
    cal = Factorial(
        SPACE, targets("aor_deg"), levels={"sliding_friction": 3, "rolling_friction": 4}
    )
    grid = cal.ask()
    assert len(grid) == 12
    assert cal.ask() == []
    levels = sorted({p["rolling_friction"] for p in grid})
    assert levels == pytest.approx([0.0, 0.5 / 3, 1 / 3, 0.5])


def test_crossing_isolines_give_a_unique_answer_within_one_grid_cell():
    result = drive(Factorial(SPACE, targets("aor_deg", "mass_kg"), levels=8))
    assert result.verdict == "unique"
    for name, truth in TRUTH.items():
        assert abs(result.parameters[name] - truth) <= CELL[name]
        low, high = result.analysis.extents[name]
        assert low <= truth <= high
    assert result.analysis.predicted["aor_deg"] == pytest.approx(angle(TRUTH), abs=0.5)
    assert result.runs == 64 and result.failed == 0


def test_one_measure_over_two_parameters_is_ambiguous():
    result = drive(Factorial(SPACE, targets("aor_deg"), levels=8))
    assert result.verdict == "ambiguous"
    assert "1 measure(s)" in result.analysis.advice
    # the band is a strip: it spans most of at least one parameter's range
    spans = [hi - lo for lo, hi in result.analysis.extents.values()]
    assert max(spans) > 0.4


def test_conflicting_targets_are_no_overlap_naming_the_pair():
    impossible = {
        "aor_deg": Target(value=angle(TRUTH), error=0.5),
        "mass_kg": Target(
            value=mass({"sliding_friction": 0.9, "rolling_friction": 0.5}) + 2.0, error=0.1
        ),
    }
    result = drive(Factorial(SPACE, impossible, levels=8))
    assert result.verdict == "no_overlap"
    # 4.7 kg is reached only at the corner (0.9, 0.0), where the angle is 31 deg, not the
    # 35.9 deg asked for: mass_kg is reachable, and its band misses the angle's
    assert result.analysis.unreachable == []
    assert result.analysis.conflicts == [("aor_deg", "mass_kg")]
    assert "aor_deg vs mass_kg" in result.analysis.advice


def test_two_reachable_bands_that_do_not_meet_are_named_as_a_conflict():
    corner = {"sliding_friction": 0.1, "rolling_friction": 0.0}
    other = {"sliding_friction": 0.9, "rolling_friction": 0.5}
    conflicting = {
        "aor_deg": Target(value=angle(corner) + 0.3, error=0.5),
        "mass_kg": Target(value=mass(other) + 0.05, error=0.1),
    }
    result = drive(Factorial(SPACE, conflicting, levels=8))
    assert result.verdict == "no_overlap"
    assert ("aor_deg", "mass_kg") in result.analysis.conflicts
    assert "aor_deg vs mass_kg" in result.analysis.advice


def test_failed_grid_points_are_holes_not_zeros():
    def fails(p):
        return p["sliding_friction"] > 0.8 and p["rolling_friction"] > 0.35

    result = drive(Factorial(SPACE, targets("aor_deg", "mass_kg"), levels=8), fails=fails)
    assert result.failed > 0
    assert result.verdict == "unique"
    for name, truth in TRUTH.items():
        assert abs(result.parameters[name] - truth) <= CELL[name]


def test_no_flow_region_is_excluded_from_the_feasible_set():
    from tests.unit.analytic import MEASURES

    def flowing(p):
        return p["rolling_friction"] < 0.3

    measures = {**MEASURES, "flowed": flowing}
    cal = Factorial(SPACE, targets("aor_deg"), levels=8)
    result = drive(cal, measures=measures)
    blocked = cal.blocked()
    assert blocked is not None
    assert blocked(np.array([[0.5, 0.9]]))[0] and not blocked(np.array([[0.5, 0.1]]))[0]
    assert result.analysis.extents["rolling_friction"][1] < 0.3 + 0.5 / 7


def test_repeats_are_averaged_and_their_spread_kept():
    cal = Factorial(SPACE, targets("aor_deg", "mass_kg"), levels=4)
    for params in cal.ask():
        for k in (-1, 1):
            cal.tell(params, {"aor_deg": angle(params) + 0.2 * k, "mass_kg": mass(params)})
    _, mean, std = cal.measure_table("aor_deg")
    assert len(mean) == 16
    assert std == pytest.approx(np.full(16, 0.2 * np.sqrt(2)))
    assert cal.spread()["aor_deg"] == pytest.approx(0.2 * np.sqrt(2))
