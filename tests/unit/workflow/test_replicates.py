"""Targets from lab replicates: value = mean, error = Student-t half-width or the floor."""

import json
import math

import pytest
import yaml

from orchestrator.errors import ConfigError
from orchestrator.workflow.load import load_workflow
from orchestrator.workflow.replicates import band
from orchestrator.workflow.targets import Target

#: mean 31.2, sample variance (0^2 + 0.7^2 + 0.8^2 + 0.1^2) / 3 = 0.38
REPLICATES = [31.2, 30.5, 32.0, 31.1]
S = math.sqrt(0.38)
T_975_3 = 3.182446305284263  # Student-t, 97.5 % quantile, 3 degrees of freedom


def workflow_with(smoke_workflow, tmp_path, target) -> dict:
    data = yaml.safe_load(smoke_workflow.read_text())
    data["experiments"][0]["targets"] = {"aor_deg": target}
    return data


def test_value_is_the_mean_and_error_the_student_t_half_width():
    target = Target.model_validate({"replicates": REPLICATES, "confidence": 0.95})
    assert target.value == pytest.approx(31.2)
    assert target.error == pytest.approx(T_975_3 * S / 2.0, rel=1e-9)  # sqrt(4) = 2
    b = target.band
    assert (b.n, b.t) == (4, pytest.approx(T_975_3, rel=1e-12))
    assert b.std == pytest.approx(S)
    assert target.replicates == tuple(REPLICATES)


def test_confidence_defaults_to_95_percent_and_a_wider_confidence_widens_the_band():
    default = Target.model_validate({"replicates": REPLICATES})
    assert default.confidence == 0.95
    assert default.error == pytest.approx(T_975_3 * S / 2.0, rel=1e-9)
    # t_{0.995, 3} = 5.84091 (tables)
    wide = Target.model_validate({"replicates": REPLICATES, "confidence": 0.99})
    assert wide.error == pytest.approx(5.84091 * S / 2.0, rel=1e-6)


def test_the_instrument_error_is_the_floor_of_the_band():
    tight = [30.0, 30.1, 30.0, 30.1, 30.05]
    floored = Target.model_validate({"replicates": tight, "error_floor": 0.5})
    assert floored.value == pytest.approx(30.05)
    assert floored.error == 0.5
    assert floored.band.half_width < 0.5 and floored.band.floored
    loose = Target.model_validate({"replicates": REPLICATES, "error_floor": 0.5})
    assert loose.error == pytest.approx(T_975_3 * S / 2.0, rel=1e-9)
    assert not loose.band.floored


@pytest.mark.parametrize(
    ("target", "field", "words"),
    [
        ({"replicates": REPLICATES, "value": 30.0}, "value", "drop value"),
        ({"replicates": REPLICATES, "error": 1.0}, "error", "error_floor"),
        ({"replicates": [31.0]}, "replicates", "at least 2"),
        ({"replicates": []}, "replicates", "at least 2"),
        ({"replicates": [31.0, "x"]}, "replicates", "list of numbers"),
        ({"replicates": REPLICATES, "confidence": 1.5}, "replicates", "between 0 and 1"),
        ({"value": 30.0, "error": 1.0, "confidence": 0.9}, "confidence", "replicates"),
        ({"value": 30.0, "error": 1.0, "error_floor": 0.2}, "error_floor", "replicates"),
        ({"replicates": REPLICATES, "replicates_csv": "a.csv"}, "replicates_csv", "one of"),
    ],
)
def test_refusals_name_the_field(smoke_workflow, tmp_path, target, field, words):
    data = workflow_with(smoke_workflow, tmp_path, target)
    with pytest.raises(ConfigError, match=words) as err:
        load_workflow(data)
    assert err.value.field == f"experiments[0].targets.aor_deg.{field}"
    assert f"targets.aor_deg.{field}" in str(err.value)


@pytest.mark.parametrize("bad", [".nan", ".inf", "-.inf"])
def test_non_finite_replicates_are_refused(smoke_workflow, tmp_path, bad):
    text = smoke_workflow.read_text().replace(
        "targets: {aor_deg: {value: 30.0, error: 1.0}}",
        f"targets: {{aor_deg: {{replicates: [30.0, {bad}, 31.0]}}}}",
    )
    path = tmp_path / "wf.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=r"aor_deg\.replicates"):
        load_workflow(path)
    # built directly, without the workflow's finiteness pass, it is refused too
    with pytest.raises(ValueError, match="finite"):
        Target.model_validate({"replicates": [30.0, float(bad.replace(".", "")), 31.0]})


@pytest.mark.parametrize(
    "text",
    [
        "aor\n31.2\n30.5\n32.0\n31.1\n",
        "31.2\n30.5\n\n32.0\n31.1",
        "angle (deg)\r\n31.2\r\n30.5\r\n32.0\r\n31.1\r\n",
    ],
)
def test_replicates_from_a_csv_beside_the_workflow(smoke_workflow, tmp_path, text):
    (tmp_path / "lab").mkdir()
    (tmp_path / "lab" / "aor.csv").write_text(text)
    data = workflow_with(smoke_workflow, tmp_path, {"replicates_csv": "lab/aor.csv"})
    path = tmp_path / "wf.yaml"
    path.write_text(yaml.safe_dump(data))
    target = load_workflow(path).experiments[0].targets["aor_deg"]
    assert target.replicates == tuple(REPLICATES)
    assert target.value == pytest.approx(31.2)
    assert target.error == pytest.approx(T_975_3 * S / 2.0, rel=1e-9)
    assert target.measured_from == str(tmp_path / "lab" / "aor.csv")


@pytest.mark.parametrize(
    ("text", "words"),
    [("aor\n31.2\nthirty\n", "line 3 is not a number"), ("31.2,30.5\n32.0,31.1\n", "one column")],
)
def test_a_malformed_csv_says_which_line(smoke_workflow, tmp_path, text, words):
    (tmp_path / "aor.csv").write_text(text)
    data = workflow_with(smoke_workflow, tmp_path, {"replicates_csv": "aor.csv"})
    path = tmp_path / "wf.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=words):
        load_workflow(path)


def test_a_missing_csv_is_a_clear_error(smoke_workflow, tmp_path):
    data = workflow_with(smoke_workflow, tmp_path, {"replicates_csv": "none.csv"})
    path = tmp_path / "wf.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=r"none\.csv.*cannot read"):
        load_workflow(path)


def test_a_dumped_workflow_loads_again_with_the_same_band(smoke_workflow, tmp_path):
    """workflow.json and the stages' sub-workflows carry the derived value and error."""
    data = workflow_with(smoke_workflow, tmp_path, {"replicates": REPLICATES, "error_floor": 0.1})
    first = load_workflow(data)
    dumped = json.loads(json.dumps(first.model_dump(mode="json", exclude_unset=True)))
    assert dumped["experiments"][0]["targets"]["aor_deg"]["replicates"] == REPLICATES
    again = load_workflow(dumped).experiments[0].targets["aor_deg"]
    assert again == first.experiments[0].targets["aor_deg"]


def test_a_plain_target_dumps_without_replicate_fields():
    """Stage stamps hash the full dump: targets without replicates must not change it."""
    assert Target(value=30.0, error=1.0).model_dump() == {
        "value": 30.0,
        "error": 1.0,
        "px_per_m": None,
        "roi": None,
        "measured_from": None,
    }


def test_a_calibration_uses_the_band_of_the_replicates(smoke_workflow, tmp_path):
    from orchestrator.calibrate.from_workflow import calibration_targets, make_calibrator

    data = workflow_with(smoke_workflow, tmp_path, {"replicates": REPLICATES})
    data["calibration"] = {"method": "factorial", "levels": 3}
    workflow = load_workflow(data)
    target = calibration_targets(workflow)["aor_deg"]
    assert (target.value, target.error) == (
        pytest.approx(31.2),
        pytest.approx(T_975_3 * S / 2.0, rel=1e-9),
    )
    calibrator = make_calibrator(workflow)
    assert calibrator.targets["aor_deg"].error == pytest.approx(T_975_3 * S / 2.0, rel=1e-9)


def test_several_photos_are_replicates_measured_by_the_image_algorithm(smoke_workflow, tmp_path):
    import cv2

    from tests.unit.synthetic import heap_photo

    angles = [29.0, 31.0, 33.0]
    for k, angle in enumerate(angles):
        cv2.imwrite(str(tmp_path / f"heap{k}.png"), heap_photo(angle, angle, seed=k + 1))
    data = workflow_with(
        smoke_workflow,
        tmp_path,
        {"photos": [f"heap{k}.png" for k in range(3)], "error_floor": 0.5},
    )
    path = tmp_path / "wf.yaml"
    path.write_text(yaml.safe_dump(data))
    target = load_workflow(path).experiments[0].targets["aor_deg"]
    assert target.replicates == pytest.approx(angles, abs=1.0)
    measured = band(target.replicates)
    assert target.value == pytest.approx(measured.mean)
    assert target.error == pytest.approx(max(measured.half_width, 0.5))
    assert target.error > 2.0  # three angles 2 degrees apart: t_{0.975,2} * 2 / sqrt(3) ~ 5
    assert target.measured_from.count(".png") == 3
    with pytest.raises(ConfigError, match="takes no photo"):
        load_workflow(
            workflow_with(smoke_workflow, tmp_path, {"photos": ["a.png"], "photo": "b.png"})
        )
