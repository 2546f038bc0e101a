"""SJKR cohesion is an additive contact option: off by default, on every contact when set."""

import pytest

from orchestrator.errors import ConfigError
from orchestrator.run.deck import render_text
from orchestrator.run.runspec import build_specs
from orchestrator.workflow.load import load_workflow

SMOKE = "workflows/bulk_density_smoke.yaml"


def deck(repo, *overrides):
    return render_text(build_specs(load_workflow(repo / SMOKE, list(overrides)))[0])[0]


def test_without_a_cohesion_model_the_deck_has_no_cohesion(repo):
    text = deck(repo)
    assert "cohesion" not in text


def test_sjkr_puts_the_energy_density_on_particle_pairs_and_the_model_on_every_wall(repo):
    text = deck(repo, "contact.cohesion_model=sjkr", "contact.cohesion_energy_density=5e4")
    assert "cohesionEnergyDensity peratomtypepair 2 50000.0 0.0 0.0 0.0" in text
    model_lines = [line for line in text.splitlines() if "model hertz" in line]
    assert model_lines and all("cohesion sjkr rolling_friction" in line for line in model_lines)


def test_a_negative_energy_density_names_the_field(repo):
    with pytest.raises(ConfigError, match=r"contact\.cohesion_energy_density"):
        deck(repo, "contact.cohesion_model=sjkr", "contact.cohesion_energy_density=-1")
