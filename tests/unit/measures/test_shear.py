import numpy as np
import pytest
from numpy.testing import assert_allclose

from orchestrator.errors import MeasureError
from orchestrator.measures.shear import shear_test, yield_locus
from tests.unit.synthetic import shear_curve

WINDOW = 0.05 * 0.0075


def measure(curve, smoothing=WINDOW):
    return shear_test(
        curve["shear"], curve["tau"], curve["normal"], curve["lid"], smoothing=smoothing
    )


def test_peak_residual_normal_stress_and_dilatancy_of_a_known_curve():
    result = measure(shear_curve(2000.0, 1500.0, 2500.0), smoothing=1e-5)
    assert_allclose(result.peak_shear_stress_pa, 2000.0, rtol=0.01)
    assert_allclose(result.residual_shear_stress_pa, 1500.0)
    assert_allclose(result.normal_stress_pa, 2500.0)
    assert_allclose(result.dilatancy_m, 2e-4)
    assert_allclose(result.peak_displacement_m, 0.003, atol=5e-5)


def test_smoothing_keeps_contact_noise_from_inflating_the_peak():
    noisy = measure(shear_curve(2000.0, 1500.0, 2500.0, noise=150.0))
    raw = measure(shear_curve(2000.0, 1500.0, 2500.0, noise=150.0), smoothing=1e-9)
    assert abs(noisy.peak_shear_stress_pa - 2000.0) < abs(raw.peak_shear_stress_pa - 2000.0)
    assert_allclose(noisy.peak_shear_stress_pa, 2000.0, rtol=0.05)


def test_the_yield_locus_through_points_on_a_line_gives_its_angle_and_intercept():
    sigma = np.array([1000.0, 2000.0, 3000.0, 4500.0])
    tau = 250.0 + sigma * np.tan(np.radians(35.0))
    locus = yield_locus(sigma, tau)
    assert_allclose(locus.friction_angle_deg, 35.0)
    assert_allclose(locus.cohesion_pa, 250.0, atol=1e-9)


def test_the_yield_locus_ignores_the_order_of_the_tests():
    sigma = np.array([1000.0, 2000.0, 3000.0])
    tau = np.array([700.0, 1300.0, 2000.0])
    order = [2, 0, 1]
    shuffled, ordered = yield_locus(sigma[order], tau[order]), yield_locus(sigma, tau)
    assert_allclose(shuffled.friction_angle_deg, ordered.friction_angle_deg)
    assert_allclose(shuffled.cohesion_pa, ordered.cohesion_pa)


def test_too_few_or_equal_normal_stresses_are_refused():
    with pytest.raises(MeasureError, match="at least two"):
        yield_locus([1000.0], [600.0])
    with pytest.raises(MeasureError, match="must differ"):
        yield_locus([1000.0, 1000.0], [600.0, 700.0])
    curve = shear_curve(2000.0, 1500.0, 2500.0)
    with pytest.raises(MeasureError, match="does not increase"):
        shear_test(
            curve["shear"][::-1], curve["tau"], curve["normal"], curve["lid"], smoothing=WINDOW
        )
