"""The drained (cone-test) angle on synthetic craters of known slope."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from orchestrator.errors import MeasureError
from orchestrator.io.frame import ParticleFrame
from orchestrator.measures.drained import drained_angle
from tests.unit.synthetic import crater_bed

RIG = {"wall_radius": 0.05, "orifice_radius": 0.02}


@pytest.mark.parametrize("angle", [25.0, 35.0, 45.0, 55.0])
def test_a_straight_crater_gives_its_slope(angle):
    result = drained_angle(crater_bed(angle, fill_height=0.08), **RIG)
    assert_allclose(result.drained_aor_deg, angle, atol=1.0)
    assert result.drained_aor_std_deg < 1.0
    assert len(result.sector_angles_deg) == 8


def test_the_heights_are_those_at_the_wall_and_at_the_orifice_edge():
    result = drained_angle(crater_bed(40.0, fill_height=0.08), **RIG)
    slope = np.tan(np.radians(40.0))
    # wall ring at 1-2 diameters from the wall, orifice ring the first diameter out
    assert 0.005 + (0.035 - 0.0225) * slope < result.wall_height_m
    assert result.wall_height_m < 0.005 + (0.045 - 0.0225) * slope + 0.001
    assert 0.005 <= result.orifice_height_m < 0.005 + 0.005 * slope + 0.001


def test_the_layer_held_up_by_the_wall_is_not_the_slope():
    frame = crater_bed(35.0, fill_height=0.08)
    assert_allclose(drained_angle(frame, **RIG).drained_aor_deg, 35.0, atol=1.0)
    assert drained_angle(frame, **RIG, wall_gap=0.0).drained_aor_deg > 60.0


def test_a_bare_base_at_the_orifice_counts_as_height_zero_at_the_edge():
    frame = crater_bed(35.0, fill_height=0.08, wall_column=False)
    rho = np.hypot(frame.positions[:, 0], frame.positions[:, 1])
    cleared = frame.positions[rho > 0.0275]
    result = drained_angle(ParticleFrame.from_arrays(cleared, 0.0025), **RIG)
    assert result.orifice_height_m == 0.0
    # from height 0 at r = 0.02 to the wall ring (0.040-0.045 m) on the 35 deg line
    low, high = (
        np.degrees(np.arctan((0.005 + (r - 0.0225) * np.tan(np.radians(35))) / (r - 0.02)))
        for r in (0.045, 0.040)
    )
    assert low - 0.5 < result.drained_aor_deg < high + 0.5


def test_the_angle_ignores_particle_order_and_follows_the_centre():
    frame = crater_bed(40.0, fill_height=0.08)
    base = drained_angle(frame, **RIG)
    order = np.random.default_rng(2).permutation(len(frame))
    shuffled = ParticleFrame.from_arrays(frame.positions[order], frame.radii[order])
    assert_allclose(drained_angle(shuffled, **RIG).drained_aor_deg, base.drained_aor_deg)
    moved = ParticleFrame.from_arrays(frame.positions + np.array([0.4, -0.1, 0.0]), frame.radii)
    result = drained_angle(moved, **RIG, center=(0.4, -0.1))
    assert_allclose(result.drained_aor_deg, base.drained_aor_deg, atol=0.5)


def test_an_empty_cylinder_or_a_bad_rig_is_an_error():
    below = ParticleFrame.from_arrays(np.full((40, 3), -0.01), 0.0025)
    with pytest.raises(MeasureError, match="drained empty"):
        drained_angle(below, **RIG)
    with pytest.raises(MeasureError, match="orifice_radius < wall_radius"):
        drained_angle(crater_bed(30.0), wall_radius=0.02, orifice_radius=0.03)
