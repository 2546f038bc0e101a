"""Answer, region and verdict in probability (issue 16, item 2), on exact surfaces: the
result must not depend on how many samples were drawn, in 2 and 3 parameters, even for
bands far narrower than any grid spacing."""

import numpy as np
import pytest
from scipy.stats import norm

from orchestrator.calibrate.analysis import analyse
from orchestrator.calibrate.space import Space
from orchestrator.workflow.targets import Target

SPACE2 = Space.of({"s": (0.0, 1.0), "r": (0.0, 0.5)})
SPACE3 = Space.of({"s": (0.0, 1.0), "r": (0.0, 0.5), "c": (1.0, 3.0)})
TRUTH2 = np.array([0.62, 0.34])
TRUTH3 = np.array([0.62, 0.34, 0.45])


def exact(f, u=0.0):
    """A surface known exactly (posterior std ``u`` of its mean)."""
    return lambda x: (f(np.atleast_2d(x)), np.full(len(np.atleast_2d(x)), u))


def linear(*coefficients):
    base, *slopes = coefficients
    return lambda x: base + np.atleast_2d(x) @ np.array(slopes)


MEASURES2 = {"a": linear(20, 10, 14), "m": linear(2, 3, -2), "twin": linear(10, 5, 7.4)}
MEASURES3 = {"a": linear(20, 10, 14, 3), "m": linear(2, 3, -2, 1), "c": linear(5, -1, 0.5, 4)}


def targets_at(measures, truth, errors):
    return {n: Target(value=float(measures[n](truth[None])[0]), error=e) for n, e in errors.items()}


def run(space, measures, targets, samples, u=0.0):
    predictors = {n: exact(measures[n], u) for n in targets}
    return analyse(space, predictors, targets, samples=samples)


def unit_extents(space, analysis):
    """Rows: the lows and highs of the region's extents, in the unit box."""
    return space.to_unit(np.array([analysis.extents[n] for n in space.names]).T)


@pytest.mark.parametrize(
    "errors",
    [{"a": 0.5, "m": 0.1}, {"a": 0.01, "m": 0.002}],  # the second: ~1e-3 of the box wide
    ids=["bands", "narrower-than-any-grid"],
)
def test_two_parameters_agree_at_two_resolutions_and_with_the_exact_region(errors):
    targets = targets_at(MEASURES2, TRUTH2, errors)
    coarse = run(SPACE2, MEASURES2, targets, 256)
    fine = run(SPACE2, MEASURES2, targets, 8192)
    assert coarse.verdict == fine.verdict == "unique"
    assert np.abs(unit_extents(SPACE2, coarse) - unit_extents(SPACE2, fine)).max() < 0.02
    # the exact extents: the parallelogram's corners (both measures linear)
    u = np.linspace(0, 1, 1501)
    grid = np.column_stack([g.ravel() for g in np.meshgrid(u, u)])
    inside = np.ones(len(grid), bool)
    for n, t in targets.items():
        inside &= np.abs(MEASURES2[n](grid) - t.value) <= t.error
    if inside.sum() > 20:
        exact_lo, exact_hi = grid[inside].min(axis=0), grid[inside].max(axis=0)
        got = unit_extents(SPACE2, fine)
        assert np.abs(got[0] - exact_lo).max() < 0.005 and np.abs(got[1] - exact_hi).max() < 0.005
    assert coarse.probability > 0.99
    assert SPACE2.to_unit([coarse.best])[0] == pytest.approx(TRUTH2, abs=2e-3)


@pytest.mark.parametrize(
    "errors", [{"a": 0.5, "m": 0.1, "c": 0.2}, {"a": 0.02, "m": 0.004, "c": 0.01}]
)
def test_three_parameters_agree_at_two_resolutions(errors):
    targets = targets_at(MEASURES3, TRUTH3, errors)
    coarse = run(SPACE3, MEASURES3, targets, 512)
    fine = run(SPACE3, MEASURES3, targets, 8192)
    assert coarse.verdict == fine.verdict == "unique"
    assert np.abs(unit_extents(SPACE3, coarse) - unit_extents(SPACE3, fine)).max() < 0.02
    for a in (coarse, fine):
        assert SPACE3.to_unit([a.best])[0] == pytest.approx(TRUTH3, abs=5e-3)


def test_an_ill_posed_pair_is_ambiguous_at_both_resolutions_with_the_same_strip():
    targets = targets_at(MEASURES2, TRUTH2, {"a": 0.5, "twin": 0.3})
    coarse = run(SPACE2, MEASURES2, targets, 256)
    fine = run(SPACE2, MEASURES2, targets, 8192)
    assert coarse.verdict == fine.verdict == "ambiguous"
    assert np.abs(unit_extents(SPACE2, coarse) - unit_extents(SPACE2, fine)).max() < 0.02


def test_the_probability_is_the_product_of_normal_band_probabilities():
    """One measure, posterior std of the mean ``u`` everywhere: at the answer (the band's
    centre line) P = Phi(e/u) - Phi(-e/u); with the noise of the runs it is never used."""
    targets = targets_at(MEASURES2, TRUTH2, {"a": 0.5, "m": 0.1})
    analysis = run(SPACE2, MEASURES2, targets, 1024, u=0.25)
    each = {n: norm.cdf(t.error / 0.25) - norm.cdf(-t.error / 0.25) for n, t in targets.items()}
    assert analysis.probability == pytest.approx(each["a"] * each["m"], rel=1e-3)
    assert analysis.region.probability(analysis.best) == pytest.approx(analysis.probability)


def test_uncertain_surfaces_are_ambiguous_not_unique_nor_no_overlap():
    targets = targets_at(MEASURES2, TRUTH2, {"a": 0.5, "m": 0.1})
    analysis = run(SPACE2, MEASURES2, targets, 1024, u=0.3)  # P at most 0.9 x 0.26
    assert analysis.probability < 0.5 and analysis.region.empty
    assert analysis.verdict == "ambiguous"
    assert "too uncertain" in analysis.advice
    lo, hi = analysis.extents["s"]
    assert lo <= 0.62 <= hi


def test_bands_that_do_not_meet_are_no_overlap():
    corner = np.array([0.05, 0.05])
    targets = targets_at(MEASURES2, corner, {"a": 0.3, "m": 0.05})
    targets["m"] = Target(value=float(MEASURES2["m"](np.array([[0.95, 0.1]]))[0]), error=0.05)
    analysis = run(SPACE2, MEASURES2, targets, 1024)
    assert analysis.verdict == "no_overlap"
    assert ("a", "m") in analysis.conflicts
