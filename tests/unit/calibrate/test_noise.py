"""Noise that is learned (issue 16, items 1 and 6): repeats are observations, their
pooled scatter floors the surfaces' noise, ``repeats`` reaches GSMC from the Python API
and the workflow, the seed spread is reported, and scatter beyond a band is advised on."""

import numpy as np
import pytest

from orchestrator.calibrate.advice import repeats_needed
from orchestrator.calibrate.factorial import Factorial
from orchestrator.calibrate.from_workflow import make_calibrator
from orchestrator.calibrate.gsmc import GSMC
from orchestrator.calibrate.surrogate import Surface, noise_floor
from orchestrator.workflow.load import load_workflow
from orchestrator.workflow.targets import Target
from tests.unit.analytic import SPACE, TRUTH, angle, mass


def crossing(aor=0.5, mass_error=0.1):
    return {
        "aor_deg": Target(value=angle(TRUTH), error=aor),
        "mass_kg": Target(value=mass(TRUTH), error=mass_error),
    }


def test_repeats_enter_the_surfaces_one_by_one_and_their_scatter_is_pooled():
    rng = np.random.default_rng(4)
    cal = Factorial(SPACE, crossing(), levels=3)
    sds = []
    for k, p in enumerate(cal.ask()):
        n = 2 + k % 3  # 2, 3 or 4 repeats
        draws = angle(p) + 0.3 * rng.standard_normal(n)
        sds.append((np.var(draws, ddof=1), n - 1))
        for value in draws:
            cal.tell(p, {"aor_deg": value, "mass_kg": mass(p)})
    _, y = cal.measure_runs("aor_deg")
    assert len(y) == cal.runs == sum(2 + k % 3 for k in range(9))
    pooled, dof = cal.repeat_scatter("aor_deg")
    assert dof == sum(d for _, d in sds)
    assert pooled == pytest.approx(np.sqrt(sum(v * d for v, d in sds) / dof))
    assert cal.surfaces()["aor_deg"].model.X_train_.shape[0] == len(y)


def test_the_noise_term_cannot_fall_below_the_measured_scatter():
    """Eight points on a smooth line with 0.5 of scatter: fitted freely, a GP may thread
    them (noise near 0); floored by the repeats' bound, it may not."""
    rng = np.random.default_rng(1)
    x = np.linspace(0, 1, 8)[:, None]
    y = 3.0 * x[:, 0] + 0.5 * rng.standard_normal(8)
    floor = noise_floor(0.5, 30)
    assert 0.3 < floor < 0.5  # the lower 95 % bound of a std measured with 30 dof
    surface = Surface(x, y, min_noise_std=floor)
    assert surface.noise_std >= floor * 0.999
    _, std = surface.predict_mean(x)
    assert (std < surface.predict(x)[1]).all()  # the scatter is taken out
    assert noise_floor(0.5, 0) == 0.0


def test_gsmc_runs_every_set_repeats_times():
    rng = np.random.default_rng(0)
    cal = GSMC(SPACE, crossing(), budget=16, batch=2, repeats=2, seed=0)
    while not cal.done:
        asked = cal.ask()
        if not asked:
            break
        for p in asked:
            cal.tell(p, {"aor_deg": angle(p) + 0.2 * rng.normal(), "mass_kg": mass(p)})
    assert cal.runs == 16
    assert all(len(group) % 2 == 0 for group in cal.grouped().values())
    result = cal.result()
    spread = result.extra["seed_spread"]["aor_deg"]
    assert spread["source"] == "repeats" and spread["dof"] >= 8
    assert spread["std"] == pytest.approx(0.2, rel=0.5)
    assert result.extra["seed_spread"]["mass_kg"]["std"] < 1e-9


def test_the_workflow_repeats_and_levels_reach_the_calibrator():
    workflow = load_workflow(
        {
            "schema_version": 1,
            "name": "noise",
            "material": {
                "radius": 0.0025,
                "density": 2500,
                "youngs_modulus": 5e6,
                "poisson_ratio": 0.3,
            },
            "parameters": {"sliding_friction": {"low": 0.1, "high": 0.9}},
            "experiments": [
                {"kind": "lifting_cylinder", "targets": {"aor_deg": {"value": 25, "error": 1}}}
            ],
            "calibration": {
                "method": "gsmc",
                "repeats": 3,
                "confidence": 0.95,
                "region_level": 0.6,
            },
        }
    )
    cal = make_calibrator(workflow)
    assert (cal.repeats, cal.confidence, cal.level) == (3, 0.95, 0.6)


def test_scatter_wider_than_a_band_is_advised_with_the_repeats_it_needs():
    assert repeats_needed(1.0, 1.0) == 4  # (1.96 * 1 / 1)^2 = 3.84
    assert repeats_needed(2.0, 1.0) == 16
    rng = np.random.default_rng(2)
    cal = Factorial(SPACE, crossing(aor=0.5), levels=4)
    for p in cal.ask():
        for _ in range(2):
            cal.tell(p, {"aor_deg": angle(p) + 0.8 * rng.normal(), "mass_kg": mass(p)})
    result = cal.result()
    sigma = result.extra["seed_spread"]["aor_deg"]["std"]
    assert sigma > 0.5
    n = repeats_needed(sigma, 0.5)
    assert f"about {n} repeats per set" in result.analysis.advice
    assert "aor_deg scatters" in result.analysis.advice
    assert "mass_kg scatters" not in result.analysis.advice
