"""workflows/multifidelity_example.yaml on the real engine (issue 17): a 300-sphere and a
500-sphere lifting cylinder as the two rungs of one GSMC calibration of rolling friction.

What must hold: each rung's runs are its own decks, costed from their engine logs in
proportion to their particles; the cheap rung starts the design and the faithful one
runs too, and the answer is the faithful rung's; the faithful surface rises with rolling
friction, as the angle of repose does (bench/trend_scatter.py: +6.1 +- 2.3 deg from
rolling 0.1 to 0.4 at 500 spheres); and the report shows both rungs' surfaces. Whether
the region holds the target's rolling friction (0.25) is not asserted: at this size one
run scatters 2.3 deg against a 2 deg band and a 3-seed target, and a CI run found the
region at 0.33-0.40 ("unique"), as the staged gravel run found GSMC's overconfident.
"""

import json

import numpy as np
import pytest

from orchestrator.api import calibrate, report
from orchestrator.layout import CALIBRATION_DIR
from tests.conftest import REPO

pytestmark = pytest.mark.engine

EXAMPLE = REPO / "workflows" / "multifidelity_example.yaml"
CHEAP, FAITHFUL = "particles_300", "particles_500"


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory):
    out = tmp_path_factory.mktemp("multifidelity") / "out"
    # CI runs two test files at once: one engine here
    return calibrate(EXAMPLE, ["executor.workers=1"], out=out), out


def test_each_rung_runs_its_own_decks_and_is_costed_by_its_particle_steps(calibrated):
    calibration, out = calibrated
    extra = calibration.result.extra
    assert calibration.result.failed == 0
    runs = extra["runs_per_level"]
    assert runs[CHEAP] >= 4 and runs[FAITHFUL] >= 2  # the example's start: 4 cheap, 2 faithful
    particles = {
        json.loads(p.read_text())["geometry"]["particles"] for p in out.glob("runs/*/spec.json")
    }
    assert particles == {300, 500}
    ratio = extra["cost_per_run"][CHEAP] / extra["cost_per_run"][FAITHFUL]
    assert 0.4 < ratio < 0.85, extra["cost_per_run"]  # 300/500 particles, similar steps
    # the last round (a batch of 2) may cross the budget by its own cost, at most 2 faithful runs
    assert extra["cost"] <= extra["budget_cost"] + 2.0


def test_the_faithful_surface_rises_with_rolling_friction(calibrated):
    calibration, _ = calibrated
    surface = calibration.calibrator.surfaces()["aor_deg"]
    (low, high), _ = surface.predict_mean_level(np.array([[0.0], [1.0]]), -1)
    assert high - low > 2.5, (low, high)
    assert surface.rho[0] > 0  # the cheap deck's angle follows the faithful one


def test_the_answer_is_the_faithful_rungs_and_meets_its_target(calibrated):
    calibration, out = calibrated
    result = calibration.result
    saved = json.loads((out / CALIBRATION_DIR / "calibration.json").read_text())
    faithful = [o["parameters"] for o in saved["observations"] if o["level"] == FAITHFUL]
    assert result.extra["best_observed"]["parameters"] in faithful
    surface = calibration.calibrator.surfaces()["aor_deg"]
    answer = calibration.calibrator.space.to_unit([result.parameters])
    (predicted,), _ = surface.predict_mean_level(answer, -1)
    target = calibration.calibrator.targets["aor_deg"]
    assert abs(predicted - target.value) <= target.error, (result.parameters, predicted)


def test_the_report_shows_both_rungs(calibrated):
    _, out = calibrated
    assert (out / CALIBRATION_DIR / "fidelity_levels.png").exists()
    html = next(p for p in report(out) if p.suffix == ".html").read_text()
    assert "fidelity_levels.png" in html
