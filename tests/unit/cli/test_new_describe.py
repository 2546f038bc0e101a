"""``demcal new`` and ``demcal describe`` on the command line."""

import json

import yaml

from orchestrator.cli.commands import main
from orchestrator.experiments.describe import describe_experiment


def test_new_then_check_accepts_the_file(tmp_path, capsys):
    path = tmp_path / "gravel.yaml"
    argv = ["new", "gravel", "--tests", "lifting_cylinder,draw_down", "--radius", "0.0025"]
    assert main([*argv, "--grade", "calibration", "-o", str(path)]) == 0
    assert f"wrote {path}" in capsys.readouterr().err
    assert main(["check", str(path)]) == 0
    assert "ok: gravel: 2 experiment(s)" in capsys.readouterr().out
    assert main([*argv, "-o", str(path)]) == 2
    assert "exists" in capsys.readouterr().err


def test_new_without_output_prints_the_yaml(capsys):
    assert main(["new", "sand", "--tests", "funnel", "--radius", "0.001"]) == 0
    data = yaml.safe_load(capsys.readouterr().out)
    assert data["material"]["radius"] == 0.001
    assert [e["kind"] for e in data["experiments"]] == ["funnel"]


def test_new_refuses_an_unknown_test_naming_the_known_ones(capsys):
    assert main(["new", "sand", "--tests", "funnel,hopper", "--radius", "0.001"]) == 2
    err = capsys.readouterr().err
    assert "unknown experiment 'hopper'" in err and "lifting_cylinder" in err


def test_describe_prints_geometry_measures_and_chapter(capsys):
    assert main(["describe", "lifting_cylinder"]) == 0
    out = capsys.readouterr().out
    rows = {line.split()[0]: line.split() for line in out.splitlines() if line.startswith("  ")}
    assert rows["lift_speed"][:3] == ["lift_speed", "0.025", "m/s"]
    assert rows["diameter"][:3] == ["diameter", "derived", "m"]
    assert rows["aor_deg"] == ["aor_deg", "deg"]
    assert "chapter: §1.6.2" in out


def test_describe_as_json_is_the_api_description(capsys):
    assert main(["describe", "draw_down", "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    described = describe_experiment("draw_down")
    assert [k["name"] for k in data["geometry"]] == [k.name for k in described.geometry]
    assert data["measures"] == described.measures
    assert main(["describe", "hopper"]) == 2
    assert "unknown experiment 'hopper'" in capsys.readouterr().err
