"""The Gaussian-process surface of one measure (calibrate/surrogate.py), directly, on
functions with known answers and noise of known size."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from orchestrator.calibrate.surrogate import Surface, believed, noise_floor


def test_the_noise_floor_is_the_lower_95_percent_bound_of_the_measured_scatter():
    # chi-square table: the 5 % quantile is 0.7107 at 4 degrees of freedom, 3.9403 at 10
    assert noise_floor(2.0, 4) == pytest.approx(2.0 * np.sqrt(0.7107 / 4), rel=1e-3)
    assert noise_floor(2.0, 10) == pytest.approx(2.0 * np.sqrt(3.9403 / 10), rel=1e-3)
    assert noise_floor(2.0, 4) < noise_floor(2.0, 10) < 2.0  # more repeats, a tighter bound
    assert noise_floor(2.0, 0) == 0.0 and noise_floor(0.0, 5) == 0.0


def test_a_smooth_noise_free_measure_is_interpolated_between_the_runs():
    x = np.linspace(0, 1, 7)[:, None]
    y = 20.0 + 10.0 * x[:, 0] + 3.0 * np.sin(3 * x[:, 0])
    surface = Surface(x, y)
    between = np.array([[0.1], [0.45], [0.9]])
    expected = 20.0 + 10.0 * between[:, 0] + 3.0 * np.sin(3 * between[:, 0])
    mean, std = surface.predict(between)
    np.testing.assert_allclose(mean, expected, atol=0.1)
    assert np.all(std < 0.5)
    assert surface.noise_std < 0.05 * y.std()


def test_the_noise_term_learns_the_scatter_of_repeated_runs_and_the_mean_is_tighter():
    rng = np.random.default_rng(7)
    x = np.repeat(np.linspace(0, 1, 6), 4)[:, None]
    truth = 30.0 + 8.0 * x[:, 0]
    y = truth + rng.normal(0.0, 1.5, len(truth))
    surface = Surface(x, y)
    assert 0.9 < surface.noise_std < 2.3  # 1.5 given, from 24 runs
    probe = np.array([[0.3], [0.7]])
    mean, run_std = surface.predict(probe)
    mean_only, mean_std = surface.predict_mean(probe)
    np.testing.assert_array_equal(mean, mean_only)
    np.testing.assert_allclose(mean, 30.0 + 8.0 * probe[:, 0], atol=1.2)
    assert np.all(run_std > surface.noise_std * 0.99)  # a new run scatters at least as the noise
    assert np.all(mean_std < 0.6 * run_std)  # the mean of many runs is known better
    np.testing.assert_allclose(run_std**2, mean_std**2 + surface.noise_std**2, rtol=1e-6)


def test_lucky_runs_cannot_make_a_noisy_measure_look_exact():
    """Runs that happen to lie on a line: unfloored the fit may call them exact; with the
    scatter the repeats measured as the floor, its noise term stays at that scatter."""
    x = np.linspace(0, 1, 8)[:, None]
    y = 5.0 + 2.0 * x[:, 0]
    free = Surface(x, y)
    floored = Surface(x, y, min_noise_std=0.4)
    assert free.noise_std < 0.05
    assert floored.noise_std >= 0.4 * 0.999
    assert floored.predict_mean(x)[1].max() > free.predict_mean(x)[1].max()


def test_length_scales_stay_above_a_tenth_of_the_range():
    rng = np.random.default_rng(3)
    x = rng.uniform(0, 1, (12, 2))
    y = rng.normal(0, 1, 12)  # pure noise: an unbounded fit would thread every point
    surface = Surface(x, y)
    scales = surface.model.kernel_.k1.k2.length_scale
    assert np.all(np.asarray(scales) >= 0.1 * 0.999)


def test_a_surface_needs_two_runs():
    with pytest.raises(ValueError, match="at least 2 points, got 1"):
        Surface(np.array([[0.5]]), np.array([1.0]))


def test_a_constant_measure_predicts_its_value():
    x = np.linspace(0, 1, 4)[:, None]
    mean, _ = Surface(x, np.full(4, 0.62)).predict(np.array([[0.2], [0.8]]))
    np.testing.assert_allclose(mean, 0.62, atol=1e-9)


def test_the_believer_shrinks_the_uncertainty_only_where_a_proposal_is():
    x = np.array([[0.0], [0.1], [0.2], [0.8], [0.9], [1.0]])
    y = np.sin(5.0 * x[:, 0])
    surface = Surface(x, y)
    gap, far = np.array([[0.5]]), np.array([[0.05]])
    before_gap, before_far = surface.predict(gap)[1][0], surface.predict(far)[1][0]
    mean_at_gap = surface.predict(gap)[0]
    clone = believed(surface, gap, mean_at_gap)
    assert before_gap > 3 * before_far  # the gap is where the surface is unsure
    assert clone.predict(gap)[1][0] < 0.5 * before_gap
    assert clone.predict(far)[1][0] == pytest.approx(before_far, rel=0.05)
    assert clone.model.kernel_ == surface.model.kernel_  # hyperparameters kept
    assert surface.predict(gap)[1][0] == pytest.approx(before_gap)  # the original unchanged


@pytest.mark.xfail(
    strict=True,
    reason="surrogate.py: on a 3x3 grid an exactly linear measure is fitted with a 0.47 "
    "length scale and a small amplitude, so between the nodes it is off by 0.04 with a "
    "posterior std of 0.07 (0.001 on a 4x4 grid); a 3-level factorial then calls any band "
    "narrower than ~0.1 'too uncertain' (found by tests/smoke/test_calibrate.py, issue 20)",
)
def test_a_linear_measure_on_a_three_level_grid_is_interpolated_between_the_nodes():
    levels = np.linspace(0, 1, 3)
    x = np.array([[a, b] for a in levels for b in levels])
    y = 0.2 + 0.606 * x[:, 1]  # a restitution read by one of the two parameters
    mean, std = Surface(x, y).predict_mean(np.array([[0.283, 0.733]]))
    assert mean[0] == pytest.approx(0.2 + 0.606 * 0.733, abs=0.005)
    assert std[0] < 0.01


STAGED_RUNS = Path(__file__).parent / "data" / "staged_gravel_friction_runs.csv"
STAGED_BOX = {"sliding_friction": (0.2, 0.9), "rolling_friction": (0.05, 0.5)}


def staged_runs() -> tuple[np.ndarray, pd.DataFrame, pd.DataFrame]:
    table = pd.read_csv(STAGED_RUNS, comment="#")
    low, high = (np.array([STAGED_BOX[n][k] for n in STAGED_BOX]) for k in (0, 1))
    unit = (table[list(STAGED_BOX)].to_numpy() - low) / (high - low)
    return unit, table, table["kind"] == "truth"


@pytest.mark.parametrize("measure", ["aor_deg", "aor_lower_deg"])
def test_the_staged_runs_predict_the_truths_own_replicates(measure):
    """Real engine runs (the staged gravel run's friction stage: 21 of 55 repeat two
    sets near its answer): fitted to the runs, the surface's mean at the truth agrees with
    the truth's five independent replicates within 2 combined standard errors. By
    maximum likelihood alone the lifting cylinder's surface took a length scale of 100
    along sliding friction and wiggles along rolling, and read 25.2 +- 1.0 deg at the
    truth, where the replicates read 31.3 +- 0.4 (z = -5.7)."""
    unit, table, truth = staged_runs()
    runs = table.loc[~truth, measure].to_numpy()
    sets = pd.DataFrame(unit[~truth]).round(6).apply(tuple, axis=1)
    spread = pd.Series(runs).groupby(sets.to_numpy()).agg(["var", "count"]).dropna()
    dof = int((spread["count"] - 1).sum())
    pooled = np.sqrt(float((spread["var"] * (spread["count"] - 1)).sum()) / dof)
    surface = Surface(unit[~truth], runs, min_noise_std=noise_floor(pooled, dof))
    mean, std = surface.predict_mean(unit[truth][:1])
    replicates = table.loc[truth, measure].to_numpy()
    standard_error = replicates.std(ddof=1) / np.sqrt(len(replicates))
    assert abs(mean[0] - replicates.mean()) < 2 * np.hypot(std[0], standard_error)
