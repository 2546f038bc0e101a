"""What each rendered deck tells the engine, read back command by command.

Every registered experiment, for spheres, a size distribution (mass and number fractions)
and a clump: each contact and material value must reach the right LIGGGHTS property at
the right atom-type pair. Particles are type 1, walls type 2, and a peratomtypepair
matrix is row-major: (1,1) particle-particle, (1,2) = (2,1) particle-wall, (2,2)
wall-wall. The values differ per pair (and from every default), so a swap cannot hide.

The wall-wall entry: ``orchestrator.run.deck.pair_matrix`` writes the particle-wall
value there (cohesion: 0, particle-particle only). Walls are fixes, not atoms, so the
engine never evaluates a wall-wall contact; the entry only has to be there and is
asserted to be what the code means it to be, the wall's own value.
"""

from __future__ import annotations

import itertools
import math
from functools import cache

import pytest

from orchestrator.experiments import REGISTRY
from orchestrator.run.deck import render_text
from orchestrator.run.runspec import build_specs
from orchestrator.workflow.load import load_workflow
from tests.unit import deck_reader as dr

KINDS = sorted(REGISTRY)
PARTICLE, WALL = 1, 2

#: particle-particle and particle-wall values, each used once.
PAIRS = {
    "coefficientRestitution": (0.61, 0.37),
    "coefficientFriction": (0.41, 0.23),
    "coefficientRollingFriction": (0.17, 0.09),
}
CONTACT = {
    "restitution": 0.61,
    "wall_restitution": 0.37,
    "sliding_friction": 0.41,
    "wall_sliding_friction": 0.23,
    "rolling_friction": 0.17,
    "wall_rolling_friction": 0.09,
}
DENSITY, YOUNGS, POISSON = 2430.0, 6.2e6, 0.27
TIMESTEP_FRACTION, MAX_TIMESTEP_FRACTION = 0.17, 0.33

#: Shapes and sizes: the material block, the size classes (radius, fraction) as given,
#: the smallest sphere radius (it sets the time step) and the radius of the single sphere
#: the drop and inclined-wall tests create (the largest particle's extent).
CLUMP_RADIUS = 0.002
SHAPES = {
    "sphere": ({"radius": 0.0025}, [(0.0025, 1.0)], 0.0025, 0.0025),
    "mass_fractions": (
        {
            "size_distribution": [
                {"radius": 0.0021, "fraction": 0.3},
                {"radius": 0.0032, "fraction": 0.5},
                {"radius": 0.0043, "fraction": 0.2},
            ]
        },
        [(0.0021, 0.3), (0.0032, 0.5), (0.0043, 0.2)],
        0.0021,
        0.0043,
    ),
    "number_fractions": (
        {
            "size_distribution": [
                {"radius": 0.0024, "fraction": 0.7},
                {"radius": 0.0036, "fraction": 0.3},
            ],
            "size_basis": "number",
        },
        [(0.0024, 0.7), (0.0036, 0.3)],
        0.0024,
        0.0036,
    ),
    # three equal spheres whose neighbours overlap by half a diameter: centres one radius
    # apart on an equilateral triangle, so the extent is r + r / sqrt(3)
    "tri_pyramid": (
        {"radius": CLUMP_RADIUS, "shape": "tri_pyramid"},
        [(CLUMP_RADIUS, 1.0)],
        CLUMP_RADIUS,
        CLUMP_RADIUS * (1.0 + 1.0 / math.sqrt(3.0)),
    ),
}
#: Experiments that create one or two spheres themselves instead of inserting particles.
SINGLE_SPHERES = {"drop_test", "inclined_wall"}


def workflow(kind: str, shape: str = "sphere", **contact) -> dict:
    material = {
        **SHAPES[shape][0],
        "density": DENSITY,
        "youngs_modulus": YOUNGS,
        "poisson_ratio": POISSON,
    }
    return {
        "schema_version": 1,
        "name": f"semantics-{kind}",
        "material": material,
        "contact": {**CONTACT, **contact},
        "fidelity": {
            "timestep_fraction": TIMESTEP_FRACTION,
            "max_timestep_fraction": MAX_TIMESTEP_FRACTION,
        },
        "experiments": [{"kind": kind}],
    }


def render(data: dict) -> str:
    (spec,) = build_specs(load_workflow(data))
    return render_text(spec)[0]


@cache
def deck(kind: str, shape: str = "sphere") -> str:
    return render(workflow(kind, shape))


def rayleigh_time(r: float, rho: float, youngs: float, nu: float) -> float:
    """pi r sqrt(rho / G) / (0.1631 nu + 0.8766), G = E / (2 (1 + nu)); written here again
    so that the deck is checked against the formula, not against the code's own copy."""
    shear = youngs / (2.0 * (1.0 + nu))
    return math.pi * r * math.sqrt(rho / shear) / (0.1631 * nu + 0.8766)


CASES = list(itertools.product(KINDS, SHAPES))


@pytest.mark.parametrize(("kind", "shape"), CASES)
def test_every_pair_value_reaches_its_type_pair(kind, shape):
    text = deck(kind, shape)
    assert dr.box_types(text) == 2
    properties = dr.global_properties(text)
    for name, (particle_particle, particle_wall) in PAIRS.items():
        matrix = properties[name].pair
        assert matrix is not None and matrix.n == 2, name
        assert matrix.at(PARTICLE, PARTICLE) == particle_particle, name
        assert matrix.at(PARTICLE, WALL) == particle_wall, name
        assert matrix.at(WALL, PARTICLE) == particle_wall, name
        assert matrix.at(WALL, WALL) == particle_wall, f"{name}: wall-wall is the wall's value"
    assert "cohesionEnergyDensity" not in properties  # no cohesion unless asked for


@pytest.mark.parametrize(("kind", "shape"), CASES)
def test_stiffness_is_the_particles_on_both_types(kind, shape):
    properties = dr.global_properties(deck(kind, shape))
    youngs, poisson = properties["youngsModulus"], properties["poissonsRatio"]
    assert youngs.kind == poisson.kind == "peratomtype"
    assert youngs.values == (YOUNGS, YOUNGS)
    assert poisson.values == (POISSON, POISSON)


@pytest.mark.parametrize(("kind", "shape"), CASES)
def test_particles_are_type_1_and_every_wall_type_2(kind, shape):
    text = deck(kind, shape)
    for template in dr.particle_templates(text).values():
        assert template.atom_type == PARTICLE
    for args in dr.values_of(text, "create_atoms"):
        assert args[0] == str(PARTICLE)
    walls = dr.fixes(text, "wall/gran")
    assert walls, f"{kind}: no wall"
    primitives = [w for w in walls if "primitive" in w.args]
    for wall in primitives:
        assert wall.keyword("type") == (str(WALL),), wall
    meshes = [f for f in dr.fixes(text) if f.style.startswith("mesh/surface")]
    for mesh in meshes:
        assert mesh.keyword("type") == (str(WALL),), mesh
    named = {n for w in walls if "meshes" in w.args for n in w.args[w.args.index("meshes") + 1 :]}
    assert named <= {m.id for m in meshes}, f"{kind}: a wall names a mesh never defined"
    # one contact law for particle-particle and particle-wall contacts
    (pair_style,) = dr.values_of(text, "pair_style")
    law = dr.contact_model(pair_style)
    assert law == "model hertz tangential history rolling_friction epsd2"
    assert {dr.contact_model(w.args) for w in walls} == {law}


@pytest.mark.parametrize(("kind", "shape"), CASES)
def test_particles_carry_the_density_and_the_sizes_in_their_order(kind, shape):
    text = deck(kind, shape)
    _, classes, _, single_radius = SHAPES[shape]
    templates = dr.particle_templates(text)
    if kind in SINGLE_SPHERES:
        assert not templates
        (setting,) = dr.values_of(text, "set")
        assert setting[0] == "atom"
        at = setting.index("diameter")
        assert float(setting[at + 1]) == pytest.approx(2 * single_radius, rel=1e-12)
        assert float(setting[setting.index("density") + 1]) == DENSITY
        return
    assert [t.id for t in templates.values()] == [f"pt{k + 1}" for k in range(len(classes))]
    style, fractions = dr.distribution(text)
    number = SHAPES[shape][0].get("size_basis") == "number"
    assert style == (
        "particledistribution/discrete/numberbased" if number else "particledistribution/discrete"
    )
    for template, (radius, fraction) in zip(templates.values(), classes, strict=True):
        assert template.density == DENSITY
        assert fractions[template.id] == fraction
        if shape == "tri_pyramid":
            assert template.style == "multisphere" and len(template.spheres) == 3
            assert template.sphere_radii == pytest.approx((radius,) * 3, rel=1e-12)
            for a, b in itertools.combinations(template.spheres, 2):
                assert math.dist(a[:3], b[:3]) == pytest.approx(radius, rel=1e-9)
        else:
            assert template.style == "sphere"
            assert template.radius == radius


@pytest.mark.parametrize(("kind", "shape"), CASES)
def test_the_timestep_is_the_fraction_of_the_smallest_spheres_rayleigh_time(kind, shape):
    text = deck(kind, shape)
    smallest = SHAPES[shape][2]
    expected = TIMESTEP_FRACTION * rayleigh_time(smallest, DENSITY, YOUNGS, POISSON)
    assert dr.timestep(text) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize(("kind", "shape"), CASES)
def test_the_timestep_guards_are_on_before_the_first_run(kind, shape):
    text = deck(kind, shape)
    runs = [c.line for c in dr.commands(text) if c.name == "run"]
    assert runs, f"{kind}: the deck runs nothing"
    (check,) = dr.fixes(text, "check/timestep/gran")
    assert check.group == "all"
    interval, fraction_r, fraction_h, *rest = check.args
    assert int(interval) > 0
    assert float(fraction_r) == float(fraction_h) == MAX_TIMESTEP_FRACTION
    assert rest == ["error", "yes"]
    assert check.line < min(runs)
    (lost,) = [a for a in dr.values_of(text, "thermo_modify") if "lost" in a]
    # inserted clumps: LIGGGHTS removes a deleted clump's spheres late, so the atom count
    # guard is the runner's and lost atoms only warn (templates/macros.j2, monitor)
    clumps = shape == "tri_pyramid" and kind not in SINGLE_SPHERES
    assert lost[lost.index("lost") + 1] == ("warn" if clumps else "error")
    (timestep,) = [c.line for c in dr.commands(text) if c.name == "timestep"]
    assert timestep < min(runs)


@pytest.mark.parametrize("kind", KINDS)
def test_sjkr_cohesion_is_particle_particle_only_and_in_every_contact_law(kind):
    text = render(workflow(kind, cohesion_model="sjkr", cohesion_energy_density=31000.0))
    cohesion = dr.global_properties(text)["cohesionEnergyDensity"].pair
    assert cohesion is not None and cohesion.n == 2
    assert cohesion.at(PARTICLE, PARTICLE) == 31000.0
    assert cohesion.at(PARTICLE, WALL) == cohesion.at(WALL, PARTICLE) == 0.0
    assert cohesion.at(WALL, WALL) == 0.0
    laws = [dr.contact_model(a) for a in dr.values_of(text, "pair_style")]
    laws += [dr.contact_model(w.args) for w in dr.fixes(text, "wall/gran")]
    assert set(laws) == {"model hertz tangential history cohesion sjkr rolling_friction epsd2"}


def test_the_wall_restitution_defaults_to_the_particles():
    data = workflow("drop_test")
    del data["contact"]["wall_restitution"]
    matrix = dr.global_properties(render(data))["coefficientRestitution"].pair
    assert matrix.values == (0.61, 0.61, 0.61, 0.61)


@pytest.mark.parametrize("model", ["epsd", "epsd3"])
def test_epsd_models_get_their_damping_on_every_pair_and_epsd3_its_stiffness(model):
    text = render(
        workflow(
            "lifting_cylinder",
            rolling_model=model,
            rolling_viscous_damping=0.19,
            rolling_stiffness=2.6,
        )
    )
    properties = dr.global_properties(text)
    assert properties["coefficientRollingViscousDamping"].pair.values == (0.19,) * 4
    stiffness = properties.get("rollingStiffness")
    assert (stiffness.values if stiffness else None) == ((2.6,) if model == "epsd3" else None)
    (pair_style,) = dr.values_of(text, "pair_style")
    assert dr.contact_model(pair_style).endswith(f"rolling_friction {model}")


def test_the_reader_drops_comments_and_joins_continued_lines():
    text = (
        "# fix fake all property/global coefficientFriction peratomtypepair 2 9 9 9 9\n"
        "fix m all property/global coefficientFriction peratomtypepair 2 &\n"
        "  0.5 0.2 0.2 0.2 # trailing comment\n"
        'print "a # inside quotes is no comment"\n'
    )
    friction = dr.global_properties(text)["coefficientFriction"].pair
    assert friction.values == (0.5, 0.2, 0.2, 0.2) and friction.at(2, 1) == 0.2
    assert dr.values_of(text, "print") == [("a # inside quotes is no comment",)]
    with pytest.raises(ValueError, match="defined twice"):
        dr.global_properties(text + text)
