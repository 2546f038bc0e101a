import pytest

from orchestrator.errors import ConfigError
from orchestrator.inputs.derived import rayleigh_time, timestep
from orchestrator.inputs.fidelity import Fidelity
from orchestrator.inputs.material import Material
from orchestrator.run.deck import render, render_text
from orchestrator.run.runspec import build_specs
from orchestrator.workflow.load import load_workflow


def test_rayleigh_time_matches_the_hand_computed_value():
    # r = 1 mm, rho = 2500, E = 1e7, nu = 0.3: G = 3.846e6 Pa,
    # pi * 1e-3 * sqrt(2500 / 3.846e6) / (0.1631 * 0.3 + 0.8766) = 8.65e-5 s
    assert rayleigh_time(1e-3, 2500.0, 1e7, 0.3) == pytest.approx(8.65e-5, rel=1e-3)


def test_timestep_is_the_fraction_of_the_smallest_particle():
    material = Material(
        size_distribution=[{"radius": 1e-3, "fraction": 0.5}, {"radius": 3e-3, "fraction": 0.5}],
        density=2500,
        youngs_modulus=1e7,
        poisson_ratio=0.3,
    )
    dt = timestep(material, Fidelity(timestep_fraction=0.2))
    assert dt == pytest.approx(0.2 * 8.65e-5, rel=1e-3)


def test_an_unsafe_timestep_is_refused_with_both_numbers():
    material = Material(radius=1e-3, density=2500, youngs_modulus=1e7, poisson_ratio=0.3)
    with pytest.raises(ConfigError, match=r"0\.5 .*exceeds the safe maximum 0\.35") as info:
        timestep(material, Fidelity(timestep_fraction=0.5))
    assert info.value.field == "fidelity.timestep_fraction"


def test_unsafe_timestep_is_refused_before_anything_is_written(smoke_workflow, tmp_path):
    workflow = load_workflow(smoke_workflow, ["fidelity.timestep_fraction=1.0"])
    (spec,) = build_specs(workflow)
    with pytest.raises(ConfigError, match="timestep_fraction"):
        render(spec, tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_rendered_deck_carries_the_contact_values(smoke_workflow):
    workflow = load_workflow(
        smoke_workflow,
        ["sliding_friction=0.61", "wall_sliding_friction=0.27", "rolling_friction=0.13"],
    )
    text, _, dt = render_text(build_specs(workflow)[0])
    assert "coefficientFriction peratomtypepair 2 0.61 0.27 0.27 0.27" in text
    assert "coefficientRollingFriction peratomtypepair 2 0.13 0.3 0.3 0.3" in text
    assert f"timestep {dt}" in text
    assert text.count("model hertz tangential history rolling_friction epsd2") >= 6


@pytest.mark.parametrize("model", ["epsd", "epsd3"])
def test_epsd_models_get_their_extra_properties(smoke_workflow, model):
    workflow = load_workflow(smoke_workflow, [f"contact.rolling_model={model}"])
    text, _, _ = render_text(build_specs(workflow)[0])
    assert "coefficientRollingViscousDamping" in text
    assert ("rollingStiffness scalar" in text) == (model == "epsd3")


def test_engine_seeds_are_primes_above_10000(smoke_workflow):
    from orchestrator.seeds import engine_seeds, is_prime

    seeds = engine_seeds(7, 6)
    assert len(set(seeds)) == 6
    assert all(s > 10000 and is_prime(s) for s in seeds)
    assert engine_seeds(7, 6) == seeds
    assert engine_seeds(8, 6) != seeds
