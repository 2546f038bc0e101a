"""The cone (hourglass) experiment: rig sizes, the drain deck, refusals and its measures."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from orchestrator.errors import ConfigError
from orchestrator.experiments import get_experiment
from orchestrator.experiments.cone import cylinder_mesh, layout
from orchestrator.experiments.sizing import FrameSeries
from orchestrator.io.frame import ParticleFrame
from orchestrator.run.deck import render_text
from tests.unit.specs import experiment_spec
from tests.unit.synthetic import crater_bed, synthetic_outputs_cone, with_masses

D = 0.005


def cone_spec(**geometry):
    return experiment_spec("cone", **geometry)


def test_the_default_rig_scales_with_the_particle_and_holds_a_poured_bed():
    lay = layout(cone_spec())
    assert_allclose(
        [2 * lay.wall_radius, 2 * lay.orifice_radius, lay.fill_height], [24 * D, 10 * D, 14 * D]
    )
    solid = lay.particles * 4 / 3 * math.pi * (D / 2) ** 3
    assert_allclose(solid / (math.pi * lay.wall_radius**2 * lay.fill_height), 0.6, rtol=1e-3)
    assert lay.catch_z < 0 < lay.insert_zhi < lay.top


def test_the_mesh_is_the_wall_and_the_base_around_the_orifice():
    lay = layout(cone_spec())
    vertices = cylinder_mesh(lay).reshape(-1, 3)
    rho = np.hypot(vertices[:, 0], vertices[:, 1])
    on_base = np.isclose(vertices[:, 2], 0.0)
    assert_allclose(rho[on_base].min(), lay.orifice_radius)
    assert_allclose(rho.max(), lay.wall_radius)
    assert_allclose(rho[vertices[:, 2] > 0], lay.wall_radius)


def test_the_deck_counts_every_deletion_and_marks_it():
    text, scene, _ = render_text(cone_spec())
    assert text.count("delete_atoms region sink compress no") == 2
    assert text.count('print "DEMCAL_DELETE n=${n_sink} total=${deleted}"') == 2
    assert text.index("unfix plug") < text.index("fix series") < text.index("delete_atoms")
    assert "append series.txt" in text
    assert scene.warnings == []


def test_a_small_rig_warns_and_an_impossible_one_is_refused():
    _, scene, _ = render_text(cone_spec(diameter=0.08, orifice_diameter=0.04, fill_height=0.035))
    warned = " ".join(scene.warnings)
    assert "orifice_diameter" in warned and "fill_height" in warned
    with pytest.raises(ConfigError, match=r"geometry\.orifice_diameter") as info:
        layout(cone_spec(diameter=0.05, orifice_diameter=0.04))
    assert info.value.field == "geometry.orifice_diameter"
    with pytest.raises(ConfigError, match=r"geometry\.orifice_diameter"):
        layout(cone_spec(orifice_diameter=0.01))


def test_evaluate_gives_the_crater_angle_the_remaining_mass_and_the_deletions():
    spec = cone_spec()
    outputs = synthetic_outputs_cone(spec)
    measures = get_experiment("cone").evaluate(outputs, spec)
    assert_allclose(measures["drained_aor_deg"], 40.0, atol=1.0)
    assert measures["flowed"] is True and measures["slope_reaches_wall"] is True
    assert_allclose(measures["mass_remaining_kg"], outputs.frame.masses.sum())
    assert measures["particles_remaining"] == len(outputs.frame)
    assert measures["particles_deleted"] == outputs.series["deleted"][-1]


def test_a_crater_wider_than_the_cylinder_is_flagged():
    spec = cone_spec()
    outputs = synthetic_outputs_cone(spec)
    lay = layout(spec)
    shallow = get_experiment("cone").evaluate(
        FrameSeries(
            crater_bed(
                70.0,
                wall_radius=lay.wall_radius,
                orifice_radius=lay.orifice_radius,
                fill_height=lay.fill_height,
            ),
            outputs.series,
        ),
        spec,
    )
    assert shallow["slope_reaches_wall"] is False


def test_an_arched_orifice_is_no_flow_not_an_error():
    spec = cone_spec()
    lay = layout(spec)
    rng = np.random.default_rng(4)
    rho = lay.wall_radius * np.sqrt(rng.random(3000))
    theta = rng.uniform(0, 2 * np.pi, 3000)
    positions = np.column_stack(
        [rho * np.cos(theta), rho * np.sin(theta), rng.uniform(0.003, lay.fill_height, 3000)]
    )
    frame = with_masses(ParticleFrame.from_arrays(positions, D / 2))
    series = synthetic_outputs_cone(spec).series | {"deleted": np.full(100, 12.0)}
    measures = get_experiment("cone").evaluate(FrameSeries(frame, series), spec)
    assert measures["flowed"] is False
    assert math.isnan(measures["drained_aor_deg"])
    assert measures["particles_remaining"] == 3000
