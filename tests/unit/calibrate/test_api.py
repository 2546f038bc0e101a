"""The ask/tell API (issue 16, item 5): bad tells are failures or clear errors, ``ask`` is
idempotent until told, ``result`` has a region, and the factorial is judged alike."""

import math

import numpy as np
import pytest

from orchestrator.calibrate.base import INVALID_MEASURE
from orchestrator.calibrate.factorial import Factorial
from orchestrator.calibrate.gsmc import GSMC
from orchestrator.errors import ConfigError
from orchestrator.workflow.targets import Target
from tests.unit.analytic import MEASURES, SPACE, TRUTH, angle, drive, mass


def crossing():
    return {
        "aor_deg": Target(value=angle(TRUTH), error=0.5),
        "mass_kg": Target(value=mass(TRUTH), error=0.1),
    }


def measured(p):
    return {"aor_deg": angle(p), "mass_kg": mass(p)}


@pytest.mark.parametrize("bad", [math.nan, math.inf, None, "n/a"])
def test_a_nan_measure_is_a_failed_run_and_later_asks_still_work(bad):
    cal = GSMC(SPACE, crossing(), budget=12, batch=2, seed=0)
    first = cal.ask()
    cal.tell(first[0], {"aor_deg": bad, "mass_kg": mass(first[0])})
    assert cal.observations[-1].failed == INVALID_MEASURE and not cal.observations[-1].ok
    for p in first[1:]:
        cal.tell(p, measured(p))
    assert len(cal.ask()) == 2  # fits the surfaces: would raise "Input y contains NaN"
    result = cal.result()
    assert result.failed == 1


def test_a_missing_measure_is_refused_naming_it():
    cal = GSMC(SPACE, crossing(), budget=12)
    with pytest.raises(ConfigError, match="lack targeted mass_kg"):
        cal.tell(TRUTH, {"aor_deg": 30.0})


def test_a_point_outside_the_box_is_refused_naming_parameter_value_and_range():
    cal = Factorial(SPACE, crossing(), levels=3)
    with pytest.raises(
        ConfigError, match=r"rolling_friction=0\.7 is outside its range \[0, 0\.5\]"
    ):
        cal.tell({"sliding_friction": 0.5, "rolling_friction": 0.7}, measured(TRUTH))
    with pytest.raises(ConfigError, match="sliding_friction=nan"):
        cal.tell({"sliding_friction": math.nan, "rolling_friction": 0.2}, measured(TRUTH))
    assert cal.runs == 0


def test_ask_is_idempotent_until_told():
    cal = GSMC(SPACE, crossing(), budget=20, batch=2, seed=0)
    start = cal.ask()
    assert cal.ask() == start
    for p in start:
        cal.tell(p, measured(p))
    first = cal.ask()
    rows = len(cal.history)
    assert cal.ask() == first and len(cal.history) == rows
    cal.tell(first[0], measured(first[0]))
    assert cal.ask() == first[1:]  # the set still untold, nothing new
    assert len(cal.history) == rows


def test_result_before_two_runs_is_a_config_error():
    cal = GSMC(SPACE, crossing(), budget=12)
    p = cal.ask()[0]
    cal.tell(p, measured(p))
    with pytest.raises(ConfigError, match="at least 2"):
        cal.result()


@pytest.mark.parametrize(
    "make",
    [
        lambda t: Factorial(SPACE, t, levels=6),
        lambda t: GSMC(SPACE, t, budget=20, batch=2, seed=0),
    ],
    ids=["factorial", "gsmc"],
)
def test_the_region_answers_membership_and_probability(make):
    result = drive(make(crossing()), measures=MEASURES)
    region = result.region
    assert region.level == 0.5 and not region.empty
    assert region.contains(TRUTH) and region.probability(TRUTH) > 0.9
    far = {"sliding_friction": 0.15, "rolling_friction": 0.45}
    assert not region.contains(far) and region.probability(far) < 1e-3
    for name, (low, high) in region.extents.items():
        assert low <= TRUTH[name] <= high
    assert result.probability == pytest.approx(region.probability(result.parameters))
    assert result.to_json()["probability_in_band"] == result.probability
    assert result.to_json()["region"]["level"] == 0.5


def test_the_factorial_and_gsmc_share_the_judge():
    """The same observations give the same answer whichever calibrator holds them."""
    fac = Factorial(SPACE, crossing(), levels=5)
    gsmc = GSMC(SPACE, crossing(), budget=40)
    for p in fac.ask():
        for cal in (fac, gsmc):
            cal.tell(p, measured(p))
    a, b = fac.result(), gsmc.result()
    assert a.verdict == b.verdict == "unique"
    assert a.parameters == pytest.approx(b.parameters)
    assert a.probability == pytest.approx(b.probability)


def test_region_level_is_checked():
    with pytest.raises(ConfigError, match="region_level"):
        Factorial(SPACE, crossing(), level=1.5)
    with pytest.raises(ConfigError, match="confidence"):
        GSMC(SPACE, crossing(), confidence=0.0)
    assert np.isfinite(GSMC(SPACE, crossing(), level=0.8).level)
