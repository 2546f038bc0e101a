import numpy as np
import pytest
from numpy.testing import assert_allclose

from orchestrator.errors import MeasureError
from orchestrator.measures.beverloo import beverloo_rate, fit_beverloo

D = 0.005
RHO = 1500.0
ORIFICES = np.array([5.0, 6.0, 7.0, 8.0, 10.0]) * D


@pytest.mark.parametrize(("coefficient", "k"), [(0.58, 1.5), (0.64, 1.0), (0.5, 2.4)])
def test_recovers_c_and_k_from_exact_rates(coefficient, k):
    rates = beverloo_rate(ORIFICES, coefficient, k, RHO, D)
    fit = fit_beverloo(ORIFICES, rates, RHO, D)
    assert_allclose(fit.discharge_coefficient, coefficient, rtol=1e-6)
    assert_allclose(fit.annulus_k, k, rtol=1e-6)
    assert_allclose(fit.residuals_kg_s, 0.0, atol=1e-10)
    assert_allclose(fit.free_exponent, 2.5, atol=1e-4)


def test_a_different_power_law_shows_in_the_free_exponent():
    rates = beverloo_rate(ORIFICES, 0.6, 1.2, RHO, D, exponent=2.0)
    fit = fit_beverloo(ORIFICES, rates, RHO, D)
    assert_allclose(fit.free_exponent, 2.0, atol=1e-3)
    assert np.abs(fit.residuals_kg_s).max() > 1e-4


def test_noisy_rates_fit_within_their_noise():
    rng = np.random.default_rng(3)
    exact = beverloo_rate(ORIFICES, 0.58, 1.5, RHO, D)
    noisy = exact * (1 + rng.normal(0, 0.01, len(exact)))
    fit = fit_beverloo(ORIFICES, noisy, RHO, D)
    assert_allclose(fit.discharge_coefficient, 0.58, rtol=0.1)
    assert_allclose(fit.annulus_k, 1.5, atol=0.3)


def test_rates_vanish_below_the_empty_annulus():
    assert beverloo_rate(np.array([1.0 * D]), 0.6, 1.5, RHO, D)[0] == 0.0


@pytest.mark.parametrize(
    ("orifices", "rates", "match"),
    [
        (ORIFICES[:2], [0.1, 0.2], "3 or more"),
        (ORIFICES[:3], [0.1, 0.0, 0.3], "positive rates"),
    ],
)
def test_bad_inputs_are_clear_errors(orifices, rates, match):
    with pytest.raises(MeasureError, match=match):
        fit_beverloo(orifices, np.array(rates), RHO, D)


def test_three_orifices_fit_c_and_k_but_leave_the_free_exponent_open():
    rates = beverloo_rate(ORIFICES[:3], 0.58, 1.5, RHO, D)
    fit = fit_beverloo(ORIFICES[:3], rates, RHO, D)
    assert_allclose(fit.discharge_coefficient, 0.58, rtol=1e-6)
    assert np.isnan(fit.free_exponent)
