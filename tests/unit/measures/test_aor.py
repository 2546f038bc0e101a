import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from orchestrator.errors import MeasureError
from orchestrator.io.frame import ParticleFrame
from orchestrator.measures.aor import angle_of_repose
from tests.unit.synthetic import cone_heap, flat_layer


@pytest.mark.parametrize("angle", [20.0, 30.0, 40.0])
def test_recovers_the_slope_of_a_synthetic_cone(angle):
    result = angle_of_repose(cone_heap(angle))
    assert_allclose(result.aor_deg, angle, atol=0.5)
    assert result.heap_formed
    assert result.aor_std_deg < 1.0
    assert_allclose(result.heap_height_m, 0.05, rtol=0.1)


def test_heap_radius_is_the_base_of_the_cone():
    result = angle_of_repose(cone_heap(30.0))
    assert_allclose(result.heap_radius_m, 0.05 / np.tan(np.radians(30.0)), rtol=0.15)


def test_ignores_particle_order():
    heap = cone_heap(35.0)
    order = np.random.default_rng(11).permutation(len(heap))
    shuffled = ParticleFrame.from_arrays(heap.positions[order], heap.radii[order])
    assert angle_of_repose(shuffled).aor_deg == pytest.approx(angle_of_repose(heap).aor_deg)


@settings(max_examples=15, deadline=None)
@given(
    dx=st.floats(-5.0, 5.0),
    dy=st.floats(-5.0, 5.0),
    dz=st.floats(-1.0, 1.0),
)
def test_ignores_translation(dx, dy, dz):
    heap = cone_heap(30.0, interior=6000, surface=2000)
    moved = ParticleFrame.from_arrays(heap.positions + np.array([dx, dy, dz]), heap.radii)
    assert_allclose(angle_of_repose(moved).aor_deg, angle_of_repose(heap).aor_deg, atol=1e-6)


def test_a_layer_is_no_heap_and_has_a_small_angle():
    result = angle_of_repose(flat_layer())
    assert not result.heap_formed
    assert result.aor_deg < 3.0


def test_steeper_heaps_measure_steeper():
    angles = [angle_of_repose(cone_heap(a)).aor_deg for a in (22.0, 26.0, 34.0)]
    assert angles == sorted(angles)


def test_too_few_particles_is_a_clear_error():
    heap = cone_heap(30.0)
    few = ParticleFrame.from_arrays(heap.positions[:10], heap.radii[:10])
    with pytest.raises(MeasureError, match="at least 30 particles, the frame has 10"):
        angle_of_repose(few)


def test_crest_and_toe_fractions_are_checked():
    with pytest.raises(MeasureError, match="crest_fraction"):
        angle_of_repose(cone_heap(30.0), crest_fraction=0.6, toe_fraction=0.5)
