"""Size distributions and particle scaling (issue 10, chapter §1.5.2): the arithmetic."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from orchestrator.errors import ConfigError
from orchestrator.experiments.base import modelled_spec
from orchestrator.inputs.derived import mean_particle_volume, timestep
from orchestrator.inputs.fidelity import Fidelity
from orchestrator.inputs.material import Material
from orchestrator.inputs.psd import (
    class_counts,
    mass_fractions,
    mean_volume,
    number_fractions,
    scale_sizes,
)
from orchestrator.run.deck import render_text
from orchestrator.run.runspec import build_specs
from orchestrator.workflow.load import load_workflow

ELASTIC = {"density": 2500, "youngs_modulus": 5e6, "poisson_ratio": 0.3}
#: Radii 1 and 2 mm: a 2 mm particle has 8 times the volume (and mass) of a 1 mm one.
VOLUMES = [1.0, 8.0]


def two_sizes(fractions=(0.5, 0.5), basis="mass", radii=(0.001, 0.002), **extra) -> Material:
    classes = [{"radius": r, "fraction": f} for r, f in zip(radii, fractions, strict=True)]
    return Material(size_distribution=classes, size_basis=basis, **ELASTIC, **extra)


def test_equal_mass_fractions_hold_eight_small_particles_per_large_one():
    assert_allclose(number_fractions(VOLUMES, [0.5, 0.5], "mass"), [8 / 9, 1 / 9])
    assert_allclose(mass_fractions(VOLUMES, [0.5, 0.5], "number"), [1 / 9, 8 / 9])


@pytest.mark.parametrize("fractions", [(0.3, 0.7), (0.9, 0.1), (0.5, 0.5)])
def test_mass_and_number_fractions_convert_into_each_other(fractions):
    numbers = number_fractions(VOLUMES, fractions, "mass")
    assert_allclose(mass_fractions(VOLUMES, numbers, "number"), fractions)
    assert_allclose(
        mean_volume(VOLUMES, fractions, "mass"), mean_volume(VOLUMES, numbers, "number")
    )


def test_the_mean_volume_is_solid_volume_per_particle():
    # 8 small and 1 large particle: 16 volume units over 9 particles.
    assert_allclose(mean_volume(VOLUMES, [0.5, 0.5], "mass"), 16 / 9)
    assert_allclose(mean_volume(VOLUMES, [8 / 9, 1 / 9], "number"), 16 / 9)


@pytest.mark.parametrize("total", [9, 100, 901])
def test_class_counts_add_up_and_follow_the_number_fractions(total):
    counts = class_counts(total, VOLUMES, [0.5, 0.5], "mass")
    assert counts.sum() == total
    assert np.all(np.abs(counts - np.array([8 / 9, 1 / 9]) * total) < 1)


def test_a_material_reports_its_smallest_and_largest_particle_and_its_mean_volume():
    material = two_sizes((0.3, 0.7))
    assert material.min_radius == 0.001 and material.max_radius == 0.002
    unit = 4.0 / 3.0 * math.pi * 0.001**3
    assert_allclose(mean_particle_volume(material), 1.0 / (0.3 / unit + 0.7 / (8 * unit)))
    by_number = two_sizes((0.5, 0.5), basis="number")
    assert_allclose(mean_particle_volume(by_number), 4.5 * unit)


def test_the_time_step_follows_the_smallest_particle():
    fidelity = Fidelity()
    small = Material(radius=0.001, **ELASTIC)
    assert timestep(two_sizes((0.01, 0.99)), fidelity) == timestep(small, fidelity)
    assert timestep(two_sizes(radii=(0.002, 0.004)), fidelity) == pytest.approx(
        2 * timestep(small, fidelity)
    )


def test_number_fractions_reach_the_engine_as_a_number_based_distribution():
    data = {
        "schema_version": 1,
        "name": "psd",
        "material": two_sizes((0.4, 0.6), basis="number").model_dump(exclude_none=True),
        "experiments": [{"kind": "lifting_cylinder"}],
    }
    text, _, _ = render_text(build_specs(load_workflow(data))[0])
    assert "particledistribution/discrete/numberbased" in text
    assert " pt1 0.4 pt2 0.6" in text
    assert "fractions are number fractions" in text


# --- scaling ------------------------------------------------------------------------------


@pytest.mark.parametrize("method", ["exact", "coarse_graining"])
def test_exact_scaling_and_coarse_graining_multiply_every_size_and_keep_the_fractions(method):
    scaled = scale_sizes([0.001, 0.002], [0.3, 0.7], VOLUMES, "mass", method, factor=2.5)
    assert_allclose(scaled.radii, [0.0025, 0.005])
    assert scaled.fractions == (0.3, 0.7) and scaled.lost_mass_fraction == 0.0


@pytest.mark.parametrize(
    ("fractions", "basis", "lost"), [((0.3, 0.7), "mass", 0.3), ((0.5, 0.5), "number", 1 / 9)]
)
def test_scalping_cuts_the_fines_and_reports_their_mass(fractions, basis, lost):
    scaled = scale_sizes([0.001, 0.002], fractions, VOLUMES, basis, "scalping", cut_radius=0.0015)
    assert scaled.radii == (0.002,) and scaled.fractions == (1.0,)
    assert_allclose(scaled.lost_mass_fraction, lost)


def test_scalping_every_class_away_is_refused_naming_the_cut_and_the_radii():
    with pytest.raises(ConfigError, match=r"0\.005 m removes every size class") as info:
        scale_sizes([0.001, 0.002], [0.5, 0.5], VOLUMES, "mass", "scalping", cut_radius=0.005)
    assert info.value.field == "fidelity.particle_scale.cut_radius"


def lifting_spec(scale: dict | None, particles=2000, **material):
    data = {
        "schema_version": 1,
        "name": "scaled",
        "material": {**({} if "size_distribution" in material else {"radius": 0.002}), **ELASTIC}
        | material,
        "experiments": [{"kind": "lifting_cylinder", "geometry": {"particles": particles}}],
    }
    if scale is not None:
        data["fidelity"] = {"particle_scale": scale}
    return build_specs(load_workflow(data))[0]


def cylinder_radius(spec) -> float:
    text, _, _ = render_text(spec)
    return float(text.split("Fill an open cylinder (radius ")[1].split(" m)")[0])


def test_coarse_graining_keeps_the_rig_with_an_eighth_of_the_particles():
    reference = lifting_spec(None)
    grained = lifting_spec({"method": "coarse_graining", "factor": 2.0})
    modelled = modelled_spec(grained)
    assert modelled.material.radius == 0.004 and modelled.material.density == 2500
    assert modelled.geometry.particles == 250
    assert_allclose(cylinder_radius(grained), cylinder_radius(reference), rtol=1e-9)
    _, scene, dt = render_text(grained)
    assert dt == pytest.approx(2 * timestep(reference.material, reference.fidelity))
    (note,) = [w for w in scene.warnings if w.startswith("fidelity.particle_scale")]
    assert "2000 -> 250 particles (250 spheres)" in note
    assert "s of engine time per simulated second" in note


def test_exact_scaling_grows_the_rig_with_the_particles_and_keeps_their_count():
    exact = lifting_spec({"method": "exact", "factor": 2.0})
    assert modelled_spec(exact).geometry.particles == 2000
    assert_allclose(cylinder_radius(exact), 2 * cylinder_radius(lifting_spec(None)), rtol=1e-9)


def test_scalping_keeps_the_solid_volume_in_the_rig_and_says_what_it_cut():
    classes = [{"radius": 0.001, "fraction": 0.2}, {"radius": 0.002, "fraction": 0.8}]
    scalped = lifting_spec({"method": "scalping", "cut_radius": 0.0015}, size_distribution=classes)
    modelled = modelled_spec(scalped)
    assert [c.radius for c in modelled.material.size_classes] == [0.002]
    before = mean_particle_volume(scalped.material) * 2000
    after = mean_particle_volume(modelled.material) * modelled.geometry.particles
    assert_allclose(after, before, rtol=2e-3)
    _, scene, _ = render_text(scalped)
    (note,) = [w for w in scene.warnings if w.startswith("fidelity.particle_scale")]
    assert "20.0 % of the mass (the fines) removed" in note


def test_a_scaled_count_the_experiment_refuses_names_the_geometry_field():
    with pytest.raises(ConfigError, match="its 100 particles become 12") as info:
        modelled_spec(lifting_spec({"method": "coarse_graining", "factor": 2.0}, particles=100))
    assert info.value.field == "geometry.particles"


@pytest.mark.parametrize(
    ("scale", "field", "says"),
    [
        ({"method": "exact"}, "factor", "exact scaling needs factor"),
        ({"method": "scalping", "factor": 2}, "factor", "not used by scalping scaling"),
        ({"method": "coarse_graining", "factor": -1}, "factor", "greater than 0"),
        ({"method": "zoom", "factor": 2}, "method", "'exact', 'scalping' or 'coarse_graining'"),
    ],
)
def test_scale_errors_name_the_field_the_value_and_what_is_allowed(scale, field, says):
    with pytest.raises(ConfigError) as info:
        lifting_spec(scale)
    assert info.value.field == f"fidelity.particle_scale.{field}"
    assert says in str(info.value)
