import numpy as np
import pytest
from numpy.testing import assert_allclose

from orchestrator.errors import MeasureError
from orchestrator.measures.restitution import rebound
from tests.unit.synthetic import impact_series

G = 9.81


@pytest.mark.parametrize("e", [0.3, 0.5, 0.8])
def test_kinematic_restitution_is_the_speed_ratio_at_touch(e):
    s = impact_series(e)
    result = rebound(s["time"], s["gap"], s["velocity"], gravity=G)
    assert_allclose(result.impact_velocity_m_s, np.sqrt(2 * G * 0.05), rtol=1e-9)
    assert_allclose(result.restitution_kinematic, e, rtol=1e-6)
    assert result.rebounded


@pytest.mark.parametrize("interval", [1e-5, 2e-4, 5e-4])
def test_the_sampling_interval_does_not_matter_for_free_flight(interval):
    s = impact_series(0.6, interval=interval, contact_time=1.2e-3)
    result = rebound(s["time"], s["gap"], s["velocity"], gravity=G)
    assert_allclose(result.restitution_kinematic, 0.6, rtol=1e-6)
    assert_allclose(result.contact_time_s, 1.2e-3, atol=interval)


def test_the_gravity_impulse_during_the_contact_is_added_back():
    s = impact_series(0.5, contact_time=2e-3, interval=1e-5)
    result = rebound(s["time"], s["gap"], s["velocity"], gravity=G)
    impact = np.sqrt(2 * G * 0.05)
    assert_allclose(result.restitution, 0.5 + G * 2e-3 / impact, rtol=1e-3)


def test_two_particles_in_free_fall_need_no_correction():
    s = impact_series(0.4, gravity=0.0)
    result = rebound(s["time"], s["gap"], s["velocity"], gravity=0.0)
    assert_allclose(result.restitution, 0.4, rtol=1e-9)
    assert result.restitution == result.restitution_kinematic


def test_a_particle_that_stays_in_contact_did_not_rebound():
    s = impact_series(0.5)
    stuck = s["gap"].copy()
    stuck[np.argmax(stuck <= 0) :] = -1e-6
    result = rebound(s["time"], stuck, s["velocity"], gravity=G)
    assert not result.rebounded
    assert result.restitution == 0.0


def test_series_without_a_free_approach_are_refused():
    s = impact_series(0.5)
    with pytest.raises(MeasureError, match="never closes"):
        rebound(s["time"], np.abs(s["gap"]) + 1e-3, s["velocity"], gravity=G)
    with pytest.raises(MeasureError, match="starts in contact"):
        rebound(s["time"], np.full_like(s["gap"], -1e-6), s["velocity"], gravity=G)
    with pytest.raises(MeasureError, match="do not approach"):
        rebound(s["time"], s["gap"], np.abs(s["velocity"]), gravity=G)
