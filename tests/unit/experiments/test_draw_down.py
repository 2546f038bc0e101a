import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from orchestrator.errors import ConfigError
from orchestrator.experiments import get_experiment
from orchestrator.experiments.draw_down import layout
from orchestrator.experiments.sizing import FrameSeries
from orchestrator.run.deck import render_text
from tests.unit.synthetic_flow import (
    discharge_series,
    merged,
    rig_spec,
    slab_bed,
    synthetic_outputs_draw_down,
)

DRAW_DOWN = get_experiment("draw_down")


def spec_for(radius=None, **geometry):
    return rig_spec("draw_down", radius, **geometry)


def stl_triangles(text: str) -> np.ndarray:
    vertices = [
        [float(v) for v in line.split()[1:]]
        for line in text.splitlines()
        if line.strip().startswith("vertex")
    ]
    return np.asarray(vertices).reshape(-1, 3, 3)


def area(triangles: np.ndarray) -> float:
    edges = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    return float(0.5 * np.linalg.norm(edges, axis=1).sum())


def test_default_rig_scales_with_the_particle_diameter():
    small, large = layout(spec_for(0.0025)), layout(spec_for(0.005))
    for name in ("width", "depth", "opening_width", "fill_height", "plate_z"):
        assert_allclose(getattr(large, name), 2 * getattr(small, name))
    assert small.particles == large.particles
    assert_allclose(small.width / small.diameter, 40.0)


def test_bed_particles_fill_the_settled_bed_at_poured_packing():
    lay = layout(spec_for(width=0.1, depth=0.05, fill_height=0.04))
    solid = lay.particles * 4 / 3 * math.pi * 0.0025**3
    assert_allclose(solid / (0.1 * 0.05 * 0.04), 0.6, rtol=0.01)


def test_plate_and_trapdoor_close_the_whole_floor_of_the_upper_box():
    spec = spec_for(width=0.12, depth=0.04, opening_width=0.03)
    scene = DRAW_DOWN.scene(spec, 1e-5)
    plate = stl_triangles(scene.files["plate.stl"])
    door = stl_triangles(scene.files["door.stl"])
    assert_allclose(area(plate) + area(door), 0.12 * 0.04)
    assert_allclose(area(door), 0.03 * 0.04)
    assert_allclose(np.abs(door[..., 0]).max(), 0.015)
    assert_allclose(plate[..., 2], layout(spec).plate_z)


def test_the_trapdoor_goes_only_after_the_fill_has_settled():
    text, _, _ = render_text(spec_for())
    assert text.index("DEMCAL_SETTLED phase=fill") < text.index("unfix door")
    assert text.index("unfix door") < text.index("fix series")
    assert "meshes plate door" in text
    assert text.rstrip().endswith("label demcal_abort")


def test_thin_slab_warns_about_particles_across():
    scene = DRAW_DOWN.scene(spec_for(depth=0.03, opening_width=0.025), 1e-5)
    named = " ".join(scene.warnings)
    assert "geometry.depth" in named
    assert "geometry.opening_width" in named
    assert "geometry.width" not in named


def test_defaults_respect_the_particles_across_rule():
    assert DRAW_DOWN.scene(spec_for(), 1e-5).warnings == []


@pytest.mark.parametrize(
    ("geometry", "field"),
    [
        ({"width": 0.05, "opening_width": 0.04}, "geometry.opening_width"),
        ({"depth": 0.004}, "geometry.depth"),
        ({"fill_height": 0.004}, "geometry.fill_height"),
        ({"lower_height": 0.004}, "geometry.lower_height"),
    ],
)
def test_impossible_rigs_are_config_errors_naming_the_field(geometry, field):
    with pytest.raises(ConfigError, match=field) as caught:
        layout(spec_for(**geometry))
    assert caught.value.field == field


def test_measures_of_a_synthetic_draw_down():
    spec = spec_for()
    outputs = synthetic_outputs_draw_down(spec)
    measures = DRAW_DOWN.evaluate(outputs, spec)
    assert measures["flowed"] is True
    assert_allclose(measures["shear_angle_upper_deg"], 45.0, atol=1.5)
    assert_allclose(measures["aor_lower_deg"], 30.0, atol=1.0)
    assert_allclose(measures["mass_flow_rate_kg_s"], 0.5, rtol=1e-6)
    total = float(outputs.frame.masses.sum())
    assert_allclose(measures["mass_upper_kg"] + measures["mass_lower_kg"], total)
    assert_allclose(measures["mass_lower_kg"], outputs.series["mass_lower"][-1], rtol=1e-4)
    assert measures["particles_upper"] + measures["particles_lower"] == len(outputs.frame)


def test_an_arched_slot_is_reported_not_raised():
    spec = spec_for()
    lay = layout(spec)
    half_w, y = lay.width / 2, (-lay.depth / 2, lay.depth / 2)
    bed = slab_bed(
        lambda x: np.full_like(x, lay.fill_height), (-half_w, half_w), y, lay.plate_z, seed=4
    )
    few = slab_bed(lambda x: np.full_like(x, 0.006), (-0.01, 0.01), y, 0.0, seed=5)
    frame = merged(bed, few)
    time, passed = discharge_series(0.5, float(few.masses.sum()))
    total = float(frame.masses.sum())
    outputs = FrameSeries(
        frame, {"elapsed": time, "mass_upper": total - passed, "mass_lower": passed}
    )
    measures = DRAW_DOWN.evaluate(outputs, spec)
    assert measures["flowed"] is False
    assert measures["mass_flow_rate_kg_s"] == 0.0
    assert math.isnan(measures["shear_angle_upper_deg"])
    assert math.isnan(measures["aor_lower_deg"])
    assert_allclose(measures["mass_upper_kg"], float(bed.masses.sum()))
