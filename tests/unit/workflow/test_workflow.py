import copy

import pytest
import yaml

from orchestrator.errors import ConfigError
from orchestrator.workflow.load import load_workflow


@pytest.fixture
def raw(smoke_workflow) -> dict:
    return yaml.safe_load(smoke_workflow.read_text())


def error_of(data, overrides=None) -> ConfigError:
    with pytest.raises(ConfigError) as info:
        load_workflow(data, overrides)
    return info.value


def test_the_smoke_workflow_is_valid(smoke_workflow):
    workflow = load_workflow(smoke_workflow)
    assert workflow.experiments[0].kind == "lifting_cylinder"
    assert workflow.parameters["rolling_friction"].high == 0.5


def test_reversed_bounds_name_the_field_and_both_values(raw):
    raw["parameters"] = {"rolling_friction": {"low": 0.6, "high": 0.2}}
    err = error_of(raw)
    assert "parameters.rolling_friction" in str(err)
    assert "low < high must hold, got low=0.6, high=0.2" in str(err)


def test_unknown_key_names_its_path_and_the_nearest_key(raw):
    raw["contact"]["rolling_fricton"] = 0.2
    err = error_of(raw)
    assert "contact.rolling_fricton: unknown key" in str(err)
    assert "did you mean 'rolling_friction'" in str(err)


def test_unknown_geometry_key_is_named_with_the_experiment_index(raw):
    raw["experiments"][0]["geometry"]["particle"] = 300
    err = error_of(raw)
    assert "experiments[0].geometry.particle: unknown key" in str(err)
    assert "'particles'" in str(err)


@pytest.mark.parametrize(
    ("path", "value", "rule"),
    [
        ("contact.restitution", 1.5, "less than or equal to 1"),
        ("contact.sliding_friction", -0.1, "greater than or equal to 0"),
        ("material.poisson_ratio", 0.5, "less than 0.5"),
        ("material.youngs_modulus", 1e6, "greater than or equal to 5000000"),
        ("material.density", 0, "greater than 0"),
        ("experiments.0.geometry.particles", 3, "greater than or equal to 50"),
    ],
)
def test_physical_checks_name_field_value_and_rule(raw, path, value, rule):
    err = error_of(raw, [f"{path}={value}"])
    shown = path.replace("experiments.0", "experiments[0]")
    assert shown in str(err)
    assert rule in str(err)
    assert f"got {value!r}" in str(err) or f"got {float(value)!r}" in str(err)


def test_parameter_bounds_obey_the_physical_checks(raw):
    raw["parameters"] = {"restitution": {"low": 0.2, "high": 1.4}}
    err = error_of(raw)
    assert "parameters.restitution.high" in str(err)


def test_unknown_parameter_lists_the_known_ones(raw):
    raw["parameters"] = {"roling_friction": {"low": 0.0, "high": 0.5}}
    err = error_of(raw)
    assert "parameters.roling_friction: unknown parameter" in str(err)
    assert "rolling_friction" in str(err)


def test_unknown_experiment_kind_lists_the_known_ones(raw):
    raw["experiments"][0]["kind"] = "lifting_cylnder"
    assert "known experiments: lifting_cylinder" in str(error_of(raw))


def test_schema_version_is_required(raw):
    del raw["schema_version"]
    assert "schema_version: required field is missing" in str(error_of(raw))


def test_targets_must_be_measures_of_the_experiment(raw):
    raw["experiments"][0]["targets"] = {"aor_degrees": {"value": 30, "error": 1}}
    assert "does not measure 'aor_degrees'" in str(error_of(raw))


def test_bare_parameter_and_dotted_override_set_the_same_value(raw):
    a = load_workflow(raw, ["rolling_friction=0.21"])
    b = load_workflow(raw, ["contact.rolling_friction=0.21"])
    assert a.contact.rolling_friction == b.contact.rolling_friction == 0.21


def test_override_of_an_unknown_bare_name_is_refused(raw):
    assert "--set rolling: not a parameter name" in str(error_of(raw, ["rolling=0.2"]))


def test_loading_never_mutates_its_input(raw):
    before = copy.deepcopy(raw)
    load_workflow(raw, ["rolling_friction=0.11", "experiments.0.geometry.particles=100"])
    assert raw == before


def test_with_values_validates_the_new_values(smoke_workflow):
    workflow = load_workflow(smoke_workflow)
    assert workflow.with_values({"sliding_friction": 0.7}).contact.sliding_friction == 0.7
    with pytest.raises(ConfigError, match=r"contact.restitution"):
        workflow.with_values({"restitution": 2.0})


def test_exactly_one_size_description(raw):
    raw["material"]["size_distribution"] = [{"radius": 0.002, "fraction": 1.0}]
    assert "exactly one of radius or size_distribution" in str(error_of(raw))


def test_size_fractions_must_sum_to_one(raw):
    del raw["material"]["radius"]
    raw["material"]["size_distribution"] = [
        {"radius": 0.002, "fraction": 0.5},
        {"radius": 0.003, "fraction": 0.3},
    ]
    assert "fractions must sum to 1, got 0.8" in str(error_of(raw))


def test_yaml_errors_name_the_file(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("schema_version: 1\nname: [unclosed\n")
    with pytest.raises(ConfigError, match=r"bad\.yaml: not valid YAML"):
        load_workflow(path)
