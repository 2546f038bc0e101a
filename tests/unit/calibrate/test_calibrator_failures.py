"""Where calibrators fail (issue 8), on the analytic stand-ins: both calibrators must say
so honestly, or the test pins down the failure that bench/README.md reports.

- one measure over two parameters: ambiguous, the feasible set is a strip;
- conflicting targets: no_overlap, naming what cannot be met;
- a discontinuous response (a flow test that arches at high friction): honest only when
  the run reports ``flowed``; a jump in the value alone is smoothed over;
- noise larger than the band: the region grows with the surfaces' uncertainty, the
  verdict is ambiguous.
"""

import numpy as np
import pytest

from orchestrator.calibrate.factorial import Factorial
from orchestrator.calibrate.gsmc import GSMC
from orchestrator.workflow.targets import Target
from tests.unit.analytic import SPACE, TRUTH, angle, drive, mass

CALIBRATORS = {
    "factorial": lambda targets: Factorial(SPACE, targets, levels=8),
    "gsmc": lambda targets: GSMC(SPACE, targets, budget=24, batch=2, seed=0),
}
ARCHING_FRICTION = 0.6


def band(measure, error, at=TRUTH):
    return Target(value=measure(at), error=error)


def flow_rate(p) -> float:
    """Falls with friction while the material flows (kg/s)."""
    return 0.6 - 0.4 * p["sliding_friction"] - 0.2 * p["rolling_friction"]


def arches(p) -> bool:
    return p["sliding_friction"] > ARCHING_FRICTION


def noisy(seed: int, aor_sd: float, mass_sd: float) -> dict:
    """The angle and mass stand-ins with Gaussian run-to-run scatter."""
    rng = np.random.default_rng(seed)
    return {
        "aor_deg": lambda p: angle(p) + aor_sd * rng.normal(),
        "mass_kg": lambda p: mass(p) + mass_sd * rng.normal(),
    }


def rate_with_jump(p) -> float:
    """What a discharge run measures: no flow at all once the orifice arches."""
    return 0.0 if arches(p) else flow_rate(p)


@pytest.mark.parametrize("method", CALIBRATORS)
def test_one_measure_over_two_parameters_is_ambiguous(method):
    result = drive(CALIBRATORS[method]({"aor_deg": band(angle, 0.5)}))
    assert result.verdict == "ambiguous"
    assert "cannot pin down 2" in result.analysis.advice
    spans = [
        (hi - lo) / (SPACE[n][1] - SPACE[n][0]) for n, (lo, hi) in result.analysis.extents.items()
    ]
    assert max(spans) > 0.4


@pytest.mark.parametrize("method", CALIBRATORS)
def test_conflicting_targets_have_no_overlap(method):
    corner = {"sliding_friction": 0.1, "rolling_friction": 0.0}
    other = {"sliding_friction": 0.9, "rolling_friction": 0.5}
    targets = {
        "aor_deg": Target(value=angle(corner) + 0.3, error=0.5),
        "mass_kg": Target(value=mass(other) + 0.05, error=0.1),
    }
    result = drive(CALIBRATORS[method](targets))
    assert result.verdict == "no_overlap"
    named = set(result.analysis.unreachable) | {
        m for pair in result.analysis.conflicts for m in pair
    }
    assert named & {"aor_deg", "mass_kg"}


@pytest.mark.parametrize("method", CALIBRATORS)
def test_a_jump_reported_as_flowed_false_gives_honest_answers(method):
    flagged = {"aor_deg": angle, "rate_kg_s": rate_with_jump, "flowed": lambda p: not arches(p)}
    reachable = {"aor_deg": band(angle, 0.5), "rate_kg_s": band(flow_rate, 0.02)}
    result = drive(CALIBRATORS[method](reachable), measures=flagged)
    assert result.verdict == "unique"
    for name, truth in TRUTH.items():
        assert result.parameters[name] == pytest.approx(truth, abs=0.05)
    # a rate only reached where the orifice arches (the lowest flowing rate is 0.26)
    unreachable = {"aor_deg": band(angle, 0.5), "rate_kg_s": Target(value=0.2, error=0.02)}
    result = drive(CALIBRATORS[method](unreachable), measures=flagged)
    assert result.verdict == "no_overlap"
    assert "rate_kg_s never reaches" in result.analysis.advice


@pytest.mark.xfail(
    strict=True,
    raises=AssertionError,
    reason="known limitation (bench/README.md): without `flowed` the surfaces interpolate "
    "across the jump and the probability analysis still answers `unique` on the arching "
    "edge (sliding friction ~0.60, probability ~0.55-0.6) for a rate no run reaches",
)
@pytest.mark.parametrize("method", CALIBRATORS)
def test_a_jump_in_the_value_alone_is_no_overlap(method):
    """The rate falls from 0.26 kg/s (the lowest while flowing) straight to 0 where the
    orifice arches: no parameter set gives 0.2 kg/s, so the right verdict is
    ``no_overlap``, as with the ``flowed`` flag. The calibrators do not find it yet; this
    test asserts the right answer (strict xfail), so fixing it shows as XPASS."""
    unflagged = {"aor_deg": angle, "rate_kg_s": rate_with_jump}
    unreachable = {"aor_deg": band(angle, 0.5), "rate_kg_s": Target(value=0.2, error=0.02)}
    result = drive(CALIBRATORS[method](unreachable), measures=unflagged)
    assert result.verdict == "no_overlap"


def test_numpy_booleans_for_flowed_are_left_out_of_the_fits():
    cal = Factorial(SPACE, {"rate_kg_s": band(flow_rate, 0.02)}, levels=4)
    for p in cal.ask():
        cal.tell(p, {"rate_kg_s": rate_with_jump(p), "flowed": np.bool_(not arches(p))})
    _, rates, _ = cal.measure_table("rate_kg_s")
    flowing = [p for p in cal.grid if not arches(p)]
    assert len(rates) == len(flowing) == 8 and rates.min() > 0.0


def test_noise_larger_than_the_band_makes_the_verdict_ambiguous():
    """Run-to-run scatter 10x the measurement errors on a 4x4 factorial: the surfaces' mean
    is too uncertain to exclude points, so the region grows with that uncertainty and the
    verdict is never ``unique``; the region mostly holds the truth."""
    targets = {"aor_deg": band(angle, 0.5), "mass_kg": band(mass, 0.1)}
    covered = 0
    for seed in range(3):
        cal = Factorial(SPACE, targets, levels=4)
        result = drive(cal, measures=noisy(seed, 5.0, 1.0))
        noise = {name: s.noise_std for name, s in cal.surfaces().items()}
        assert noise["aor_deg"] > 3 * targets["aor_deg"].error
        assert noise["mass_kg"] > 3 * targets["mass_kg"].error
        assert result.verdict == "ambiguous"
        extents = result.analysis.extents
        covered += all(lo <= TRUTH[n] <= hi for n, (lo, hi) in extents.items())
    assert covered >= 2


def test_noise_free_runs_are_not_widened_by_the_surfaces_uncertainty():
    targets = {"aor_deg": band(angle, 0.5), "mass_kg": band(mass, 0.1)}
    result = drive(
        Factorial(SPACE, targets, levels=6), measures={"aor_deg": angle, "mass_kg": mass}
    )
    assert result.verdict == "unique"
    for name, (low, high) in result.analysis.extents.items():
        assert low <= TRUTH[name] <= high
        assert high - low < 0.2 * (SPACE[name][1] - SPACE[name][0])


def test_noise_three_times_the_band_is_averaged_out_by_a_full_grid():
    """36 single runs, scatter 3x the band: the grid localises the answer near the truth,
    and the region it reports holds the truth. Before the length scales had a prior
    (surrogate.py) the surfaces fitted length scales of 3-8 to these runs, claimed a
    region 0.03 wide in sliding friction, called it ``unique`` and missed the truth."""
    targets = {"aor_deg": band(angle, 0.5), "mass_kg": band(mass, 0.1)}
    result = drive(Factorial(SPACE, targets, levels=6), measures=noisy(0, 1.5, 0.3))
    assert result.verdict in ("unique", "ambiguous")
    for name, truth in TRUTH.items():
        low, high = SPACE[name]
        assert result.parameters[name] == pytest.approx(truth, abs=0.2 * (high - low))
        region_low, region_high = result.analysis.extents[name]
        assert region_low <= truth <= region_high
        assert region_high - region_low < 0.4 * (high - low)
