"""The contract every registered experiment keeps (CONVENTIONS: tests run over all)."""

import pytest

from orchestrator.experiments import REGISTRY, get_experiment
from orchestrator.inputs.parameters import PARAMETERS
from orchestrator.run.deck import render_text
from orchestrator.run.runspec import build_specs
from orchestrator.workflow.load import load_workflow
from tests.unit import synthetic

KINDS = sorted(REGISTRY)

#: A value each parameter can take that no default uses.
SENTINELS = {
    "sliding_friction": 0.4321,
    "rolling_friction": 0.1234,
    "restitution": 0.4567,
    "wall_sliding_friction": 0.3456,
    "wall_rolling_friction": 0.2345,
    "wall_restitution": 0.6789,
    "density": 2345.0,
    "youngs_modulus": 7.5e6,
    "poisson_ratio": 0.27,
}


def default_spec(kind: str, values: dict | None = None):
    workflow = load_workflow(
        {
            "schema_version": 1,
            "name": f"contract-{kind}",
            "material": {
                "radius": 0.0025,
                "density": 2500,
                "youngs_modulus": 5e6,
                "poisson_ratio": 0.3,
            },
            "experiments": [{"kind": kind}],
        }
    )
    return build_specs(workflow, values=values)[0]


def test_every_parameter_has_a_sentinel():
    assert set(SENTINELS) == set(PARAMETERS)


@pytest.mark.parametrize("kind", KINDS)
def test_template_renders_with_defaults_and_ends_with_the_final_dump(kind):
    text, scene, dt = render_text(default_spec(kind))
    assert dt > 0
    assert "DEMCAL_DONE" in text
    assert "write_dump" in text
    assert "thermo_modify lost error" in text
    for name in scene.files:
        assert name in text, f"{kind}: rig file {name} is written but not used"


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("name", sorted(SENTINELS))
def test_every_parameter_reaches_the_deck(kind, name):
    base, _, _ = render_text(default_spec(kind))
    changed, _, _ = render_text(default_spec(kind, {name: SENTINELS[name]}))
    assert changed != base, f"{kind}: parameter {name} does not change the deck"


@pytest.mark.parametrize("kind", KINDS)
def test_measures_accept_synthetic_outputs_and_return_every_declared_measure(kind):
    experiment = get_experiment(kind)
    spec = default_spec(kind)
    build = getattr(synthetic, f"synthetic_outputs_{kind}", None)
    assert build is not None, f"tests/unit/synthetic.py needs synthetic_outputs_{kind}"
    measures = experiment.evaluate(build(spec), spec)
    assert set(measures) == set(experiment.measures)


@pytest.mark.parametrize("kind", KINDS)
def test_geometry_is_strict(kind):
    geometry = get_experiment(kind).Geometry
    assert geometry.model_config.get("extra") == "forbid"
    assert geometry.model_config.get("frozen") is True
