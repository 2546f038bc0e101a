"""``demcal analyse`` after the calibrator's code changed: the replay of its asks leaves the
ledger, and the analysis is told the runs the saved result recorded instead of
overwriting it with a shorter one (found when a staged run's check re-analysed its
44-run friction stage with a newer acquisition and wrote a 16-run result over it)."""

import json

import numpy as np

from orchestrator.calibrate import acquire
from tests.sweep_workflow import calibration_workflow


def replay_elsewhere(monkeypatch):
    """Make the acquisition propose other points than it did, as a code change would."""
    proposed = acquire.propose

    def elsewhere(*args, **kwargs):
        proposal = proposed(*args, **kwargs)
        proposal.points = np.clip(proposal.points + 0.137, 0.0, 1.0)
        return proposal

    monkeypatch.setattr(acquire, "propose", elsewhere)


def test_an_analysis_whose_replay_diverges_keeps_the_recorded_runs(tmp_path, monkeypatch):
    from orchestrator import api
    from tests.fake_engine import fake_engine

    engine = fake_engine(tmp_path / "engine")
    out = tmp_path / "out"
    gsmc = {"method": "gsmc", "budget": 8, "batch": 2, "initial": 4}
    calibration = api.calibrate(calibration_workflow(tmp_path, engine, gsmc), out=out, workers=2)
    ran = calibration.result.runs
    assert ran > 4  # it asked beyond its start, so a changed acquisition replays differently
    replay_elsewhere(monkeypatch)
    analysed = api.analyse(out)
    assert analysed.result.runs == ran
    assert analysed.result.parameters == calibration.result.parameters
    assert analysed.result.stop_reason == calibration.result.stop_reason
    saved = json.loads((out / "calibration" / "calibration.json").read_text())
    assert len(saved["observations"]) == ran
    assert len(saved["history"]) == len(calibration.result.extra["history"])


def test_a_multi_fidelity_analysis_from_the_saved_runs_keeps_their_measured_costs(
    tmp_path, monkeypatch
):
    """The fallback tells each saved run with its rung and measured particle-steps, so the
    rebuilt calibrator's costs are the run's, not 1 per run."""
    from orchestrator import api
    from tests.fake_engine import fake_engine
    from tests.unit.calibrate.test_multifidelity_loop import RUNGS

    engine = fake_engine(tmp_path / "engine")
    out = tmp_path / "out"
    gsmc = {"method": "gsmc", "initial": 4, "budget_cost": 10, "batch": 2, "fidelities": RUNGS}
    calibration = api.calibrate(calibration_workflow(tmp_path, engine, gsmc), out=out, workers=2)
    assert calibration.result.runs > sum(calibration.calibrator.initial_sizes)
    replay_elsewhere(monkeypatch)
    analysed = api.analyse(out)
    assert analysed.result.runs == calibration.result.runs
    measured = calibration.result.extra["cost_per_run"]
    assert measured == {"smoke": 5000 * 363.0, "faithful": 5000 * 363.0}
    assert analysed.result.extra["cost_per_run"] == measured
