"""GSMC's stop and acquisition (issue 16, items 3 and 4): it stops in probability once
the region has settled, explores by uncertainty times success when improvement is flat,
and may repeat a set when the runs scatter."""

import numpy as np
import pytest

from orchestrator.calibrate.gsmc import GSMC
from orchestrator.errors import ConfigError
from orchestrator.workflow.targets import Target
from tests.unit.analytic import SPACE, TRUTH, angle, drive, mass


def crossing(aor=0.7, mass_error=0.15):
    return {
        "aor_deg": Target(value=angle(TRUTH), error=aor),
        "mass_kg": Target(value=mass(TRUTH), error=mass_error),
    }


def in_band(params, targets):
    values = {"aor_deg": angle(params), "mass_kg": mass(params)}
    return all(abs(values[n] - t.value) <= t.error for n, t in targets.items())


def test_without_scatter_it_stops_in_band_within_12_runs_giving_the_probability():
    targets = crossing()
    cal = GSMC(SPACE, targets, budget=30, batch=2, seed=0)
    result = drive(cal)
    assert result.runs <= 12
    assert in_band(result.parameters, targets)
    assert "with probability" in result.stop_reason
    last = cal.history[-1]
    assert last["p_in_band"] >= 0.9 and last["moved"] < 0.02 and last["extents_moved"] < 0.02
    assert result.probability >= 0.9


def test_a_stop_before_the_budget_always_means_the_confidence_was_reached():
    """Scatter as wide as the band: whatever the seed, GSMC either spends its budget or
    stops with its answer's in-band probability at least the confidence."""
    targets = crossing()
    for seed in range(2):
        cal = GSMC(SPACE, targets, budget=20, batch=2, seed=seed, confidence=0.95)
        result = drive(cal, noise=0.0, measures=_scattered(seed, targets))
        if result.runs < 20:
            assert cal.history[-1]["p_in_band"] >= 0.95
            assert "0.95" in result.stop_reason
        else:
            assert "budget" in result.stop_reason


def test_under_scatter_it_stops_only_once_the_answer_is_known_to_its_precision():
    """Scatter as wide as the band: the probability reaches 0.9 long before the answer's
    measures are known to a quarter of a band (bench/noise.py: 10-16 runs against 20-30);
    a stop before the budget means every measure's posterior std at the answer is at most
    ``precision`` of its half-width, and a looser precision stops no later."""
    targets = crossing()
    runs = {}
    for precision in (0.25, 1.0):
        cal = GSMC(SPACE, targets, budget=30, batch=2, seed=1, precision=precision)
        result = drive(cal, noise=0.0, measures=_scattered(1, targets))
        runs[precision] = result.runs
        analysis = result.analysis
        shares = {n: analysis.uncertainty[n] / targets[n].error for n in targets}
        assert analysis.precision == max(shares.values())
        if result.runs < 30:
            assert cal.history[-1]["precision"] <= precision
            assert f"<= {precision:g} of a band" in result.stop_reason
    assert runs[1.0] < runs[0.25]


def test_precision_must_be_positive():
    with pytest.raises(ConfigError, match=r"calibration\.precision") as info:
        GSMC(SPACE, crossing(), precision=0.0)
    assert info.value.field == "calibration.precision"


def _scattered(seed, targets):
    rng = np.random.default_rng([seed, 5])
    return {
        "aor_deg": lambda p: angle(p) + targets["aor_deg"].error * rng.normal(),
        "mass_kg": lambda p: mass(p) + targets["mass_kg"].error * rng.normal(),
    }


def test_flat_improvement_explores_by_uncertainty_times_success_not_the_failing_region():
    """Runs fail where sliding friction > 0.7 (a quarter of the box). Held past its stop
    (``settle=0``), the noise-free loop's improvement goes flat; it then explores where
    the surfaces are uncertain and runs succeed, instead of taking the first candidate."""

    def fails(p):
        return p["sliding_friction"] > 0.7

    cal = GSMC(SPACE, crossing(), budget=28, batch=2, seed=0, settle=0.0)
    drive(cal, fails=fails)
    assert any(h.get("mode") == "explore" for h in cal.history)
    later = cal.observations[cal.initial :]
    failed = sum(1 for o in later if not o.ok)
    assert failed <= 2, f"{failed} of {len(later)} later proposals failed"


def test_under_scatter_a_set_may_be_repeated_and_never_without_it():
    noisy = GSMC(SPACE, crossing(), budget=30, batch=2, seed=1, settle=0.0)
    drive(noisy, measures=_scattered(1, crossing()))
    exact = GSMC(SPACE, crossing(), budget=24, batch=2, seed=1, settle=0.0)
    drive(exact)
    assert sum(h.get("repeats_proposed", 0) for h in noisy.history) >= 1
    assert sum(h.get("repeats_proposed", 0) for h in exact.history) == 0
    assert max(len(g) for g in exact.grouped().values()) == 1
