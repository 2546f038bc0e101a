import numpy as np
import pytest

from orchestrator.calibrate.gsmc import GSMC
from orchestrator.errors import ConfigError
from orchestrator.workflow.targets import Target
from tests.unit.analytic import SPACE, TRUTH, angle, drive, mass, twin_angle

CELL = {"sliding_friction": 0.8 / 7, "rolling_friction": 0.5 / 7}


def three_targets():
    return {
        "aor_deg": Target(value=angle(TRUTH), error=0.7),
        "mass_kg": Target(value=mass(TRUTH), error=0.15),
        "twin_deg": Target(value=twin_angle(TRUTH), error=0.5),
    }


def assert_inside(result, targets):
    for name, t in targets.items():
        assert abs(result.analysis.predicted[name] - t.value) <= t.error, name


def test_reaches_the_answer_in_band_within_20_runs_and_stops_itself():
    targets = three_targets()
    cal = GSMC(SPACE, targets, budget=20, batch=2, seed=0)
    result = drive(cal)
    assert result.runs <= 20
    assert result.verdict == "unique"
    assert_inside(result, targets)
    for name, truth in TRUTH.items():
        assert abs(result.parameters[name] - truth) <= CELL[name]
    assert "inside its band" in result.stop_reason
    best = result.extra["best_observed"]["measures"]
    assert all(abs(best[n] - t.value) <= t.error for n, t in targets.items())


def test_is_reproducible_for_a_fixed_seed():
    runs = []
    for _ in range(2):
        cal = GSMC(SPACE, three_targets(), budget=12, batch=2, seed=3)
        drive(cal)
        runs.append([tuple(o.params.values()) for o in cal.observations])
    assert runs[0] == runs[1]


def test_never_proposes_outside_the_bounds_or_twice():
    cal = GSMC(SPACE, three_targets(), budget=16, batch=3, seed=1, settle=0.0)
    drive(cal)
    points = np.array([[o.params[n] for n in cal.space.names] for o in cal.observations])
    assert len(points) == 16
    assert (points >= cal.space.low).all() and (points <= cal.space.high).all()
    unit = cal.space.to_unit(points)
    gaps = np.linalg.norm(unit[:, None] - unit[None], axis=2) + np.eye(len(unit))
    assert gaps.min() > 0.0


def test_an_ill_posed_pair_is_ambiguous_and_the_region_spans_the_valley():
    targets = {
        "aor_deg": Target(value=angle(TRUTH), error=0.7),
        "twin_deg": Target(value=twin_angle(TRUTH), error=0.5),
    }
    result = drive(GSMC(SPACE, targets, budget=16, batch=2, seed=0))
    assert result.verdict == "ambiguous"
    spans = {n: hi - lo for n, (lo, hi) in result.analysis.extents.items()}
    assert spans["sliding_friction"] > 0.4  # the valley runs across most of the range
    assert result.analysis.parallel and "nearly parallel" in result.analysis.advice


def test_noise_is_accounted_for_and_the_loop_still_converges():
    targets = {
        "aor_deg": Target(value=angle(TRUTH), error=1.0),
        "mass_kg": Target(value=mass(TRUTH), error=0.2),
    }
    result = drive(GSMC(SPACE, targets, budget=20, batch=2, seed=0), noise=0.1)
    assert result.verdict in {"unique", "ambiguous"}
    for name, truth in TRUTH.items():
        assert abs(result.parameters[name] - truth) <= 1.5 * CELL[name]


def test_failed_runs_teach_the_loop_to_avoid_their_region():
    def fails(p):
        return p["sliding_friction"] > 0.7

    targets = three_targets()
    cal = GSMC(SPACE, targets, budget=20, batch=2, seed=0)
    result = drive(cal, fails=fails)
    initial_failures = sum(1 for o in cal.observations[: cal.initial] if not o.ok)
    later_failures = sum(1 for o in cal.observations[cal.initial :] if not o.ok)
    assert initial_failures > 0
    assert later_failures <= 1
    assert_inside(result, targets)


def test_bad_settings_name_the_field():
    with pytest.raises(ConfigError, match="acquisition"):
        GSMC(SPACE, three_targets(), acquisition="pi")
    with pytest.raises(ConfigError, match="batch >= 1"):
        GSMC(SPACE, three_targets(), batch=0)
