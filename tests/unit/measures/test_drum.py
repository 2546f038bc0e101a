"""The rotating-drum measures on synthetic beds of known surface angle."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from orchestrator.errors import MeasureError
from orchestrator.io.frame import ParticleFrame
from orchestrator.measures.drum import (
    angular_velocity_for_froude,
    dynamic_angle_of_repose,
    froude_number,
)
from tests.unit.synthetic import drum_bed


@pytest.mark.parametrize("angle", [15.0, 30.0, 40.0, 50.0])
def test_a_straight_surface_gives_its_angle(angle):
    result = dynamic_angle_of_repose([drum_bed(angle)])
    assert_allclose(result.dynamic_aor_deg, angle, atol=1.0)
    assert result.dynamic_aor_std_deg < 1.5


def test_frames_are_averaged_and_their_spread_reported():
    frames = [drum_bed(30.0, seed=1), drum_bed(40.0, seed=2)]
    result = dynamic_angle_of_repose(frames, slices=4)
    assert_allclose(result.frame_angles_deg, [30.0, 40.0], atol=1.0)
    assert_allclose(result.dynamic_aor_deg, 35.0, atol=1.0)
    assert_allclose(result.dynamic_aor_std_deg, np.std([30.0] * 4 + [40.0] * 4, ddof=1), atol=1.0)
    assert result.sample_angles_deg.shape == (2, 4)


def test_the_angle_ignores_particle_order_translation_and_the_direction_of_rotation():
    frame = drum_bed(35.0)
    base = dynamic_angle_of_repose([frame]).dynamic_aor_deg
    order = np.random.default_rng(0).permutation(len(frame))
    shuffled = ParticleFrame.from_arrays(frame.positions[order], frame.radii[order])
    moved = ParticleFrame.from_arrays(frame.positions + np.array([0.3, -0.2, 1.5]), frame.radii)
    mirrored = ParticleFrame.from_arrays(frame.positions * [-1.0, 1.0, 1.0], frame.radii)
    for other in (shuffled, moved):
        assert_allclose(dynamic_angle_of_repose([other]).dynamic_aor_deg, base, atol=1e-9)
    # the bins start at the other wall: the same angle within the binning
    assert_allclose(dynamic_angle_of_repose([mirrored]).dynamic_aor_deg, base, atol=1.0)


def test_the_bent_ends_of_the_surface_are_left_out():
    """A surface bent up at the walls (cascading-like) still gives its central angle."""
    frame = drum_bed(30.0, points=40000)
    x, z = frame.positions[:, 0], frame.positions[:, 2]
    width = np.ptp(x)
    edge = np.abs(x - x.mean()) > 0.4 * width
    bent = frame.positions.copy()
    bent[:, 2] = np.where(edge, z - 0.5 * (np.abs(x - x.mean()) - 0.4 * width), z)
    result = dynamic_angle_of_repose([ParticleFrame.from_arrays(bent, frame.radii)])
    assert_allclose(result.dynamic_aor_deg, 30.0, atol=1.5)


def test_too_few_particles_or_frames_is_an_error():
    with pytest.raises(MeasureError, match="at least one frame"):
        dynamic_angle_of_repose([])
    few = ParticleFrame.from_arrays(np.zeros((5, 3)), 0.001)
    with pytest.raises(MeasureError, match="at least 30 particles"):
        dynamic_angle_of_repose([few])
    with pytest.raises(MeasureError, match="edge_fraction"):
        dynamic_angle_of_repose([drum_bed(30.0)], edge_fraction=0.5)


def test_froude_number_and_its_inverse():
    assert_allclose(froude_number(1.0, 0.981, 9.81), 0.1)
    assert_allclose(froude_number(2 * math.pi / 6.0, 0.05), (2 * math.pi / 6.0) ** 2 * 0.05 / 9.81)
    w = angular_velocity_for_froude(3e-3, 0.07)
    assert_allclose(froude_number(w, 0.07), 3e-3)
