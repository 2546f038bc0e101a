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
    assert_allclose(result.residual_normal_stress_pa, 2500.0)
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


def rising_load_curve(angle_deg: float, sigma_start: float, sigma_end: float):
    """A cell whose plane normal stress grows linearly during the shear (upper-wall
    friction adds to the lid load) at a mobilised friction that peaks at ``angle_deg`` at
    3 mm and settles at 80 % of its tangent: the shear stress follows the normal stress."""
    curve = shear_curve(1.0, 0.8, 1.0)
    sigma = np.linspace(sigma_start, sigma_end, len(curve["shear"]))
    return curve | {"normal": sigma, "tau": np.tan(np.radians(angle_deg)) * curve["tau"] * sigma}


def test_the_peak_is_the_stress_state_of_largest_mobilised_friction():
    """Under a growing normal stress the largest shear stress comes late (at the end of the
    travel here) and over the mean normal stress reads too steep an angle; the peak is
    the shear and normal stress at the displacement where tau / sigma is largest."""
    curve = rising_load_curve(30.0, 1000.0, 2500.0)
    result = measure(curve, smoothing=1e-5)
    at = np.interp(result.peak_displacement_m, curve["shear"], curve["normal"])
    assert_allclose(result.peak_displacement_m, 0.003, atol=5e-5)
    assert_allclose(result.normal_stress_pa, at, rtol=1e-3)
    ratio = result.peak_shear_stress_pa / result.normal_stress_pa
    assert_allclose(ratio, np.tan(np.radians(30)), rtol=0.01)
    assert curve["tau"].max() > 1.1 * result.peak_shear_stress_pa  # the late maximum
    tail = curve["shear"] >= curve["shear"][-1] / 1.5
    assert_allclose(result.residual_normal_stress_pa, curve["normal"][tail].mean())


def test_cells_under_growing_loads_give_the_angle_of_their_mobilised_friction():
    cells = [
        measure(rising_load_curve(30.0, s, 2.2 * s), smoothing=1e-5)
        for s in (1000.0, 2000.0, 3000.0)
    ]
    sigma = [c.normal_stress_pa for c in cells]
    tau = [c.peak_shear_stress_pa for c in cells]
    assert_allclose(yield_locus(sigma, tau, through_origin=True).friction_angle_deg, 30.0, atol=0.3)
    assert_allclose(yield_locus(sigma, tau).friction_angle_deg, 30.0, atol=0.3)
    residual = yield_locus(
        [c.residual_normal_stress_pa for c in cells],
        [c.residual_shear_stress_pa for c in cells],
        through_origin=True,
    )
    assert_allclose(np.tan(np.radians(residual.friction_angle_deg)), 0.8 * np.tan(np.radians(30)))


def test_a_cohesionless_locus_through_the_origin_scatters_less_than_a_free_line():
    """Three cells each a few per cent off the line tau = sigma tan(35 deg): the line
    through the origin keeps the angle, the free line trades it against the intercept."""
    sigma = np.array([1500.0, 2500.0, 3500.0])
    rng = np.random.default_rng(3)
    free, origin = [], []
    for _ in range(400):
        tau = sigma * np.tan(np.radians(35.0)) * (1 + 0.04 * rng.standard_normal(3))
        free.append(yield_locus(sigma, tau).friction_angle_deg)
        origin.append(yield_locus(sigma, tau, through_origin=True).friction_angle_deg)
    assert abs(np.mean(origin) - 35.0) < 0.2
    assert np.std(origin) < 0.5 * np.std(free)
    exact = yield_locus(sigma, sigma * np.tan(np.radians(35.0)), through_origin=True)
    assert_allclose(exact.friction_angle_deg, 35.0)
    assert exact.cohesion_pa == 0.0


def test_a_locus_through_the_origin_needs_positive_normal_stresses():
    with pytest.raises(MeasureError, match="positive"):
        yield_locus([0.0, 1000.0], [0.0, 700.0], through_origin=True)
    assert_allclose(yield_locus([1000.0], [700.0], through_origin=True).cohesion_pa, 0.0)


def test_a_plane_that_loses_its_normal_stress_is_refused_with_the_value():
    """A lid that lost its sample leaves the plane unloaded: tau / sigma has no meaning."""
    curve = rising_load_curve(30.0, 1000.0, -500.0)
    with pytest.raises(MeasureError, match=r"falls to -\d+(\.\d+)? Pa"):
        measure(curve, smoothing=1e-5)
