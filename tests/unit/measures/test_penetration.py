import numpy as np
import pytest
from numpy.testing import assert_allclose

from orchestrator.errors import MeasureError
from orchestrator.measures.penetration import penetration_curve
from tests.unit.synthetic import penetration_series


def test_forces_at_stated_depths_and_gradient_of_a_linear_curve():
    s = penetration_series(80.0)
    curve = penetration_curve(s["depth"], s["force"], [0.01, 0.02, 0.03], window=0.001)
    assert_allclose(curve.forces_n, [0.8, 1.6, 2.4], rtol=0.02)
    assert_allclose(curve.gradient_n_m, 80.0)
    assert_allclose(curve.max_force_n, 2.4)


def test_the_window_average_smooths_contact_noise():
    s = penetration_series(80.0)
    noisy = s["force"] + 0.3 * np.random.default_rng(4).standard_normal(len(s["force"]))
    curve = penetration_curve(s["depth"], noisy, [0.015], window=0.0025)
    assert_allclose(curve.forces_n[0], 1.2, atol=0.15)
    assert_allclose(curve.gradient_n_m, 80.0, rtol=0.1)


def test_the_curve_past_the_deepest_stated_depth_does_not_enter_the_gradient():
    s = penetration_series(80.0)
    force = np.where(s["depth"] > 0.02, 10.0, s["force"])  # the tip reaches the floor
    curve = penetration_curve(s["depth"], force, [0.01, 0.02], window=0.0002)
    assert_allclose(curve.gradient_n_m, 80.0, rtol=0.01)


def test_a_depth_the_rod_never_reached_is_an_error():
    s = penetration_series(80.0)
    with pytest.raises(MeasureError, match=r"no sample within .* of depth 0\.05"):
        penetration_curve(s["depth"], s["force"], [0.05], window=0.001)
