"""The rotating-drum experiment's scene: sizes, speed, warnings and refusals (no engine)."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from orchestrator.errors import ConfigError
from orchestrator.experiments import get_experiment
from orchestrator.experiments.rotating_drum import drum_dimensions
from orchestrator.measures.drum import froude_number
from orchestrator.run.deck import render_text
from tests.unit.specs import experiment_spec
from tests.unit.synthetic import synthetic_outputs_rotating_drum


def drum_spec(**geometry):
    return experiment_spec("rotating_drum", **geometry)


def test_the_default_drum_holds_its_fill_and_turns_at_its_froude_number():
    spec = drum_spec()
    dims = drum_dimensions(spec)
    assert_allclose(dims.length, 10 * 0.005)
    bed = 2000 * 4 / 3 * math.pi * 0.0025**3 / 0.6
    assert_allclose(bed / (math.pi * dims.radius**2 * dims.length), 0.3)
    assert_allclose(froude_number(dims.angular_velocity, dims.radius), 3e-3)
    assert 2 * dims.radius / 0.005 >= 20


def test_the_deck_rotates_the_drum_mesh_with_the_derived_period():
    spec = drum_spec(particles=500, length=0.035, froude=9e-3)
    text, scene, _ = render_text(spec)
    dims = drum_dimensions(spec)
    assert f"axis 0.0 1.0 0.0 period {dims.period}" in text
    assert "fix spin all move/mesh mesh drum rotate" in text
    stl = scene.files["drum.stl"]
    assert stl.startswith("solid drum")
    vertices = np.array(
        [line.split()[1:] for line in stl.splitlines() if line.strip().startswith("vertex")],
        dtype=float,
    )
    assert_allclose(np.hypot(vertices[:, 0], vertices[:, 2]).max(), dims.radius)
    assert_allclose(np.abs(vertices[:, 1]).max(), 0.035 / 2)


def test_a_thin_drum_warns_about_particles_across_its_length():
    _, scene, _ = render_text(drum_spec(particles=500, length=0.035, froude=9e-3))
    assert any("geometry.length" in w and "7.0 particle diameters" in w for w in scene.warnings)
    _, default_scene, _ = render_text(drum_spec())
    assert default_scene.warnings == []


@pytest.mark.parametrize("froude, regime", [(5e-5, "slumping"), (0.05, "cascading")])
def test_outside_the_rolling_regime_a_warning_names_it(froude, regime):
    _, scene, _ = render_text(drum_spec(froude=froude))
    (warning,) = [w for w in scene.warnings if "froude" in w]
    assert "rolling regime" in warning and regime in warning


def test_an_overfull_drum_is_refused_naming_the_field():
    with pytest.raises(ConfigError, match=r"geometry\.particles") as info:
        render_text(drum_spec(particles=2000, diameter=0.06, length=0.05))
    assert info.value.field == "geometry.particles"
    with pytest.raises(ConfigError, match=r"fill_fraction"):
        drum_spec(fill_fraction=0.5)


def test_evaluate_reports_the_angle_and_the_regime_of_synthetic_frames():
    spec = drum_spec()
    measures = get_experiment("rotating_drum").evaluate(synthetic_outputs_rotating_drum(spec), spec)
    assert_allclose(measures["dynamic_aor_deg"], 35.0, atol=1.0)
    assert_allclose(measures["froude"], 3e-3)
    assert measures["frames_measured"] == 6
    assert measures["particles_in_drum"] == measures["particles"]
