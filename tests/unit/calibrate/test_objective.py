import pytest

from orchestrator.calibrate.objective import compare, cumulative_error
from orchestrator.workflow.targets import Target

TARGETS = {"aor_deg": Target(value=30.0, error=1.0), "mass_kg": Target(value=2.0, error=0.5)}


def test_on_target_is_zero_and_band_edges_count_one_each():
    assert cumulative_error({"aor_deg": 30.0, "mass_kg": 2.0}, TARGETS) == 0.0
    assert cumulative_error({"aor_deg": 31.0, "mass_kg": 1.5}, TARGETS) == pytest.approx(2.0)


def test_weights_scale_each_measure():
    value = cumulative_error({"aor_deg": 32.0, "mass_kg": 2.0}, TARGETS, {"aor_deg": 0.5})
    assert value == pytest.approx(2.0)


def test_comparison_says_whether_inside_the_band():
    by_name = {c.measure: c for c in compare({"aor_deg": 29.2, "mass_kg": 2.6}, TARGETS)}
    assert by_name["aor_deg"].within and not by_name["mass_kg"].within
    assert by_name["mass_kg"].normalised == pytest.approx(1.2)


def test_untargeted_and_missing_measures_are_ignored():
    assert [c.measure for c in compare({"aor_deg": 30.0, "other": 1.0}, TARGETS)] == ["aor_deg"]
