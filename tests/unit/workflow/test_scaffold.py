"""``demcal new``: the scaffold shows every geometry key with its default and meaning,
and ``demcal check`` accepts it as written, for every experiment and both grades."""

import re

import pytest
import yaml

from orchestrator import api
from orchestrator.errors import ConfigError
from orchestrator.experiments import REGISTRY
from orchestrator.experiments.describe import describe_experiment, geometry_keys
from orchestrator.workflow.load import load_workflow
from orchestrator.workflow.scaffold import smoke_workflow


def _geometry_lines(text: str, kind: str) -> dict[str, str]:
    """key -> its line, in the geometry block of the experiment ``kind``."""
    block = text.split(f"  - kind: {kind}\n", 1)[1].split("    targets:", 1)[0]
    return dict(re.findall(r"^      (\w+): (.*)$", block, re.M))


@pytest.mark.parametrize("kind", list(REGISTRY))
def test_a_smoke_scaffold_of_each_experiment_passes_check(kind):
    written = api.new_workflow("ore", [kind], 0.002, "smoke")
    workflow, _ = api.check_workflow(yaml.safe_load(written.text))
    assert [e.kind for e in workflow.experiments] == [kind]
    lines = _geometry_lines(written.text, kind)
    assert list(lines) == [k.name for k in geometry_keys(kind)]
    for key in geometry_keys(kind):
        assert key.meaning and key.meaning in lines[key.name], key.name


def test_a_calibration_scaffold_of_every_experiment_passes_check_with_their_defaults():
    kinds = list(REGISTRY)
    written = api.new_workflow("ore", kinds, 0.002, "calibration")
    workflow, _ = api.check_workflow(yaml.safe_load(written.text))
    assert [e.kind for e in workflow.experiments] == kinds
    for experiment in workflow.experiments:
        defaults = {k.name: k.default for k in geometry_keys(experiment.kind)}
        assert experiment.geometry == defaults, experiment.kind
        assert experiment.targets == {}


def test_the_smoke_grade_scales_the_ci_rig_to_the_given_radius():
    """The draw-down smoke rig is in metres for 2.5 mm particles: at half the radius
    every length halves (same size in particle diameters), counts stay."""
    smoke = load_workflow(smoke_workflow("draw_down"))
    ratio = 0.5
    text = api.new_workflow("ore", ["draw_down"], smoke.material.max_radius * ratio).text
    given = load_workflow(yaml.safe_load(text)).experiments[0].geometry
    for name, value in smoke.experiments[0].geometry.items():
        assert given[name] == pytest.approx(value * ratio, rel=1e-3), name


def test_the_target_placeholders_name_real_measures_and_validate_when_filled_in():
    text = api.new_workflow("ore", ["lifting_cylinder", "draw_down"], 0.0025).text
    assert "targets: {}" in text
    filled = text.replace("    targets: {}\n", "    targets:\n")
    filled = re.sub(
        r"^    #   (\w+): \{value: VALUE, error: ERROR\}",
        r"      \1: {value: 1.0, error: 0.1}",
        filled,
        flags=re.M,
    )
    workflow = load_workflow(yaml.safe_load(filled))
    lifting, draw_down = workflow.experiments
    assert "aor_deg" in lifting.targets and "shear_angle_upper_deg" in draw_down.targets
    for experiment in workflow.experiments:
        measures = describe_experiment(experiment.kind).measures
        assert set(experiment.targets) <= set(measures)
        assert all(t.value == 1.0 and t.error == 0.1 for t in experiment.targets.values())


def test_new_writes_a_file_and_refuses_to_overwrite_it(tmp_path):
    path = tmp_path / "ore.yaml"
    written = api.new_workflow("ore", ["funnel"], 0.0025, out=path)
    assert written.path == path and path.read_text() == written.text
    with pytest.raises(ConfigError, match="exists"):
        api.new_workflow("ore", ["funnel"], 0.0025, out=path)
    api.new_workflow("ore", ["cone"], 0.0025, out=path, overwrite=True)
    assert "kind: cone" in path.read_text()


@pytest.mark.parametrize(
    ("material", "tests", "radius", "grade", "message"),
    [
        ("my ore", ["funnel"], 0.0025, "smoke", r"MATERIAL: 'my ore' is not a name"),
        ("ore", ["funnel", "hopper"], 0.0025, "smoke", r"unknown experiment 'hopper'; known: "),
        ("ore", [], 0.0025, "smoke", r"--tests: name at least one"),
        ("ore", ["funnel", "funnel"], 0.0025, "smoke", r"names an experiment twice"),
        ("ore", ["funnel"], 0.0, "smoke", r"--radius: 0.0 m; a particle radius > 0 m"),
        ("ore", ["funnel"], float("nan"), "smoke", r"--radius: nan m"),
        ("ore", ["funnel"], 0.0025, "fine", r"--grade: 'fine'; allowed: smoke, calibration"),
    ],
)
def test_bad_input_is_refused_naming_field_value_and_what_is_allowed(
    material, tests, radius, grade, message
):
    with pytest.raises(ConfigError, match=message):
        api.new_workflow(material, tests, radius, grade)


def test_describe_reads_keys_units_and_meanings_from_the_geometry_model():
    description = api.describe("lifting_cylinder")
    keys = {k.name: k for k in description.geometry}
    assert (keys["lift_speed"].default, keys["lift_speed"].unit) == (0.025, "m/s")
    assert keys["lift_speed"].meaning == "speed the cylinder is lifted at"
    assert keys["diameter"].default is None and keys["diameter"].unit == "m"
    assert keys["particles"].unit == ""
    assert description.measures["aor_deg"] == "deg"
    assert description.measures["max_overlap_ratio"] == "1"
    assert "§1.6.2" in description.chapter


@pytest.mark.parametrize("kind", list(REGISTRY))
def test_every_experiment_documents_its_geometry_and_its_chapter(kind):
    description = describe_experiment(kind)
    assert re.search(r"§1\.\d|Table 1\.\d", description.chapter)
    assert description.summary
    undocumented = [k.name for k in description.geometry if not k.meaning]
    assert undocumented == []
