import json

import pytest
import yaml

from orchestrator.calibrate.gsmc import GSMC
from orchestrator.cli.commands import main
from orchestrator.workflow.targets import Target
from tests.unit.analytic import SPACE, TRUTH, angle, drive, mass


@pytest.fixture
def workflow(smoke_workflow, tmp_path):
    data = yaml.safe_load(smoke_workflow.read_text())
    data["parameters"] = {k: {"low": lo, "high": hi} for k, (lo, hi) in SPACE.items()}
    data["experiments"][0]["targets"] = {
        "aor_deg": {"value": float(angle(TRUTH)), "error": 0.7},
        "heap_height_m": {"value": float(mass(TRUTH)), "error": 0.15},
    }
    data["calibration"] = {"method": "gsmc", "budget": 16, "batch": 2, "seed": 0}
    path = tmp_path / "wf.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def call(capsys, *argv) -> str:
    assert main(list(argv)) == 0
    return capsys.readouterr().out


def test_a_batch_script_loop_of_ask_and_tell_reaches_the_answer(workflow, tmp_path, capsys):
    state = tmp_path / "state.json"
    rounds = 0
    while True:
        batch = json.loads(call(capsys, "ask", str(workflow), "--state", str(state)))
        if not batch:
            break
        rounds += 1
        for params in batch:
            measures = {"aor_deg": float(angle(params)), "heap_height_m": float(mass(params))}
            call(
                capsys,
                "tell",
                str(workflow),
                "--state",
                str(state),
                "--params",
                json.dumps(params),
                "--measures",
                json.dumps(measures),
            )
    result = json.loads(call(capsys, "ask", str(workflow), "--state", str(state), "--result"))
    assert rounds >= 2
    assert result["verdict"] == "unique"
    assert result["runs"] == len(json.loads(state.read_text())["observations"]) <= 16
    for name, truth in TRUTH.items():
        assert abs(result["parameters"][name] - truth) < 0.1
    # rebuilt from the file at every ask, it stops where the loop that never stopped does
    # (before the state kept GSMC's rounds, its stop never fired and it ran to the budget)
    targets = {
        "aor_deg": Target(value=angle(TRUTH), error=0.7),
        "heap_height_m": Target(value=mass(TRUTH), error=0.15),
    }
    in_process = drive(
        GSMC(SPACE, targets, budget=16, batch=2, seed=0),
        measures={"aor_deg": angle, "heap_height_m": mass},
    )
    assert "inside its band" in in_process.stop_reason and in_process.runs < 16
    assert result["runs"] == in_process.runs
    assert result["parameters"] == pytest.approx(in_process.parameters, abs=0.01)


def test_tell_without_measures_or_failure_is_a_clear_error(workflow, tmp_path, capsys):
    params = json.dumps({"sliding_friction": 0.3, "rolling_friction": 0.2})
    status = main(["tell", str(workflow), "--state", str(tmp_path / "s.json"), "--params", params])
    assert status != 0
    assert "give the measures or failed=<kind>" in capsys.readouterr().err


def test_tell_a_failure_is_recorded(workflow, tmp_path, capsys):
    state = tmp_path / "s.json"
    params = json.dumps({"sliding_friction": 0.3, "rolling_friction": 0.2})
    call(
        capsys,
        "tell",
        str(workflow),
        "--state",
        str(state),
        "--params",
        params,
        "--failed",
        "unstable",
    )
    saved = json.loads(state.read_text())["observations"]
    assert saved == [{"parameters": json.loads(params), "measures": None, "failed": "unstable"}]


def test_a_multi_fidelity_batch_loop_runs_each_set_at_the_rung_ask_names(
    workflow, tmp_path, capsys
):
    """ask prints each set with its rung (level); tell takes the set back as printed. The
    cheap rung reads the angle 3 deg low: the answer must still be the faithful one."""
    data = yaml.safe_load(workflow.read_text())
    # The start (16 smoke and 4 faithful sets) costs 5.6 faithful runs; a budget of 7 adds
    # six rounds after it, the last with a faithful set, each a stateless ask that refits
    # every surface from the state file.
    data["calibration"] = {
        "method": "gsmc",
        "budget_cost": 7,
        "batch": 2,
        "seed": 0,
        "fidelities": [
            {"name": "smoke", "overrides": {}, "cost": 1.0},
            {"name": "faithful", "overrides": {}, "cost": 10.0},
        ],
    }
    workflow.write_text(yaml.safe_dump(data))
    state = tmp_path / "state.json"
    levels = set()
    while batch := json.loads(call(capsys, "ask", str(workflow), "--state", str(state))):
        for asked in batch:
            levels.add(asked["level"])
            low = 3.0 if asked["level"] == "smoke" else 0.0
            measures = {"aor_deg": float(angle(asked)) - low, "heap_height_m": float(mass(asked))}
            call(
                capsys,
                *("tell", str(workflow), "--state", str(state)),
                *("--params", json.dumps(asked), "--measures", json.dumps(measures)),
            )
    result = json.loads(call(capsys, "ask", str(workflow), "--state", str(state), "--result"))
    assert levels == {"smoke", "faithful"}
    told = json.loads(state.read_text())["observations"]
    assert {o["level"] for o in told} == levels
    assert result["runs_per_level"]["smoke"] > result["runs_per_level"]["faithful"] >= 1
    assert abs(float(angle(result["parameters"])) - float(angle(TRUTH))) <= 0.7


def test_a_level_told_to_a_single_rung_calibration_is_refused(workflow, tmp_path, capsys):
    params = json.dumps({"sliding_friction": 0.3, "rolling_friction": 0.2})
    measures = json.dumps({"aor_deg": 30.0, "heap_height_m": 3.0})
    argv = ["tell", str(workflow), "--state", str(tmp_path / "s.json"), "--params", params]
    status = main([*argv, "--measures", measures, "--level", "smoke"])
    assert status != 0
    err = capsys.readouterr().err
    assert "level='smoke'" in err and "calibration.fidelities" in err
    assert not (tmp_path / "s.json").exists()
