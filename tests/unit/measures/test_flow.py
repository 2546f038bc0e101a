import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from orchestrator.errors import MeasureError
from orchestrator.io.frame import ParticleFrame
from orchestrator.measures.density import particle_masses
from orchestrator.measures.flow import crossing_time, discharge
from orchestrator.measures.masses import Box, opening_blocked, tally_regions
from tests.unit.synthetic_flow import discharge_series


@pytest.mark.parametrize("rate", [0.05, 0.3, 2.0])
def test_steady_rate_of_a_constant_flow_with_a_trickling_tail(rate):
    time, passed = discharge_series(rate, 1.0, tail=0.1)
    result = discharge(time, passed, initial_mass=1.5)
    assert result.flowed
    assert_allclose(result.mass_flow_rate_kg_s, rate, rtol=1e-6)
    assert_allclose(result.discharged_kg, 1.0, rtol=1e-4)
    assert_allclose(result.discharged_fraction, 1.0 / 1.5, rtol=1e-4)


def test_discharge_time_is_when_95_percent_of_the_final_mass_has_passed():
    rate, start = 0.5, 0.02
    time, passed = discharge_series(rate, 1.0, tail=0.01, start=start, dt=0.001)
    result = discharge(time, passed, initial_mass=1.0)
    assert_allclose(result.discharge_time_s, start + 0.95 / rate, atol=2e-3)
    assert result.steady_window_s[0] == pytest.approx(start + 0.2 / rate, abs=2e-3)
    assert result.steady_window_s[1] == pytest.approx(start + 0.8 / rate, abs=2e-3)


def test_the_trickle_does_not_move_the_discharge_time():
    short, _ = discharge_series(0.5, 1.0, tail=0.02, dt=0.001)
    quick = discharge(short, _, initial_mass=1.0).discharge_time_s
    time, passed = discharge_series(0.5, 1.0, tail=0.02, dt=0.001)
    long_time = np.r_[time, time[-1] + np.arange(1, 2000) * 0.001]
    long_mass = np.r_[passed, np.full(1999, passed[-1])]
    assert discharge(long_time, long_mass, initial_mass=1.0).discharge_time_s == pytest.approx(
        quick
    )


def test_a_blocked_opening_is_a_measure_not_an_error():
    time, passed = discharge_series(0.5, 0.2)
    result = discharge(time, passed, initial_mass=1.0, blocked=True)
    assert not result.flowed
    assert result.mass_flow_rate_kg_s == 0.0
    assert math.isnan(result.discharge_time_s)
    assert_allclose(result.discharged_kg, 0.2, rtol=1e-4)


def test_almost_nothing_passed_means_no_flow():
    time = np.linspace(0, 1, 50)
    result = discharge(time, np.full(50, 1e-4), initial_mass=1.0)
    assert not result.flowed


def test_few_samples_fall_back_to_the_crossing_times():
    result = discharge(np.array([0.0, 1.0, 2.0]), np.array([0.0, 1.0, 2.0]), initial_mass=2.0)
    assert_allclose(result.mass_flow_rate_kg_s, 1.0)


def test_crossing_time_interpolates_between_samples():
    assert crossing_time(np.array([0.0, 1.0]), np.array([0.0, 2.0]), 0.5) == pytest.approx(0.25)
    assert math.isnan(crossing_time(np.array([0.0, 1.0]), np.array([0.0, 2.0]), 3.0))


@pytest.mark.parametrize(
    ("time", "mass", "match"),
    [
        ([0.0, 1.0], [0.0, 1.0], "at least 3 samples"),
        ([0.0, 1.0, 1.0], [0.0, 1.0, 2.0], "strictly increasing"),
        ([0.0, 1.0, 2.0], [0.0, 1.0], "equal length"),
    ],
)
def test_bad_series_are_clear_errors(time, mass, match):
    with pytest.raises(MeasureError, match=match):
        discharge(np.array(time), np.array(mass), initial_mass=1.0)


def grid_frame(points, mass=0.01):
    positions = np.asarray(points, dtype=float)
    return ParticleFrame.from_arrays(positions, 0.001, masses=np.full(len(positions), mass))


def test_tally_counts_each_particle_once_and_keeps_the_rest_apart():
    frame = grid_frame([[0.5, 0.5, 0.5], [0.5, 0.5, 1.5], [0.5, 0.5, 1.0], [5.0, 5.0, 5.0]])
    lower = Box((0, 1), (0, 1), (0, 1))
    upper = Box((0, 1), (0, 1), (1, 2))
    tally = tally_regions(frame, {"lower": lower, "upper": upper})
    assert tally.counts == {"lower": 2, "upper": 1}
    assert tally.outside == 1
    assert tally.total_count == len(frame)
    assert_allclose(tally.masses_kg["lower"], 0.02)


def test_tally_ignores_particle_order():
    rng = np.random.default_rng(4)
    points = rng.uniform(0, 2, (200, 3))
    regions = {"a": Box((0, 1), (0, 2), (0, 2)), "b": Box((1, 2), (0, 2), (0, 2))}
    forward = tally_regions(grid_frame(points), regions)
    backward = tally_regions(grid_frame(points[::-1]), regions)
    assert forward == backward


def test_masses_need_the_mass_column():
    frame = ParticleFrame.from_arrays(np.zeros((3, 3)), 0.001)
    with pytest.raises(MeasureError, match="mass"):
        particle_masses(frame)


def test_box_bounds_must_be_ordered():
    with pytest.raises(ValueError, match=r"Box\.z"):
        Box((0, 1), (0, 1), (2, 1))


def test_an_arch_is_material_above_the_opening_with_nothing_under_it():
    above = Box((-1, 1), (-1, 1), (0, 5))
    below = Box((-1, 1), (-1, 1), (-1, 0))
    arch = grid_frame([[0.0, 0.0, 0.5], [3.0, 0.0, 0.2]])
    heap_grown_into_it = grid_frame([[0.0, 0.0, 0.5], [0.0, 0.0, -0.5]])
    drained = grid_frame([[3.0, 0.0, 0.2], [0.0, 0.0, -3.0]])
    assert opening_blocked(arch, above, below)
    assert not opening_blocked(heap_grown_into_it, above, below)
    assert not opening_blocked(drained, above, below)
