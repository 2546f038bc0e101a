"""Direct shear on the real engine: friction angle and cohesion respond to the contacts."""

from pathlib import Path

import numpy as np
import pytest

from orchestrator.io.dump import read_dump
from orchestrator.run.deck import render_text
from orchestrator.run.runspec import build_specs
from orchestrator.workflow.load import load_workflow
from tests.conftest import REPO
from tests.smoke.cli_run import run_workflow

pytestmark = pytest.mark.engine

SMOKE = REPO / "workflows" / "direct_shear_smoke.yaml"
#: label -> overrides.
#:
#: No trend is asserted here; both were measured on paired seeds 1-5 (bench/
#: trend_scatter.py) and neither holds a margin at 3 SE affordably: sliding friction 0.7
#: against 0.2 moved the internal friction angle by 12.1, 2.1, 2.6, 0.8, 23.7 deg
#: (8.3 +- 9.7 deg; a 4 deg margin would take ~50 seeds a setting), and SJKR at 1e5 J/m3
#: against none moved the cohesion intercept by 454, 527, 233, -179, -474 Pa (112 +- 428
#: Pa: reversed on two seeds). Three 8 d cells fit a line through noise; the trends live
#: in that bench script.
CASES = {"mu0.2": ["sliding_friction=0.2"]}


@pytest.fixture(scope="module")
def boxes(tmp_path_factory) -> dict[str, dict]:
    return {
        label: run_workflow(SMOKE, tmp_path_factory.mktemp(label.replace("+", "_")), *values)[0]
        for label, values in CASES.items()
    }


def test_the_friction_angle_is_that_of_a_granular_bed(boxes):
    angle = boxes["mu0.2"]["measures"]["internal_friction_angle_deg"]
    assert 15.0 < angle < 60.0, f"mu 0.2: {angle:.1f} deg"


def test_cohesion_is_small_without_a_cohesion_model(boxes):
    m = boxes["mu0.2"]["measures"]
    assert abs(m["cohesion_pa"]) < 0.2 * np.mean(m["peak_shear_stress_pa"]), m


def test_the_normal_stress_at_the_shear_plane_follows_the_lid_load(boxes):
    for entry in boxes.values():
        sigma = entry["measures"]["normal_stress_pa"]
        assert sigma == sorted(sigma)
        assert sigma[0] > 1000.0  # the lid load plus the upper half's weight
        assert all(abs(d) < 0.002 for d in entry["measures"]["dilatancy_m"])


def test_every_particle_stays_in_its_cell(boxes):
    spec = build_specs(load_workflow(SMOKE))[0]
    _, scene, _ = render_text(spec)
    cells = scene.variables["cells"]
    for entry in boxes.values():
        frame = read_dump(Path(entry["run_dir"]) / "final.dump")
        assert len(frame) == len(cells) * scene.variables["particles"]
        y = frame.positions[:, 1]
        for cell in cells:
            inside = (y > cell["yband_lo"]) & (y < cell["yband_hi"])
            assert inside.sum() == scene.variables["particles"]
        assert frame.positions[:, 2].min() > 0
