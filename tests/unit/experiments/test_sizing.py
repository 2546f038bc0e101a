"""The rig sizing helpers (orchestrator.experiments.sizing): geometry and physics they promise."""

from __future__ import annotations

import math

import pytest
from numpy.testing import assert_allclose

from orchestrator.errors import ConfigError
from orchestrator.experiments.base import free_fall_time
from orchestrator.experiments.sizing import (
    BED_PACKING,
    CYLINDER_FILE,
    DRAIN_MARGIN_S,
    FILL_MARGIN_S,
    INSERT_PACKING,
    bed_layout,
    bed_particles,
    bed_size,
    clearance,
    cylinder_bed,
    drain_time,
    fill_time,
    insert_height,
    insertion_region,
    particles_for,
    settled_solid,
    settled_volume,
    solid_volume,
    velocity_bound,
    wall_top,
)
from orchestrator.inputs.derived import GRAVITY
from orchestrator.inputs.material import Material
from tests.unit.specs import MATERIAL, experiment_spec

RADIUS = MATERIAL["radius"]
SPHERE = 4.0 / 3.0 * math.pi * RADIUS**3
GLASS = Material.model_validate(MATERIAL)


@pytest.mark.parametrize("radius", [1e-4, 0.0025, 0.01])
def test_clearance_keeps_an_inserted_sphere_off_the_wall_but_within_a_diameter(radius):
    assert radius < clearance(radius) < 2 * radius
    assert_allclose(clearance(radius) / radius, 1.05)


def test_insertion_only_packs_looser_than_the_settled_bed():
    assert 0 < INSERT_PACKING < BED_PACKING < math.pi / (3 * math.sqrt(2))


def test_fill_time_grows_with_the_square_root_of_the_height():
    for falls in (1.0, 2.0):
        short = fill_time(0.05, falls) - FILL_MARGIN_S
        tall = fill_time(0.2, falls) - FILL_MARGIN_S
        assert_allclose(tall / short, 2.0)
    assert_allclose(fill_time(0.1) - FILL_MARGIN_S, 2 * free_fall_time(0.1))
    assert_allclose(fill_time(0.1, falls=1.0) - FILL_MARGIN_S, free_fall_time(0.1))
    assert fill_time(0.0) == FILL_MARGIN_S


def test_a_free_fall_over_the_height_lasts_sqrt_2h_over_g():
    # 1.25 m fall at g = 9.81: 0.5048 s; the fill waits twice that.
    assert_allclose(fill_time(1.25) - FILL_MARGIN_S, 2 * math.sqrt(2 * 1.25 / GRAVITY))


def test_drain_time_is_two_falls_and_its_margin():
    assert_allclose(drain_time(0.3) - DRAIN_MARGIN_S, 2 * free_fall_time(0.3))
    assert_allclose((drain_time(1.2) - DRAIN_MARGIN_S) / (drain_time(0.3) - DRAIN_MARGIN_S), 2.0)
    assert drain_time(0.0) == DRAIN_MARGIN_S


def test_velocity_bound_is_ten_impact_speeds_of_a_fall_over_the_height():
    height = 0.4
    impact = GRAVITY * free_fall_time(height)
    assert_allclose(velocity_bound(height), 10 * impact)


def test_settled_volume_and_solid_are_inverse_at_the_bed_packing():
    assert_allclose(settled_solid(settled_volume(1e-4)), 1e-4)
    assert_allclose(settled_solid(1.0), BED_PACKING)
    assert settled_volume(1e-4) > 1e-4


def test_a_bed_sized_for_n_particles_holds_their_solid_volume():
    count = 1234
    solid = solid_volume(count, GLASS)
    assert_allclose(solid, count * SPHERE)
    bed = settled_volume(solid)
    assert bed_particles(bed, GLASS) == count
    assert_allclose(settled_solid(bed), solid)


def test_bed_particles_rounds_to_the_nearest_count_and_never_to_none():
    assert bed_particles(settled_volume(10.4 * SPHERE), GLASS) == 10
    assert bed_particles(settled_volume(10.6 * SPHERE), GLASS) == 11
    assert bed_particles(1e-12, GLASS) == 1


def test_particles_for_rounds_up_so_that_the_solid_is_made_up():
    solid = 10.2 * SPHERE
    count = particles_for(solid, GLASS)
    assert count == 11
    assert count * SPHERE >= solid > (count - 1) * SPHERE


def test_the_insertion_region_takes_the_solid_at_the_insertion_packing():
    solid, area = 2e-5, 0.05 * 0.04
    zlo, zhi = insertion_region(0.1, RADIUS, solid, area)
    assert_allclose(zlo, 0.1 + clearance(RADIUS))
    assert_allclose((zhi - zlo) * area * INSERT_PACKING, solid)
    assert_allclose(zhi - zlo, insert_height(solid, area))
    # Looser than the settled bed, so taller than it.
    assert zhi - zlo > settled_volume(solid) / area


def test_walls_end_a_particle_diameter_above_the_insertion_region():
    assert_allclose(wall_top(0.1, RADIUS) - 0.1, 2 * RADIUS)


def test_box_bed_layout_fills_the_footprint_at_the_bed_packing_and_inserts_inside_the_walls():
    width, depth, fill_height, base = 0.1, 0.05, 0.04, 0.02
    lay = bed_layout(GLASS, (width, depth), fill_height, base)
    assert lay.diameter == 2 * RADIUS
    assert_allclose(lay.particles * SPHERE / (width * depth * fill_height), BED_PACKING, rtol=1e-3)
    assert_allclose(lay.insert_zlo, base + clearance(RADIUS))
    inner = (width - 2 * clearance(RADIUS)) * (depth - 2 * clearance(RADIUS))
    assert_allclose(
        (lay.insert_zhi - lay.insert_zlo) * inner * INSERT_PACKING, lay.particles * SPHERE
    )
    assert lay.insert_zhi > base + fill_height
    assert_allclose(lay.top - lay.insert_zhi, 2 * RADIUS)


def test_box_bed_layout_refuses_a_bed_lower_than_two_diameters():
    with pytest.raises(ConfigError, match="fill_height"):
        bed_layout(GLASS, (0.1, 0.05), 3 * RADIUS)


def test_cylinder_bed_holds_the_settled_bed_and_inserts_clear_of_the_wall():
    spec = experiment_spec("confined_compression", diameter_diameters=12.0, fill_aspect=1.0)
    diameter, bed_height = bed_size(spec)
    assert_allclose(diameter, 12 * 2 * RADIUS)
    assert_allclose(bed_height, diameter)
    variables, files, warnings = cylinder_bed(spec, 1e-5)
    radius = variables["cylinder_radius"]
    assert_allclose(radius, diameter / 2)
    assert_allclose(radius - variables["fill_radius"], clearance(RADIUS))
    bed_solid = BED_PACKING * math.pi * radius**2 * bed_height
    assert variables["particles"] * SPHERE >= bed_solid > (variables["particles"] - 1) * SPHERE
    assert variables["insert_zlo"] == clearance(RADIUS)
    assert variables["insert_zhi"] > bed_height
    assert set(files) == {CYLINDER_FILE}
    assert warnings == []
    fill_steps = math.ceil(fill_time(variables["insert_zhi"]) / 1e-5)
    assert variables["fill_min_steps"] == fill_steps


def test_cylinder_bed_warns_when_the_cylinder_holds_few_particles_across():
    spec = experiment_spec("confined_compression", diameter_diameters=6.0, fill_aspect=1.0)
    _, _, warnings = cylinder_bed(spec, 1e-5)
    assert any("diameter" in w and "6.0 particle diameters" in w for w in warnings)
