"""The one judge (calibrate/analysis.py), directly, on exact surfaces: band widths,
weights, blocked (no-flow) points, the verdict threshold, and the figures' band masks."""

import numpy as np
import pytest

from orchestrator.calibrate.analysis import analyse, evaluate_bands, make_inband
from orchestrator.calibrate.space import Space
from orchestrator.workflow.targets import Target

SPACE = Space.of({"s": (0.0, 1.0), "r": (0.0, 0.5)})


def exact(f, u=0.0):
    """A surface known exactly (posterior std ``u`` of its mean), on unit points."""
    return lambda x: (f(np.atleast_2d(x)), np.full(len(np.atleast_2d(x)), u))


#: Crossing isolines: ``a`` rises with both parameters, ``m`` with s and falls with r.
A = exact(lambda x: 20 + 10 * x[:, 0] + 14 * x[:, 1])
M = exact(lambda x: 2 + 3 * x[:, 0] - 2 * x[:, 1])
#: Only ``s`` counts.
S_ONLY = exact(lambda x: 10 * x[:, 0])
TRUTH = {"s": 0.4, "r": 0.3}  # unit (0.4, 0.6): a = 32.4, m = 2.0


def test_the_band_half_width_is_the_error_plus_widen_times_the_repeat_spread():
    targets = {"a": Target(value=32.4, error=0.5), "m": Target(value=2.0, error=0.1)}
    inband = make_inband({"a": A, "m": M}, targets, spread={"a": 2.0}, widen=1.5)
    assert inband.widths == {"a": pytest.approx(3.5), "m": pytest.approx(0.1)}
    narrow = analyse(SPACE, {"a": A, "m": M}, targets, samples=512)
    wide = analyse(SPACE, {"a": A, "m": M}, targets, spread={"a": 2.0}, widen=1.5, samples=512)
    for name in SPACE.names:
        lo, hi = narrow.extents[name]
        wlo, whi = wide.extents[name]
        assert wlo < lo and whi > hi  # the widened band holds the narrow region and more
    assert wide.feasible_fraction > 3 * narrow.feasible_fraction
    assert narrow.region.contains(TRUTH) and wide.region.contains(TRUTH)


def test_the_verdict_is_unique_up_to_the_unique_extent_and_ambiguous_beyond():
    targets = {"a": Target(value=32.4, error=1.0), "m": Target(value=2.0, error=0.2)}
    predictors = {"a": A, "m": M}
    spans = analyse(SPACE, predictors, targets, samples=512).region.spans()
    widest = max(spans.values())
    assert 0.05 < widest < 0.5
    loose = analyse(SPACE, predictors, targets, unique_extent=widest + 0.02, samples=512)
    strict = analyse(SPACE, predictors, targets, unique_extent=widest - 0.02, samples=512)
    assert loose.verdict == "unique"
    assert strict.verdict == "ambiguous"
    for name in SPACE.names:
        assert loose.extents[name] == pytest.approx(strict.extents[name])
    assert strict.advice  # an ambiguous answer says which parameters are loose


def test_blocked_points_are_never_inside_and_the_answer_avoids_them():
    """A no-flow region (blocked) covering the band's meeting point leaves only the part
    of the strip outside it."""
    targets = {"a": Target(value=32.4, error=0.5)}

    def blocked(x):
        return np.atleast_2d(x)[:, 0] > 0.5  # s above 0.5 did not flow

    free = analyse(SPACE, {"a": A}, targets, samples=1024)
    cut = analyse(SPACE, {"a": A}, targets, blocked=blocked, samples=1024)
    assert free.extents["s"][1] > 0.6  # the strip a = 32.4 reaches s = 1 at r = 0.086
    assert cut.extents["s"][1] <= 0.5 + 1e-9
    assert cut.best["s"] <= 0.5
    assert not cut.region.contains({"s": 0.7, "r": 0.193})
    assert free.region.contains({"s": 0.7, "r": 0.193})


def test_a_target_beyond_every_point_of_its_surface_is_named_unreachable():
    targets = {"a": Target(value=60.0, error=0.5), "m": Target(value=2.0, error=0.1)}
    analysis = analyse(SPACE, {"a": A, "m": M}, targets, samples=512)
    assert analysis.verdict == "no_overlap"
    assert analysis.unreachable == ["a"]
    assert analysis.extents == {} and analysis.feasible_fraction == 0.0
    # the compromise still goes as far as the box allows toward a = 60: its corner
    assert analysis.best["s"] == pytest.approx(1.0, abs=0.02)
    assert analysis.best["r"] == pytest.approx(0.5, abs=0.01)


def test_weights_pull_the_compromise_of_two_conflicting_targets_toward_the_heavier():
    """Both measures read ``s`` only, at targets 2 and 8 (s = 0.2 and 0.8): no overlap;
    the least weighted error lies at s = (w1 * 0.2 + w2 * 0.8) / (w1 + w2)."""
    targets = {"low": Target(value=2.0, error=0.2), "high": Target(value=8.0, error=0.2)}
    predictors = {"low": S_ONLY, "high": S_ONLY}
    even = analyse(SPACE, predictors, targets, samples=512)
    heavy = analyse(SPACE, predictors, targets, weights={"high": 3.0}, samples=512)
    assert even.verdict == heavy.verdict == "no_overlap"
    assert even.conflicts == [("low", "high")] and even.unreachable == []
    assert even.best["s"] == pytest.approx(0.5, abs=0.02)
    assert heavy.best["s"] == pytest.approx(0.65, abs=0.02)
    # cumulative error of the compromise: ((5 - 2) / 0.2)^2 + ((5 - 8) / 0.2)^2 = 450
    assert even.cumulative_error == pytest.approx(450.0, rel=0.05)


def test_the_figures_band_masks_are_the_probe_at_each_point():
    targets = {"a": Target(value=32.4, error=0.5), "m": Target(value=2.0, error=0.1)}

    def blocked(x):
        return np.atleast_2d(x)[:, 1] > 0.9

    inband = make_inband({"a": A, "m": M}, targets, weights={"m": 2.0}, blocked=blocked)
    points = np.array([[0.4, 0.6], [0.4, 0.95], [1.0, 0.0], [0.46, 0.6]])
    bands = evaluate_bands(points, inband)
    np.testing.assert_allclose(bands.values["a"], [32.4, 37.3, 30.0, 33.0])
    assert bands.inside["a"].tolist() == [True, False, False, False]  # 33.0: 0.6 beyond a 0.5 band
    assert bands.inside["m"].tolist() == [True, False, False, False]
    assert bands.blocked.tolist() == [False, True, False, False]
    assert bands.feasible.tolist() == [True, False, False, False]
    a, m = bands.values["a"], bands.values["m"]
    expected = ((a - 32.4) / 0.5) ** 2 + 2.0 * ((m - 2.0) / 0.1) ** 2
    np.testing.assert_allclose(bands.cumulative, expected)


def test_the_saved_analysis_says_what_was_found():
    targets = {"a": Target(value=32.4, error=0.5), "m": Target(value=2.0, error=0.1)}
    analysis = analyse(SPACE, {"a": A, "m": M}, targets, samples=512)
    saved = analysis.to_json()
    assert saved["verdict"] == analysis.verdict == "unique"
    assert saved["parameters"] == pytest.approx(TRUTH, abs=0.01)
    assert saved["predicted"] == pytest.approx({"a": 32.4, "m": 2.0}, abs=0.05)
    assert saved["feasible_extent"] == {k: list(v) for k, v in analysis.extents.items()}
    assert saved["region"]["extent"] == saved["feasible_extent"]
    assert saved["region"]["level"] == 0.5
    assert saved["probability_in_band"] == pytest.approx(1.0)
    assert saved["conflicts"] == [] and saved["unreachable"] == []


def test_an_analysis_needs_a_target():
    with pytest.raises(ValueError, match="at least one target"):
        analyse(SPACE, {"a": A}, {})


def test_where_no_band_is_excluded_holds_the_region_and_grows_with_the_uncertainty():
    """Exact surfaces: not excluded is the region itself. The same means with posterior
    std 0.4 of each band's half-width: points whose bands are only plausible join it, and the region
    (every band likely) shrinks."""
    targets = {"a": Target(value=32.4, error=0.5), "m": Target(value=2.0, error=0.1)}
    known = analyse(SPACE, {"a": A, "m": M}, targets, samples=512)
    unsure = analyse(
        SPACE,
        {"a": _with_std(A, 0.2), "m": _with_std(M, 0.04)},
        targets,
        samples=512,
    )
    for name in SPACE.names:
        assert known.not_excluded.spans()[name] == pytest.approx(
            known.region.spans()[name], rel=0.1
        )
        assert unsure.not_excluded.spans()[name] > 1.3 * unsure.region.spans()[name]
        assert unsure.region.spans()[name] < known.region.spans()[name]
        lo, hi = unsure.not_excluded.extents[name]
        klo, khi = known.region.extents[name]
        assert lo < klo and hi > khi
    saved = unsure.to_json()["not_excluded"]
    assert saved["z"] == 2.0 and saved["fraction"] == unsure.not_excluded.fraction
    assert saved["extent"] == {k: list(v) for k, v in unsure.not_excluded.extents.items()}


def _with_std(surface, u):
    return lambda x: (surface(x)[0], np.full(len(np.atleast_2d(x)), u))
