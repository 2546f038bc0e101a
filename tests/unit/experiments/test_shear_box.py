import pytest
from numpy.testing import assert_allclose

from orchestrator.errors import ConfigError
from orchestrator.experiments import get_experiment
from orchestrator.experiments.shear_box import layout
from orchestrator.run.deck import render_text
from tests.unit.synthetic_flow import rig_spec, synthetic_outputs_shear_box

SHEAR_BOX = get_experiment("shear_box")


def spec_for(radius=None, **geometry):
    return rig_spec("shear_box", radius, **geometry)


def test_default_rig_scales_with_the_particle_diameter():
    small, large = layout(spec_for(0.0025)), layout(spec_for(0.005))
    for name in ("length", "depth", "fill_height", "catch_z", "runout"):
        assert_allclose(getattr(large, name), 2 * getattr(small, name))
    assert small.particles == large.particles
    assert SHEAR_BOX.scene(spec_for(), 1e-5).warnings == []


def test_the_gate_goes_after_the_fill_settles_and_fallen_particles_are_deleted():
    text, scene, _ = render_text(spec_for())
    assert text.index("DEMCAL_SETTLED phase=fill") < text.index("unfix gate")
    assert "DEMCAL_DELETE" in text
    assert text.count("delete_atoms region catch") >= 2
    assert "ledge.stl" in scene.files


def test_the_catch_region_lies_below_the_ledge():
    spec = spec_for()
    lay = layout(spec)
    text, _, _ = render_text(spec)
    assert f"region catch block INF INF INF INF INF {-2 * lay.diameter}" in text
    assert lay.catch_z < -2 * lay.diameter < 0.0


def test_thin_slab_warns():
    assert "geometry.depth" in " ".join(SHEAR_BOX.scene(spec_for(depth=0.03), 1e-5).warnings)


@pytest.mark.parametrize(
    ("geometry", "field"),
    [
        ({"length": 0.01}, "geometry.length"),
        ({"depth": 0.004}, "geometry.depth"),
        ({"fill_height": 0.004}, "geometry.fill_height"),
    ],
)
def test_impossible_rigs_are_config_errors_naming_the_field(geometry, field):
    with pytest.raises(ConfigError, match=field):
        layout(spec_for(**geometry))


def test_measures_of_a_synthetic_slump():
    spec = spec_for()
    outputs = synthetic_outputs_shear_box(spec)
    measures = SHEAR_BOX.evaluate(outputs, spec)
    assert_allclose(measures["shear_angle_deg"], 50.0, atol=1.0)
    assert_allclose(measures["mass_remaining_kg"], float(outputs.frame.masses.sum()))
    assert measures["particles_remaining"] == len(outputs.frame)
    assert measures["particles_deleted"] == 40
    assert measures["particles_falling"] == 0
