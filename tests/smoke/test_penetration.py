"""The penetration test on the real engine: the force grows with depth.

(Sliding friction 0.2 against 0.7 changed the force gradient by only ~15 % in this
small bed, within its seed scatter, so no friction ordering is asserted.)"""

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

SMOKE = REPO / "workflows" / "penetration_smoke.yaml"


@pytest.fixture(scope="module")
def pushes(tmp_path_factory) -> dict[str, dict]:
    return {"smoke": run_workflow(SMOKE, tmp_path_factory.mktemp("push"))[0]}


def test_the_force_grows_with_depth(pushes):
    for entry in pushes.values():
        forces = entry["measures"]["penetration_force_n"]
        assert forces[-1] > forces[1] > forces[0] >= 0.0
        assert entry["measures"]["force_at_final_depth_n"] == forces[-1]
        assert entry["measures"]["force_gradient_n_m"] > 0.0


def test_the_rod_left_a_hole_and_every_particle_stayed_in_the_cylinder(pushes):
    _, scene, _ = render_text(build_specs(load_workflow(SMOKE))[0])
    v = scene.variables
    for entry in pushes.values():
        frame = read_dump(Path(entry["run_dir"]) / "final.dump")
        assert len(frame) == v["particles"]
        rho = np.hypot(frame.positions[:, 0], frame.positions[:, 1])
        assert rho.max() < v["cylinder_radius"]
        top = frame.positions[:, 2].max()
        near_axis = rho < 0.5 * 3 * 2 * frame.radii.max()  # inside the rod's radius
        assert frame.positions[near_axis, 2].max() < top - 4 * frame.radii.max()
