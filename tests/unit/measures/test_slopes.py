import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from orchestrator.errors import MeasureError
from orchestrator.io.frame import ParticleFrame
from orchestrator.measures.slopes import face_angle, ridge_angle, straight_part_angle
from tests.unit.synthetic_flow import ridge_surface, slab_bed, wedge_surface

Y = (-0.02, 0.02)


def ridge(angle, **kwargs):
    return slab_bed(ridge_surface(angle, 0.0, 0.04), (-0.12, 0.12), Y, **kwargs)


def wedge(angle, fill_height=0.04, **kwargs):
    """A failure surface rising from the slot edge x = 0 to the wall x = -0.08, base z=0.05."""
    surface = wedge_surface(angle, 0.0, -0.08, fill_height)
    return slab_bed(surface, (-0.08, 0.0), Y, 0.05, **kwargs)


@pytest.mark.parametrize("angle", [20.0, 30.0, 40.0])
def test_recovers_both_flanks_of_a_synthetic_ridge(angle):
    result = ridge_angle(ridge(angle), (-0.12, 0.12), Y, 0.0)
    assert_allclose(result.angle_deg, angle, atol=1.0)
    assert len(result.face_angles_deg) == 2 * 3
    assert result.std_deg < 1.5
    assert_allclose(result.height_m, 0.04, atol=0.003)


@pytest.mark.parametrize("angle", [35.0, 50.0, 60.0])
def test_recovers_a_failure_surface_and_ignores_the_flat_fill_surface(angle):
    result = face_angle(wedge(angle, fill_height=0.03), [(0.0, -0.08)], Y, 0.05)
    assert_allclose(result.angle_deg, angle, atol=1.5)


def test_faces_on_both_sides_of_an_opening_are_averaged():
    left = wedge(45.0)
    right_positions = left.positions * np.array([-1.0, 1.0, 1.0])
    right = ParticleFrame.from_arrays(right_positions, left.radii)
    both = ParticleFrame.from_arrays(np.r_[left.positions, right.positions], 0.0025)
    result = face_angle(both, [(0.0, -0.08), (0.0, 0.08)], Y, 0.05)
    assert len(result.face_angles_deg) == 2 * 3
    assert_allclose(result.angle_deg, 45.0, atol=1.0)


def test_a_face_is_walked_from_its_toe_so_from_the_flat_end_there_is_none():
    with pytest.raises(MeasureError, match="no slope"):
        face_angle(wedge(45.0), [(-0.08, 0.0)], Y, 0.05)


def test_particles_outside_the_height_band_do_not_count():
    lower = ridge(30.0)
    upper = ParticleFrame.from_arrays(lower.positions + np.array([0.0, 0.0, 0.1]), lower.radii)
    both = ParticleFrame.from_arrays(np.r_[lower.positions, upper.positions], 0.0025)
    result = ridge_angle(both, (-0.12, 0.12), Y, 0.0, ceiling_z=0.09)
    assert_allclose(result.angle_deg, 30.0, atol=1.0)


def test_steeper_ridges_measure_steeper():
    angles = [ridge_angle(ridge(a), (-0.12, 0.12), Y, 0.0).angle_deg for a in (22, 27, 33)]
    assert angles == sorted(angles)


def test_ignores_particle_order():
    heap = ridge(30.0)
    order = np.random.default_rng(2).permutation(len(heap))
    shuffled = ParticleFrame.from_arrays(heap.positions[order], heap.radii[order])
    a = ridge_angle(heap, (-0.12, 0.12), Y, 0.0).angle_deg
    assert ridge_angle(shuffled, (-0.12, 0.12), Y, 0.0).angle_deg == pytest.approx(a)


@settings(max_examples=15, deadline=None)
@given(dx=st.floats(-1.0, 1.0), dy=st.floats(-1.0, 1.0), dz=st.floats(-1.0, 1.0))
def test_moves_with_the_rig(dx, dy, dz):
    heap = wedge(45.0)
    moved = ParticleFrame.from_arrays(heap.positions + np.array([dx, dy, dz]), heap.radii)
    here = face_angle(heap, [(0.0, -0.08)], Y, 0.05).angle_deg
    there = face_angle(moved, [(dx, dx - 0.08)], (Y[0] + dy, Y[1] + dy), 0.05 + dz).angle_deg
    assert_allclose(there, here, atol=1e-6)


def test_straight_part_needs_three_points():
    assert straight_part_angle(np.array([0.0, 1.0]), np.array([0.0, 1.0]), 0.1, 0.1) is None


def test_no_face_is_a_clear_error_naming_the_range():
    flat = slab_bed(lambda x: np.full_like(x, 0.01), (-0.05, 0.05), Y)
    with pytest.raises(MeasureError, match=r"x = -0\.05 to 0\.05 m"):
        ridge_angle(flat, (-0.05, 0.05), Y, 0.0)


def test_fractions_are_checked():
    with pytest.raises(MeasureError, match="crest_fraction"):
        ridge_angle(ridge(30.0), (-0.12, 0.12), Y, 0.0, crest_fraction=0.6, toe_fraction=0.5)
