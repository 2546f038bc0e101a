"""A 3x3 factorial calibration on the real engine, against targets the deck itself made."""

import json

import pytest
import yaml

from orchestrator.api import analyse, calibrate, run_once
from orchestrator.sweep.ledger import Ledger
from tests.conftest import REPO

pytestmark = pytest.mark.engine

CENTER = {"sliding_friction": 0.5, "rolling_friction": 0.3}


def workflow_with(targets: dict) -> dict:
    data = yaml.safe_load((REPO / "workflows" / "lifting_cylinder_smoke.yaml").read_text())
    data["experiments"][0]["geometry"]["particles"] = 300
    data["experiments"][0]["targets"] = targets
    data["parameters"] = {
        "sliding_friction": {"low": 0.3, "high": 0.7},
        "rolling_friction": {"low": 0.1, "high": 0.5},
    }
    data["calibration"] = {"method": "factorial", "levels": 3}
    data["executor"] = {"kind": "local", "workers": 2}
    return data


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory):
    probe = workflow_with({})
    (truth,) = run_once(
        probe,
        [f"{k}={v}" for k, v in CENTER.items()],
        out=tmp_path_factory.mktemp("truth"),
    )
    assert truth.status == "complete", truth.failure_reason
    targets = {
        "aor_deg": {"value": truth.measures["aor_deg"], "error": 1.0},
        "heap_radius_m": {"value": truth.measures["heap_radius_m"], "error": 0.002},
    }
    out = tmp_path_factory.mktemp("calibration")
    return calibrate(workflow_with(targets), out=out), out


def test_the_grid_ran_once_and_the_answer_is_near_the_point_that_made_the_targets(calibrated):
    calibration, out = calibrated
    result = calibration.result
    assert result.runs == 9 and result.failed == 0
    assert result.verdict in {"unique", "ambiguous"}
    for name, value in CENTER.items():
        low, high = result.analysis.extents[name]
        assert low <= value <= high, f"{name}: {value} outside the feasible {low}..{high}"
        assert abs(result.parameters[name] - value) <= 0.2  # one grid cell
    saved = json.loads((out / "calibration" / "calibration.json").read_text())
    assert saved["verdict"] == result.verdict
    assert (out / "calibration" / "calibration.png").stat().st_size > 10_000


def test_analyse_redoes_the_answer_from_the_ledger_without_running(calibrated):
    calibration, out = calibrated
    with Ledger.of(out, create=False) as ledger:
        before = ledger.counts()
    again = analyse(out)
    with Ledger.of(out, create=False) as ledger:
        assert ledger.counts() == before
    assert again.result.verdict == calibration.result.verdict
    assert again.result.parameters == pytest.approx(calibration.result.parameters)


def test_gsmc_on_the_engine_finds_the_rolling_friction_that_made_the_target(tmp_path):
    data = workflow_with({})
    (truth,) = run_once(data, ["rolling_friction=0.3"], out=tmp_path / "truth")
    data["parameters"] = {"rolling_friction": {"low": 0.05, "high": 0.5}}
    data["experiments"][0]["targets"] = {
        "aor_deg": {"value": truth.measures["aor_deg"], "error": 1.0}
    }
    data["calibration"] = {"method": "gsmc", "budget": 8, "batch": 2, "initial": 4}
    calibration = calibrate(data, out=tmp_path / "gsmc")
    result = calibration.result
    assert result.runs <= 8
    low, high = result.analysis.extents["rolling_friction"]
    assert low <= 0.3 <= high
    assert abs(result.analysis.predicted["aor_deg"] - truth.measures["aor_deg"]) <= 1.0
    assert (tmp_path / "gsmc" / "calibration" / "convergence.png").exists()
