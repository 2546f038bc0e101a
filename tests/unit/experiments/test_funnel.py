"""The funnel experiment: rig sizes, warnings, refusals and its measures (no engine)."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from orchestrator.errors import ConfigError
from orchestrator.experiments import get_experiment
from orchestrator.experiments.funnel import funnel_mesh, layout
from orchestrator.experiments.sizing import FrameSeries
from orchestrator.io.frame import ParticleFrame
from orchestrator.run.deck import render_text
from tests.unit.specs import experiment_spec
from tests.unit.synthetic import cone_heap, linear_drain, synthetic_outputs_funnel, with_masses

D = 0.005


def funnel_spec(**geometry):
    return experiment_spec("funnel", **geometry)


def test_the_default_funnel_scales_with_the_particle_and_holds_the_settled_fill():
    lay = layout(funnel_spec())
    assert_allclose(2 * lay.outlet_radius, 10 * D)
    assert_allclose(lay.outlet_z, 2 * 10 * D)
    cone_height = lay.cone_top_z - lay.outlet_z
    assert_allclose((lay.top_radius - lay.outlet_radius) / cone_height, math.tan(math.radians(30)))
    cone = (
        math.pi
        * cone_height
        / 3
        * (lay.top_radius**2 + lay.top_radius * lay.outlet_radius + lay.outlet_radius**2)
    )
    bed = 3000 * 4 / 3 * math.pi * (D / 2) ** 3 / 0.6
    assert cone >= bed * 0.999
    assert lay.insert_zlo > lay.cone_top_z and lay.top > lay.insert_zhi


def test_the_mesh_is_the_cone_and_its_straight_section():
    lay = layout(funnel_spec())
    vertices = funnel_mesh(lay).reshape(-1, 3)
    radius = np.hypot(vertices[:, 0], vertices[:, 1])
    at_outlet = np.isclose(vertices[:, 2], lay.outlet_z)
    assert_allclose(radius[at_outlet], lay.outlet_radius)
    assert_allclose(radius[vertices[:, 2] > lay.cone_top_z + 1e-9], lay.top_radius)
    assert_allclose(vertices[:, 2].max(), lay.top)


def test_the_deck_plugs_the_outlet_and_unplugs_it_before_the_series_starts():
    text, scene, _ = render_text(funnel_spec(particles=1000, outlet_diameter=0.035))
    assert "funnel.stl" in scene.files
    plug, unplug, series = (text.index(s) for s in ("fix plug", "unfix plug", "fix series"))
    assert plug < unplug < series
    assert any("outlet_diameter" in w and "7.0 particle diameters" in w for w in scene.warnings)
    _, default_scene, _ = render_text(funnel_spec())
    assert default_scene.warnings == []


def test_impossible_funnels_are_refused_naming_the_field():
    with pytest.raises(ConfigError, match=r"geometry\.outlet_diameter") as info:
        layout(funnel_spec(outlet_diameter=0.01))
    assert info.value.field == "geometry.outlet_diameter"
    with pytest.raises(ConfigError, match=r"geometry\.top_diameter"):
        layout(funnel_spec(outlet_diameter=0.05, top_diameter=0.052))
    with pytest.raises(ConfigError, match=r"half_angle_deg"):
        funnel_spec(half_angle_deg=80)


def test_evaluate_gives_the_heap_angle_and_the_95_percent_discharge_time():
    spec = funnel_spec()
    outputs = synthetic_outputs_funnel(spec)
    measures = get_experiment("funnel").evaluate(outputs, spec)
    total = float(outputs.series["mass_total"][0])
    assert_allclose(measures["aor_deg"], 25.0, atol=1.5)
    assert measures["heap_formed"] and measures["flowed"]
    assert_allclose(measures["discharge_time_s"], 0.95 * total / 0.3, rtol=0.01)
    assert_allclose(measures["mass_flow_rate_kg_s"], 0.3, rtol=0.01)
    assert measures["mass_funnel_kg"] == 0.0
    assert measures["particles_floor"] == len(outputs.frame)


def test_a_slow_tail_does_not_decide_the_discharge_time():
    spec = funnel_spec()
    heap = with_masses(cone_heap(25.0, height=0.05))
    total = float(heap.masses.sum())
    elapsed, left = linear_drain(0.97 * total, 0.3, after=0.0)
    trickle = np.arange(1, 2001)
    tail_time = elapsed[-1] + trickle * 0.005
    tail = 0.03 * total * (1 - trickle / len(trickle))
    series = {
        "elapsed": np.r_[elapsed, tail_time],
        "mass_funnel": np.r_[left + 0.03 * total, tail],
        "mass_total": np.full(len(elapsed) + len(trickle), total),
    }
    measures = get_experiment("funnel").evaluate(FrameSeries(heap, series), spec)
    assert_allclose(measures["discharge_time_s"], 0.95 * total / 0.3, rtol=0.01)
    assert measures["discharge_time_s"] < 0.6 * tail_time[-1]


def test_an_arched_outlet_is_reported_as_no_flow_not_as_an_error():
    spec = funnel_spec()
    lay = layout(spec)
    rng = np.random.default_rng(1)
    stuck = rng.uniform(-0.5, 0.5, (200, 3)) * [lay.top_radius, lay.top_radius, 0.02]
    stuck[:, 2] += lay.outlet_z + 0.02
    frame = with_masses(ParticleFrame.from_arrays(stuck, D / 2))
    total = float(frame.masses.sum())
    series = {
        "elapsed": np.arange(1, 50) * 0.005,
        "mass_funnel": np.full(49, total),
        "mass_total": np.full(49, total),
    }
    measures = get_experiment("funnel").evaluate(FrameSeries(frame, series), spec)
    assert measures["flowed"] is False
    assert math.isnan(measures["discharge_time_s"]) and math.isnan(measures["aor_deg"])
    assert measures["heap_formed"] is False
    assert_allclose(measures["mass_funnel_kg"], total)
