"""A multi-fidelity calibration through the run pipeline (fake engine, issue 17 item 5):
each rung's overrides reach its runs' decks, the level is told, and each run's cost is
its engine log's particle-steps."""

import json

import pytest

from orchestrator.errors import ConfigError
from orchestrator.workflow.load import load_workflow
from tests.sweep_workflow import calibration_workflow as shared_workflow
from tests.sweep_workflow import workflow_data

RUNGS = [
    {"name": "smoke", "overrides": {"experiment.geometry.particles": 100}},
    {"name": "faithful", "overrides": {"experiment.geometry.particles": 150}},
]


def calibration_workflow(tmp_path, engine, fidelities=RUNGS):
    calibration = {"method": "gsmc", "budget": 4, "fidelities": fidelities}
    return shared_workflow(tmp_path, engine, calibration)


def test_each_rung_runs_its_own_decks_tells_its_level_and_measures_its_cost(tmp_path):
    from orchestrator import api
    from tests.fake_engine import calls, fake_engine

    engine = fake_engine(tmp_path / "engine")
    out = tmp_path / "out"
    calibration = api.calibrate(calibration_workflow(tmp_path, engine), out=out, workers=2)
    cal = calibration.calibrator
    result = calibration.result
    runs = result.extra["runs_per_level"]
    assert runs["smoke"] > runs["faithful"] >= 2
    # the faithful start is nested in the cheap one: the same sets, other decks
    assert len(calls(engine)) == cal.runs == runs["smoke"] + runs["faithful"]
    particles = set()
    for spec in (out / "runs").glob("*/spec.json"):
        particles.add(json.loads(spec.read_text())["geometry"]["particles"])
    assert particles == {100, 150}
    # the fake engine logs 5000 steps of 363 atoms whatever the deck
    assert result.extra["cost_per_run"] == {"smoke": 5000 * 363.0, "faithful": 5000 * 363.0}
    assert "faithful-run equivalents" in result.stop_reason
    saved = json.loads((out / "calibration" / "calibration.json").read_text())
    told = [o["level"] for o in saved["observations"]]
    assert told.count("smoke") == runs["smoke"] and told.count("faithful") == runs["faithful"]
    # each run's measured cost is saved, so a calibrator rebuilt from the result costs alike
    assert {o["cost"] for o in saved["observations"]} == {5000 * 363.0}


def test_fidelities_need_gsmc_and_two_distinct_rungs(tmp_path):
    base = {"method": "gsmc", "fidelities": RUNGS[:1]}
    for calibration, match in (
        (base, "at least two rungs"),
        ({**base, "method": "factorial", "fidelities": RUNGS}, "needs method gsmc"),
    ):
        data = workflow_data(calibration=calibration, design=None)
        with pytest.raises(ConfigError, match=match):
            load_workflow(data)


def test_a_calibration_lists_the_warnings_its_runs_raised_counted(tmp_path):
    """Issue 18 item 2: the 150-sphere cylinder is under 10 particles across in every
    run; the result says so once, with the count, and the CLI prints it."""
    from orchestrator import api
    from orchestrator.cli.formatting import calibration as shown
    from tests.fake_engine import fake_engine

    engine = fake_engine(tmp_path / "engine")
    calibration = api.calibrate(
        calibration_workflow(tmp_path, engine), out=tmp_path / "out", workers=2
    )
    warned = calibration.to_json()["warnings"]
    runs = calibration.result.runs
    assert warned["particles_across"]["runs"] == runs > 0
    assert f"warning: particles_across in {runs} engine runs" in shown(calibration, "text")


def test_calibration_initial_sizes_the_cheapest_rungs_start(tmp_path):
    from orchestrator.calibrate.from_workflow import make_calibrator

    data = workflow_data(
        calibration={"method": "gsmc", "initial": 4, "fidelities": RUNGS}, design=None
    )
    data["experiments"][0]["targets"] = {"aor_deg": {"value": 30.0, "error": 1.0}}
    data["parameters"] = {"rolling_friction": {"low": 0.1, "high": 0.4}}
    calibrator = make_calibrator(load_workflow(data))
    assert calibrator.initial_sizes[0] == 4
    assert len(calibrator.ask()) == 4 + calibrator.initial_sizes[1]
