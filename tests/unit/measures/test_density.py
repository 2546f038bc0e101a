import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from orchestrator.errors import MeasureError
from orchestrator.io.frame import ParticleFrame
from orchestrator.measures.density import container_fill, core_packing_fraction, inset
from tests.unit.synthetic import cubic_lattice

RADIUS = 0.002
SIMPLE_CUBIC = math.pi / 6


def lattice_and_box(counts=(6, 5, 4), origin=(0.0, 0.0, 0.0)):
    frame = cubic_lattice(RADIUS, counts, origin)
    size = [2 * RADIUS * c for c in counts]
    box = tuple(v for k in range(3) for v in (origin[k], origin[k] + size[k]))
    return frame, box


def test_a_simple_cubic_lattice_fills_its_box_to_pi_over_six():
    frame, box = lattice_and_box()
    fill = container_fill(frame, box, density=2000.0)
    assert_allclose(fill.packing_fraction, SIMPLE_CUBIC)
    assert_allclose(fill.bulk_density_kg_m3, 2000.0 * SIMPLE_CUBIC)
    assert fill.particles == 6 * 5 * 4


def test_masses_in_the_frame_take_precedence_over_the_density():
    frame, box = lattice_and_box()
    heavy = ParticleFrame.from_arrays(
        frame.positions, frame.radii, masses=np.full(len(frame), 1.0e-3)
    )
    fill = container_fill(heavy, box, density=1.0)
    volume = np.prod([box[1] - box[0], box[3] - box[2], box[5] - box[4]])
    assert_allclose(fill.bulk_density_kg_m3, len(frame) * 1.0e-3 / volume)


def test_particles_above_the_rim_are_not_weighed():
    frame, box = lattice_and_box(counts=(4, 4, 6))
    rim = box[5] - 2 * 2 * RADIUS  # two layers stick out
    fill = container_fill(frame, (*box[:5], rim), density=1000.0)
    assert fill.particles == 4 * 4 * 4
    assert_allclose(fill.packing_fraction, SIMPLE_CUBIC)


def test_ignores_particle_order_and_horizontal_translation():
    frame, box = lattice_and_box()
    reference = container_fill(frame, box, density=1500.0)
    order = np.random.default_rng(7).permutation(len(frame))
    shift = np.array([0.31, -0.12, 0.0])
    moved = ParticleFrame.from_arrays(frame.positions[order] + shift, frame.radii[order])
    moved_box = (box[0] + 0.31, box[1] + 0.31, box[2] - 0.12, box[3] - 0.12, box[4], box[5])
    result = container_fill(moved, moved_box, density=1500.0)
    assert_allclose(result.packing_fraction, reference.packing_fraction)
    assert result.particles == reference.particles


def test_core_fraction_of_whole_lattice_cells_is_pi_over_six():
    frame, box = lattice_and_box(counts=(8, 8, 8))
    core = inset(box, 2 * RADIUS, 2 * RADIUS, 2 * RADIUS)
    assert_allclose(core_packing_fraction(frame, core), SIMPLE_CUBIC, rtol=0.01)


def test_core_fraction_cuts_spheres_at_the_box_faces():
    # A box half a radius wide around a sphere's centre lies wholly inside that sphere.
    frame, _ = lattice_and_box(counts=(3, 3, 3))
    centre = frame.positions[13]
    small = tuple(v for c in centre for v in (c - RADIUS / 4, c + RADIUS / 4))
    assert core_packing_fraction(frame, small) == pytest.approx(1.0)


def test_an_empty_container_is_an_error():
    frame, _ = lattice_and_box()
    with pytest.raises(MeasureError, match="no particle centre"):
        container_fill(frame, (1.0, 2.0, 1.0, 2.0, 1.0, 2.0), density=1000.0)
    with pytest.raises(MeasureError, match="no volume"):
        container_fill(frame, (0.0, 0.0, 0.0, 1.0, 0.0, 1.0), density=1000.0)


def test_core_fraction_of_mixed_sizes_counts_every_sphere_a_point_is_in():
    # Large spheres overlapping small ones: a point outside its nearest centre's small
    # sphere may still lie in a farther large one. Brute force over all spheres, on
    # 200000 random points (its own sampling sd ~0.001).
    rng = np.random.default_rng(7)
    centres = rng.uniform(0.0, 0.02, (60, 3))
    radii = np.where(np.arange(60) % 3 == 0, 0.004, 0.001)
    frame = ParticleFrame.from_arrays(centres, radii)
    core = (0.004, 0.016, 0.004, 0.016, 0.004, 0.016)
    points = rng.uniform(0.004, 0.016, (200_000, 3))
    inside = np.zeros(len(points), dtype=bool)
    for centre, radius in zip(centres, radii, strict=True):
        inside |= np.linalg.norm(points - centre, axis=1) < radius
    expected = float(inside.mean())
    assert 0.2 < expected < 0.9
    assert core_packing_fraction(frame, core) == pytest.approx(expected, abs=0.005)
    nearest_only = core_packing_fraction(frame, core, neighbours=1)
    assert nearest_only < expected - 0.05
