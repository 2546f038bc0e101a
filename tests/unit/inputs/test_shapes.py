"""Particle shapes (issue 10): clump geometry, the schema, and clump decks of every experiment."""

import math
from dataclasses import dataclass

import numpy as np
import pytest
from numpy.testing import assert_allclose

from orchestrator.errors import ConfigError
from orchestrator.experiments import REGISTRY
from orchestrator.experiments.base import with_sphere_masses
from orchestrator.inputs.derived import mean_particle_volume, particle_volume_of, timestep
from orchestrator.inputs.fidelity import Fidelity
from orchestrator.inputs.material import Material
from orchestrator.inputs.shapes import (
    LIBRARY_CLUMPS,
    clump_geometry,
    library_centers,
    library_clump,
)
from orchestrator.io.frame import ParticleFrame
from orchestrator.run.deck import clump_insertions, render_text
from orchestrator.run.runspec import RUN_ID_VERSION, build_specs
from orchestrator.workflow.load import load_workflow

SPHERE = 4.0 / 3.0 * math.pi
MATERIAL = {"radius": 0.0025, "density": 2500, "youngs_modulus": 5e6, "poisson_ratio": 0.3}
SPHERES_OF = {"pair": 2, "tri_pyramid": 3, "tetra": 4, "custom": 2}
CUSTOM = [{"center": [0, 0, 0], "radius": 1.0}, {"center": [1.2, 0, 0], "radius": 0.5}]


def workflow_data(kind="lifting_cylinder", **material) -> dict:
    return {
        "schema_version": 1,
        "name": "shapes",
        "material": {**MATERIAL, **material},
        "experiments": [{"kind": kind}],
    }


def spec_of(kind="lifting_cylinder", **material):
    return build_specs(load_workflow(workflow_data(kind, **material)))[0]


def shape_material(shape: str) -> dict:
    return {"shape": shape, **({"clump_spheres": CUSTOM} if shape == "custom" else {})}


def lens_volume(radius: float, distance: float) -> float:
    """Volume shared by two equal spheres whose centres are ``distance`` apart."""
    cap = radius - distance / 2.0
    return 2.0 * math.pi * cap**2 * (3.0 * radius - cap) / 3.0


# --- clump geometry ----------------------------------------------------------------------


@pytest.mark.parametrize("distance", [0.4, 1.0, 1.6])
def test_a_pair_has_two_spheres_minus_their_lens(distance):
    clump = clump_geometry(((0.0, 0.0, 0.0), (distance, 0.0, 0.0)), (1.0, 1.0))
    assert_allclose(clump.volume, 2 * SPHERE - lens_volume(1.0, distance), rtol=1e-4)
    assert_allclose(clump.centers[:, 0], [-distance / 2, distance / 2], atol=1e-9)
    assert_allclose(clump.bounding_radius, 1.0 + distance / 2, rtol=1e-9)


@pytest.mark.parametrize(("shape", "spheres"), [("pair", 2), ("tri_pyramid", 3), ("tetra", 4)])
def test_touching_library_clumps_are_their_spheres_and_neighbours_sit_two_radii_apart(
    shape, spheres
):
    clump = library_clump(shape, overlap=0.0)
    assert clump.spheres == spheres
    assert_allclose(clump.volume, spheres * SPHERE, rtol=1e-4)
    distances = np.linalg.norm(clump.centers[:, None] - clump.centers[None, :], axis=2)
    assert_allclose(distances[~np.eye(spheres, dtype=bool)], 2.0, rtol=1e-9)


@pytest.mark.parametrize("overlap", [0.2, 0.5, 0.8])
def test_the_overlap_ratio_sets_the_centre_distance_and_the_extent(overlap):
    spacing = 2.0 * (1.0 - overlap)
    tri = library_clump("tri_pyramid", overlap)
    assert_allclose(np.linalg.norm(tri.centers, axis=1), spacing / math.sqrt(3), rtol=1e-9)
    assert_allclose(tri.bounding_radius, 1.0 + spacing / math.sqrt(3), rtol=1e-9)
    tetra = library_centers("tetra", overlap)
    assert_allclose(np.linalg.norm(tetra[0] - tetra[1]), spacing, rtol=1e-12)


def test_overlap_shrinks_the_clump_volume_below_its_spheres():
    volumes = [library_clump("tri_pyramid", overlap).volume for overlap in (0.0, 0.3, 0.6)]
    assert volumes[0] > volumes[1] > volumes[2] > SPHERE


def test_an_unequal_clump_is_centred_on_its_volume_centroid():
    # Touching spheres of radius 1 and 0.5: the centroid lies at the volume-weighted centre.
    clump = clump_geometry(((0.0, 0.0, 0.0), (1.5, 0.0, 0.0)), (1.0, 0.5))
    centroid = 1.5 * 0.5**3 / (1.0 + 0.5**3)
    assert_allclose(clump.volume, SPHERE * (1 + 0.125), rtol=1e-4)
    assert_allclose(clump.centers[:, 0], [-centroid, 1.5 - centroid], atol=1e-4)


def test_the_material_volume_of_a_clump_scales_with_the_cube_of_its_radius():
    material = Material(**MATERIAL, shape="tetra")
    unit = library_clump("tetra").volume
    assert_allclose(particle_volume_of(material, 0.002), unit * 0.002**3)
    assert_allclose(mean_particle_volume(material), unit * 0.0025**3)


# --- schema -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("material", "field", "says"),
    [
        ({"shape": "cube"}, "material.shape", "'sphere', 'pair', 'tri_pyramid', 'tetra' or"),
        ({"overlap": 0.3}, "material.overlap", "got overlap=0.3 with shape='sphere'"),
        ({"shape": "pair", "overlap": 0.95}, "material.overlap", "less than or equal to 0.9"),
        ({"shape": "custom"}, "material.clump_spheres", "shape custom needs clump_spheres"),
        ({"shape": "tetra", "clump_spheres": CUSTOM}, "material.clump_spheres", "shape='tetra'"),
        (
            {"shape": "custom", "clump_spheres": [CUSTOM[0], {"center": [3, 0, 0], "radius": 1}]},
            "material.clump_spheres[1]",
            "touches no sphere",
        ),
        ({"size_basis": "volume"}, "material.size_basis", "'mass' or 'number'"),
        ({"size_basis": "number"}, "material.size_basis", "only a size_distribution"),
        ({"shape": "pair", "colour": "red"}, "material.colour", "allowed keys here"),
    ],
)
def test_shape_errors_name_the_field_the_value_and_what_is_allowed(material, field, says):
    with pytest.raises(ConfigError) as info:
        load_workflow(workflow_data(**material))
    assert info.value.field == field
    assert says in str(info.value)


def test_the_run_id_hashes_every_material_and_fidelity_field_of_the_resolved_inputs():
    spec = spec_of()
    canonical = spec.canonical()
    assert set(canonical["material"]) == set(Material.model_fields)
    assert set(canonical["fidelity"]) == set(Fidelity.model_fields)
    assert canonical["run_id_version"] == RUN_ID_VERSION == 2
    assert spec_of(shape="pair").run_id != spec.run_id


def test_clumps_default_to_no_rolling_friction_and_keep_a_value_the_user_sets():
    assert spec_of(shape="tri_pyramid").contact.rolling_friction == 0.0
    assert spec_of(shape="tri_pyramid").contact.wall_rolling_friction == 0.0
    assert spec_of().contact.rolling_friction == 0.3
    data = workflow_data(shape="tri_pyramid")
    data["contact"] = {"rolling_friction": 0.2}
    spec = build_specs(load_workflow(data))[0]
    assert spec.contact.rolling_friction == 0.2
    assert spec.contact.wall_rolling_friction == 0.0
    _, scene, _ = render_text(spec)
    (warning,) = [w for w in scene.warnings if "rolling_friction" in w]
    assert "contact.rolling_friction=0.2 with material.shape='tri_pyramid'" in warning
    assert "§1.5.1.3" in warning


def test_clumps_refuse_more_than_one_engine_process():
    data = workflow_data(shape="pair")
    data["engine"] = {"mpi_ranks": 2}
    with pytest.raises(ConfigError, match=r"mpi_ranks=2 with material\.shape='pair'") as info:
        load_workflow(data)
    assert info.value.field == "engine.mpi_ranks"


def test_clump_extent_and_smallest_sphere_set_the_rig_and_the_time_step():
    tri = Material(**MATERIAL, shape="tri_pyramid")
    assert tri.max_radius == pytest.approx(0.0025 * library_clump("tri_pyramid").bounding_radius)
    assert tri.min_radius == 0.0025
    custom = Material(**MATERIAL, shape="custom", clump_spheres=CUSTOM)
    assert custom.min_radius == pytest.approx(0.00125)
    sphere = Material(**MATERIAL)
    fidelity = Fidelity()
    assert timestep(tri, fidelity) == pytest.approx(timestep(sphere, fidelity))
    assert timestep(custom, fidelity) == pytest.approx(timestep(sphere, fidelity) / 2)


def test_the_particles_across_rule_counts_clump_extents():
    data = workflow_data()
    data["experiments"][0]["geometry"] = {"diameter": 0.06, "particles": 200}
    _, spheres, _ = render_text(build_specs(load_workflow(data))[0])
    data["material"]["shape"] = "tetra"
    _, tetras, _ = render_text(build_specs(load_workflow(data))[0])
    assert not [w for w in spheres.warnings if "particle diameters across" in w]
    (warning,) = [w for w in tetras.warnings if "particle diameters across" in w]
    assert "0.06 m is only 7.4 particle diameters across" in warning


# --- decks of every registered experiment ------------------------------------------------


@pytest.mark.parametrize("shape", ["pair", "tri_pyramid", "tetra", "custom"])
@pytest.mark.parametrize("kind", sorted(REGISTRY))
def test_every_experiment_renders_clumps_that_the_engine_integrates(kind, shape):
    spec = spec_of(kind, **shape_material(shape))
    text, scene, _ = render_text(spec)
    lines = text.splitlines()
    inserts = [line for line in lines if " insert/" in line and line.startswith("fix ")]
    if not inserts:
        assert "fix integrate all multisphere" not in text
        assert any(f"material.shape={shape!r} is not modelled" in w for w in scene.warnings)
        return
    templates = [line for line in lines if "particletemplate/multisphere" in line]
    assert templates and "particletemplate/sphere" not in text
    for line in templates:
        assert f"nspheres {SPHERES_OF[shape]} " in line
    assert "fix integrate all multisphere allow_group_and_set yes" in text
    assert "nve/sphere" not in text
    assert all(" orientation random maxattempt 1000 " in line for line in inserts)
    assert text.count("orientation random") == len(inserts)


def test_a_clump_template_lists_its_scaled_spheres():
    text, _, _ = render_text(spec_of(shape="custom", clump_spheres=CUSTOM))
    (line,) = [x for x in text.splitlines() if "particletemplate/multisphere" in x]
    numbers = [float(v) for v in line.split(" spheres ")[1].split(" type ")[0].split()]
    spheres = np.array(numbers).reshape(-1, 4)
    assert_allclose(spheres[:, 3], [0.0025, 0.00125])
    assert_allclose(np.linalg.norm(spheres[1, :3] - spheres[0, :3]), 1.2 * 0.0025, rtol=1e-9)
    assert "ntry 1000000" in line


def test_sphere_decks_carry_no_clump_commands():
    text, _, _ = render_text(spec_of())
    assert "multisphere" not in text and "orientation random" not in text
    assert "fix integrate all nve/sphere" in text


# --- masses of clumps in dumps ------------------------------------------------------------


@dataclass(frozen=True)
class Outputs:
    frame: ParticleFrame
    series: dict


def clump_frame(material: Material, radii_of_classes, clumps_per_class) -> ParticleFrame:
    """Spheres of clumps as LIGGGHTS dumps them: each carries its whole clump's mass."""
    clump = material.clump
    radii, masses = [], []
    for radius, count in zip(radii_of_classes, clumps_per_class, strict=True):
        body = material.density * clump.volume * radius**3 * 1.001  # the engine's MC error
        radii += list(np.tile(clump.radii * radius, count))
        masses += [body] * (clump.spheres * count)
    positions = np.zeros((len(radii), 3))
    return ParticleFrame.from_arrays(positions, np.array(radii), masses=np.array(masses))


def test_dumped_clump_masses_are_shared_so_that_each_clump_counts_once():
    material = Material(
        size_distribution=[{"radius": 0.002, "fraction": 0.5}, {"radius": 0.004, "fraction": 0.5}],
        density=2500,
        youngs_modulus=5e6,
        poisson_ratio=0.3,
        shape="custom",
        clump_spheres=CUSTOM,
    )
    frame = clump_frame(material, [0.002, 0.004], [7, 3])
    shared = with_sphere_masses(Outputs(frame, {"t": np.arange(3)}), material)
    expected = 1.001 * material.density * material.clump.volume * (7 * 0.002**3 + 3 * 0.004**3)
    assert_allclose(shared.frame.masses.sum(), expected, rtol=1e-9)
    ratio = shared.frame.masses[1] / shared.frame.masses[0]
    assert_allclose(ratio, 0.5**3)
    assert shared.series["t"].tolist() == [0, 1, 2]


@pytest.mark.parametrize("shape", LIBRARY_CLUMPS)
def test_library_clumps_share_their_mass_equally(shape):
    material = Material(**MATERIAL, shape=shape)
    frame = clump_frame(material, [0.0025], [5])
    shared = with_sphere_masses([frame], material)[0]
    assert_allclose(shared.masses, frame.masses / SPHERES_OF[shape])


def test_sphere_frames_keep_their_masses():
    frame = ParticleFrame.from_arrays(np.zeros((2, 3)), 0.0025, masses=np.array([1.0, 2.0]))
    assert with_sphere_masses(frame, Material(**MATERIAL)) is frame


def test_clump_insertions_orient_at_random_try_harder_and_keep_what_a_deck_states():
    text = (
        "fix fill all insert/pack seed 10007 distributiontemplate pdd insert_every once\n"
        "fix more all insert/rate/region seed 10009 distributiontemplate pdd orientation "
        "template maxattempt 20 nparticles 5\n"
        "fix pdd all particledistribution/discrete 10037 1 pt1 1.0\n"
    )
    changed = clump_insertions(text)
    assert changed.splitlines()[0] == (
        "fix fill all insert/pack seed 10007 distributiontemplate pdd orientation random "
        "maxattempt 1000 insert_every once"
    )
    assert changed.splitlines()[1:] == text.splitlines()[1:]
    assert clump_insertions(changed) == changed
