"""fidelity.periodic_depth: the plane tests as a periodic slice across the depth (y)."""

import dataclasses
import re

import numpy as np
import pytest
from numpy.testing import assert_allclose

from orchestrator.errors import ConfigError
from orchestrator.experiments import REGISTRY, get_experiment
from orchestrator.experiments.sizing import wrapped_depth
from orchestrator.inputs.fidelity import Fidelity
from orchestrator.run.deck import render_text
from orchestrator.run.runspec import build_specs
from orchestrator.workflow.load import load_workflow
from tests.unit.specs import MATERIAL
from tests.unit.synthetic_flow import synthetic_outputs_draw_down, synthetic_outputs_shear_box

PLANE_TESTS = ("draw_down", "shear_box")
OTHERS = sorted(kind for kind in REGISTRY if kind not in PLANE_TESTS)
#: The meshes that must span the period, per plane test.
MESHES = {"draw_down": ("plate.stl", "door.stl"), "shear_box": ("ledge.stl",)}
SYNTHETIC = {"draw_down": synthetic_outputs_draw_down, "shear_box": synthetic_outputs_shear_box}


def workflow_data(kind: str, fidelity: dict | None = None, own: dict | None = None) -> dict:
    experiment = {"kind": kind, "geometry": {"depth": 0.03} if kind in PLANE_TESTS else {}}
    if own is not None:
        experiment["fidelity"] = own
    return {
        "schema_version": 1,
        "name": f"periodic-{kind}",
        "material": MATERIAL,
        "fidelity": fidelity or {},
        "experiments": [experiment],
    }


def spec_of(kind: str, periodic: bool):
    workflow = load_workflow(workflow_data(kind, {"periodic_depth": periodic}))
    return build_specs(workflow)[0]


def domain_y(text: str) -> tuple[float, float]:
    numbers = re.search(r"^region domain block (.*) units box$", text, re.MULTILINE).group(1)
    return tuple(float(v) for v in numbers.split()[2:4])


def stl_y(text: str) -> np.ndarray:
    return np.array(
        [float(line.split()[2]) for line in text.splitlines() if line.strip().startswith("vertex")]
    )


def test_the_default_is_walled_and_the_run_id_tells_walled_from_periodic():
    assert Fidelity().periodic_depth is False
    walled, periodic = spec_of("draw_down", False), spec_of("draw_down", True)
    assert walled.canonical()["fidelity"]["periodic_depth"] is False
    assert periodic.canonical()["fidelity"]["periodic_depth"] is True
    assert walled.run_id != periodic.run_id


@pytest.mark.parametrize("kind", PLANE_TESTS)
def test_a_periodic_deck_has_a_periodic_y_boundary_and_no_y_walls(kind):
    text, scene, _ = render_text(spec_of(kind, True))
    assert "\nboundary f p f\n" in text
    assert "yplane" not in text
    assert "wall_ylo" not in text and "wall_yhi" not in text
    assert_allclose(domain_y(text), (-0.015, 0.015))
    assert "geometry.depth" not in " ".join(scene.warnings)


@pytest.mark.parametrize("kind", PLANE_TESTS)
def test_the_walled_deck_keeps_its_walls_and_a_fixed_boundary(kind):
    text, scene, _ = render_text(spec_of(kind, False))
    assert "\nboundary f f f\n" in text
    assert text.count("yplane") == 2
    low, high = domain_y(text)
    assert low < -0.015 and high > 0.015
    assert "geometry.depth" in " ".join(scene.warnings)


@pytest.mark.parametrize("kind", PLANE_TESTS)
def test_the_meshes_span_exactly_the_period(kind):
    _, scene, _ = render_text(spec_of(kind, True))
    for name in MESHES[kind]:
        y = stl_y(scene.files[name])
        assert_allclose((y.min(), y.max()), (-0.015, 0.015), atol=1e-9)


@pytest.mark.parametrize("kind", PLANE_TESTS)
def test_insertion_and_sampling_regions_cover_the_period(kind):
    text, _, _ = render_text(spec_of(kind, True))
    fill = re.search(r"^region fill block (\S+) (\S+) (\S+) (\S+)", text, re.MULTILINE)
    y_low, y_high = float(fill.group(3)), float(fill.group(4))
    assert -0.015 < y_low < -0.015 + 0.003 and 0.015 - 0.003 < y_high < 0.015
    sampled = re.findall(r"^region (?:upper|lower|in_box) block \S+ \S+ (\S+ \S+)", text, re.M)
    assert sampled and set(sampled) == {"INF INF"}


@pytest.mark.parametrize("kind", sorted(REGISTRY))
def test_every_walled_deck_keeps_the_fixed_boundary(kind):
    workflow = load_workflow(
        {
            "schema_version": 1,
            "name": kind,
            "material": MATERIAL,
            "experiments": [{"kind": kind}],
        }
    )
    text, _, _ = render_text(build_specs(workflow)[0])
    assert "\nboundary f f f\n" in text


@pytest.mark.parametrize("kind", OTHERS)
def test_other_experiments_refuse_a_periodic_depth_in_their_own_fidelity(kind):
    with pytest.raises(ConfigError) as caught:
        load_workflow(workflow_data(kind, own={"periodic_depth": True}))
    message = str(caught.value)
    assert caught.value.field == "experiments.0.fidelity.periodic_depth"
    assert "periodic_depth=true" in message
    assert kind in message
    assert "draw_down, shear_box" in message


def test_a_workflow_wide_periodic_depth_is_refused_for_an_experiment_that_cannot():
    with pytest.raises(ConfigError) as caught:
        load_workflow(workflow_data("lifting_cylinder", {"periodic_depth": True}))
    assert caught.value.field == "fidelity.periodic_depth"
    assert "experiments.<n>.fidelity" in str(caught.value)


def test_a_plane_test_takes_it_beside_an_experiment_that_cannot():
    data = workflow_data("draw_down")
    data["experiments"][0]["fidelity"] = {"periodic_depth": True}
    data["experiments"].append({"kind": "lifting_cylinder"})
    workflow = load_workflow(data)
    draw_down, cylinder = build_specs(workflow)
    assert draw_down.fidelity.periodic_depth and not cylinder.fidelity.periodic_depth


def test_wrapped_depth_moves_only_the_particles_beyond_the_period():
    outputs = synthetic_outputs_shear_box(spec_of("shear_box", True))
    frame = outputs.frame
    shifted = frame.positions.copy()
    shifted[:5, 1] += 0.03
    shifted[5:10, 1] -= 0.03
    wrapped = wrapped_depth(dataclasses.replace(frame, positions=shifted), 0.03)
    assert_allclose(wrapped.positions, frame.positions, atol=1e-12)
    y = wrapped.positions[:, 1]
    assert np.all((y >= -0.015) & (y <= 0.015))


@pytest.mark.parametrize("kind", PLANE_TESTS)
def test_measures_see_particles_dumped_beyond_the_seam_as_inside(kind):
    """The engine dumps a particle up to half a skin past the periodic boundary."""
    spec = spec_of(kind, True)
    outputs = SYNTHETIC[kind](spec)
    frame = outputs.frame
    y = frame.positions[:, 1]
    near_low = y < -0.015 + spec.material.radius + 0.001
    unwrapped = frame.positions.copy()
    unwrapped[near_low, 1] += 0.03
    assert near_low.sum() > 10
    experiment = get_experiment(kind)
    reference = experiment.evaluate(outputs, spec)
    moved = dataclasses.replace(outputs, frame=dataclasses.replace(frame, positions=unwrapped))
    measures = experiment.evaluate(moved, spec)
    for name, value in reference.items():
        assert_allclose(measures[name], value, rtol=1e-9, err_msg=name)
