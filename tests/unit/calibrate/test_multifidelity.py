"""Multi-fidelity calibration (issue 17): the co-kriged surface learns how the faithful
level follows the cheap one, and MultiFidelityGSMC spends cheap runs where they teach
the faithful surface most per cost, confirming its answer at the faithful level."""

import numpy as np
import pytest
from scipy.stats import qmc

from orchestrator.calibrate.analysis import analyse
from orchestrator.calibrate.gsmc_mf import MultiFidelityGSMC
from orchestrator.calibrate.multifidelity import MultiFidelitySurface
from orchestrator.calibrate.space import Space
from orchestrator.errors import ConfigError
from orchestrator.workflow.targets import Target
from tests.unit.analytic import SPACE, TRUTH, angle, mass

LEVELS = ["smoke", "faithful"]


def cheap_shape(x):
    return np.sin(3.0 * x[:, 0]) + x[:, 1] ** 2


def faithful_shape(x):
    return 1.5 * cheap_shape(x) + 0.3 * x[:, 0]


def two_levels(cheap_x, faithful_x, noise=0.01, seed=0):
    rng = np.random.default_rng(seed)
    cheap_y = cheap_shape(cheap_x) + noise * rng.normal(size=len(cheap_x))
    faithful_y = faithful_shape(faithful_x) + noise * rng.normal(size=len(faithful_x))
    return [(cheap_x, cheap_y), (faithful_x, faithful_y)]


@pytest.fixture(scope="module")
def cokriged():
    cheap_x = qmc.Sobol(2, scramble=True, seed=1).random(32)
    return MultiFidelitySurface(two_levels(cheap_x, cheap_x[:8]), restarts=1)


def test_the_surface_recovers_a_known_scale_factor_and_discrepancy(cokriged):
    """faithful = 1.5 cheap + 0.3 x: rho near 1.5, and the discrepancy rises by about
    0.3 across the sliding axis while it stays flat along the other."""
    assert cokriged.rho[0] == pytest.approx(1.5, abs=0.15)
    probe = np.array([[0.0, 0.5], [1.0, 0.5], [0.5, 0.0], [0.5, 1.0]])
    delta, _ = cokriged.discrepancy(probe)
    assert delta[1] - delta[0] == pytest.approx(0.3, abs=0.12)
    assert abs(delta[3] - delta[2]) < 0.12
    x = np.random.default_rng(3).random((50, 2))
    mean, std = cokriged.predict_mean(x)
    assert np.max(np.abs(mean - faithful_shape(x))) < 0.15
    assert np.all(std >= 0.0)
    new_mean, new_std = cokriged.predict(x)
    assert np.allclose(new_mean, mean)
    assert np.all(new_std >= std) and cokriged.noise_std > 0


def test_the_faithful_mean_is_surer_where_faithful_runs_are():
    """Cheap runs all over, faithful ones only in the left half: the faithful mean's
    posterior std is smaller there than in the right half, where only cheap runs are."""
    cheap_x = qmc.Sobol(2, scramble=True, seed=2).random(32)
    left = cheap_x[cheap_x[:, 0] < 0.45][:8]
    surface = MultiFidelitySurface(two_levels(cheap_x, left, noise=0.05), restarts=1)
    _, near = surface.predict_mean(left)
    right = np.column_stack([np.full(8, 0.95), np.linspace(0.05, 0.95, 8)])
    _, far = surface.predict_mean(right)
    assert np.median(near) < 0.5 * np.median(far)


def test_faithful_runs_make_the_faithful_mean_no_less_certain_than_they_alone_would():
    """Scattered cheap runs, many faithful ones at the same sets: in the joint posterior
    the faithful runs also pin the cheap term, so the faithful mean there is known at
    least about as well as a faithful-only GP knows it (the recursive posterior,
    rho^2 var_cheap + var_delta, keeps the cheap runs' scatter in it)."""
    from orchestrator.calibrate.surrogate import Surface

    x = qmc.Sobol(2, scramble=True, seed=5).random(16)
    levels = two_levels(x, x, noise=0.3, seed=5)
    surface = MultiFidelitySurface(levels, restarts=1)
    alone = Surface(*levels[1], restarts=1)
    _, joint_std = surface.predict_mean(x)
    _, alone_std = alone.predict_mean(x)
    recursive = np.sqrt(
        surface.rho[0] ** 2 * surface.discrepancy(x, 0)[1] ** 2 + surface.discrepancy(x, 1)[1] ** 2
    )
    assert np.median(joint_std) <= 1.1 * np.median(alone_std)
    assert np.median(joint_std) < np.median(recursive)


def test_the_one_judge_and_the_acquisition_take_the_surface_as_they_take_a_surface(cokriged):
    space = Space.of({"a": (0.0, 1.0), "b": (0.0, 1.0)})
    x = np.array([[0.6, 0.4]])
    target = Target(value=float(faithful_shape(x)[0]), error=0.2)
    found = analyse(space, {"y": cokriged.predict_mean}, {"y": target}, samples=256)
    assert found.probability > 0.5
    believed = cokriged.believed(x, cokriged.predict(x)[0])
    assert believed.predict_mean(x)[1][0] < cokriged.predict_mean(x)[1][0]


# --- the calibrator --------------------------------------------------------------------
def targets():
    return {
        "aor_deg": Target(value=angle(TRUTH), error=0.7),
        "mass_kg": Target(value=mass(TRUTH), error=0.15),
    }


def smoke_measures(p):
    """A cheap deck that lies below the faithful one and more so with sliding friction."""
    return {"aor_deg": 0.8 * angle(p) - 1.0 - 2.0 * p["sliding_friction"], "mass_kg": mass(p) - 0.2}


def faithful_measures(p):
    return {"aor_deg": angle(p), "mass_kg": mass(p)}


def run(cal, noise=0.02, seed=0):
    rng = np.random.default_rng(seed)
    while not cal.done:
        asked = cal.ask()
        if not asked:
            break
        assert len(cal.asked_levels) == len(asked)
        for params, level in zip(asked, cal.asked_levels, strict=True):
            model = smoke_measures if level == "smoke" else faithful_measures
            values = {k: v + noise * rng.normal() for k, v in model(params).items()}
            cal.tell(params, values, level=level)
    return cal.result()


@pytest.fixture(scope="module")
def calibrated():
    cal = MultiFidelityGSMC(
        SPACE,
        targets(),
        levels=LEVELS,
        costs=[1.0, 10.0],
        budget_cost=12,
        batch=2,
        seed=0,
        restarts=0,
    )
    return cal, run(cal)


def test_a_small_calibration_ends_with_the_faithful_answer_in_band(calibrated):
    cal, result = calibrated
    faithful = faithful_measures(result.parameters)
    assert all(abs(faithful[n] - t.value) <= t.error for n, t in targets().items())
    assert result.extra["cost"] <= 12 + 1.0
    assert set(result.extra["runs_per_level"]) == set(LEVELS)
    assert result.extra["runs_per_level"]["smoke"] > result.extra["runs_per_level"]["faithful"]
    assert set(result.extra["rho"]) == set(targets())
    costs = [row["cost"] for row in cal.history]
    assert costs == sorted(costs)


def test_the_faithful_level_is_chosen_after_the_start_and_at_the_answer(calibrated):
    cal, result = calibrated
    top = LEVELS.index("faithful")
    start = sum(cal.initial_sizes)
    later = cal.observation_levels[start:]
    assert top in later
    answer = cal.space.to_unit([result.parameters])[0]
    faithful = [
        o.params for o, k in zip(cal.observations, cal.observation_levels, strict=True) if k == top
    ]
    distance = np.linalg.norm(cal.space.to_unit(faithful) - answer, axis=1)
    if "faithful run lies within" in result.stop_reason:
        assert distance.min() <= cal.confirm


def level_chosen(cheap_cost, cheap_everywhere):
    """The level chosen at (0.9, 0.5) with faithful runs only in the left half, and
    cheap runs there too or all over the box."""
    cal = MultiFidelityGSMC(
        SPACE, targets(), levels=LEVELS, costs=[cheap_cost, 20.0], seed=0, restarts=0
    )
    design = qmc.Sobol(2, scramble=True, seed=4).random(16)
    left = design[design[:, 0] < 0.5]
    for params in cal.space.from_unit(design if cheap_everywhere else left):
        cal.tell(params, smoke_measures(params), level="smoke")
    for params in cal.space.from_unit(left[:5]):
        cal.tell(params, faithful_measures(params), level="faithful")
    x = np.array([0.9, 0.5])
    assert all(g >= 0 for g in cal.variance_reduction(x))
    return LEVELS[cal.choose_level(x)]


def test_the_cheap_level_is_chosen_where_it_is_much_cheaper_and_informative():
    """No run of either level on the right: there the faithful mean's uncertainty is
    mostly the cheap surface's, and a cheap run costs a twentieth."""
    assert level_chosen(1.0, cheap_everywhere=False) == "smoke"


def test_the_faithful_level_is_chosen_where_the_cheap_one_is_already_known():
    """Cheap runs all over (exact), faithful ones only on the left: on the right only
    the discrepancy is unknown, which only a faithful run teaches."""
    assert level_chosen(1.0, cheap_everywhere=True) == "faithful"


def test_tell_refuses_an_unknown_or_missing_level_naming_it_and_the_allowed():
    cal = MultiFidelityGSMC(SPACE, targets(), levels=LEVELS, costs=[1.0, 20.0])
    with pytest.raises(ConfigError, match=r"'coarse'.*smoke, faithful") as info:
        cal.tell(dict(TRUTH), faithful_measures(TRUTH), level="coarse")
    assert info.value.field == "level"
    with pytest.raises(ConfigError, match="level=None"):
        cal.tell(dict(TRUTH), faithful_measures(TRUTH))
    assert cal.runs == 0


def test_levels_and_costs_must_be_well_formed():
    with pytest.raises(ConfigError, match="two distinct"):
        MultiFidelityGSMC(SPACE, targets(), levels=["only"], costs=[1.0])
    with pytest.raises(ConfigError, match="positive cost") as info:
        MultiFidelityGSMC(SPACE, targets(), levels=LEVELS, costs=[0.0, 1.0])
    assert info.value.field == "calibration.fidelities"
    with pytest.raises(ConfigError, match="faithful") as info:
        MultiFidelityGSMC(SPACE, targets(), levels=LEVELS, costs={"smoke": 1.0})
    assert info.value.field == "calibration.fidelities.faithful.cost"


def test_measured_costs_replace_the_given_ones_and_the_start_is_nested():
    cal = MultiFidelityGSMC(SPACE, targets(), levels=LEVELS, costs=[1.0, 20.0], seed=0)
    asked = cal.ask()
    by_level = {
        n: [p for p, lv in zip(asked, cal.asked_levels, strict=True) if lv == n] for n in LEVELS
    }
    assert len(by_level["smoke"]) == cal.initial_sizes[0] > len(by_level["faithful"]) >= 3
    assert all(p in by_level["smoke"] for p in by_level["faithful"])
    for params, level in zip(asked, cal.asked_levels, strict=True):
        cost = 2.0 if level == "smoke" else 40.0 / 2
        model = smoke_measures if level == "smoke" else faithful_measures
        cal.tell(params, model(params), level=level, cost=cost)
    assert cal.relative_costs() == pytest.approx([0.1, 1.0])
    runs = cal.runs_per_level()
    assert cal.spent_cost == pytest.approx(0.1 * runs["smoke"] + runs["faithful"])
