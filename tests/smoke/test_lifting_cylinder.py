"""The lifting-cylinder test on the real engine, reduced to 500 particles."""

import json
from pathlib import Path

import numpy as np
import pytest

from orchestrator.io.dump import read_dump
from orchestrator.io.vtk import read_stl_triangles, read_vtp_triangles
from orchestrator.layout import RENDER_NAME, final_rig_vtp
from orchestrator.run.deck import render_text
from orchestrator.run.runspec import build_specs
from orchestrator.workflow.load import load_workflow
from tests.conftest import REPO
from tests.smoke.cli_run import mean, paired_differences, run_paired

pytestmark = pytest.mark.engine

SMOKE = REPO / "workflows" / "lifting_cylinder_smoke.yaml"
#: Engine seeds, the same at both rolling frictions (paired); the margin below is set
#: for three (mean - 3 SE).
SEEDS = (1, 2, 3)


@pytest.fixture(scope="module")
def paired(tmp_path_factory) -> dict[float, list[dict]]:
    """The smoke deck at rolling friction 0.1 and 0.4, sliding friction 0.5, each at SEEDS."""
    levels = {rf: [f"rolling_friction={rf}", "sliding_friction=0.5"] for rf in (0.1, 0.4)}
    return run_paired(SMOKE, tmp_path_factory, levels, SEEDS)


@pytest.fixture(scope="module")
def heaps(paired) -> dict[float, dict]:
    """The first seed's runs, for the checks that each single run must pass."""
    return {rf: runs[0] for rf, runs in paired.items()}


def test_both_runs_complete_with_a_heap_in_the_plausible_range(heaps):
    for entry in heaps.values():
        assert entry["status"] == "complete"
        assert entry["measures"]["heap_formed"] is True
        assert 15.0 < entry["measures"]["aor_deg"] < 50.0


def test_rolling_friction_raises_the_angle_by_2_1_degrees_over_three_paired_seeds(paired):
    """Measured (bench/trend_scatter.py, seeds 1-5): 7.7, 5.2, 9.2, 4.8, 3.7 deg, a paired
    difference of 6.1 +- 2.3 deg (sd), SE 2.3 / sqrt(3) = 1.33 over the 3 seeds run here:
    2.1 deg <= 6.1 - 3 SE = 2.1. One seed could not hold any margin (6.1 - 3 sd < 0)."""
    differences = paired_differences(paired[0.1], paired[0.4], "aor_deg")
    assert mean(differences) >= 2.1, f"rolling 0.4 - 0.1 per seed: {differences} deg"


def test_every_inserted_particle_is_in_the_final_frame_at_rest_on_the_floor(heaps):
    for entry in heaps.values():
        run_dir = Path(entry["run_dir"])
        frame = read_dump(run_dir / "final.dump")
        assert "inserted 500 particle templates" in (run_dir / "log.liggghts").read_text()
        assert len(frame) == len(set(frame.ids.tolist())) == entry["measures"]["particles"] == 500
        assert np.linalg.norm(frame.velocities, axis=1).max() < 0.05
        assert (frame.positions[:, 2] - frame.radii).min() > -1e-4


def test_the_cylinder_was_lifted_the_material_spread_beyond_it(heaps):
    for entry in heaps.values():
        frame = read_dump(Path(entry["run_dir"]) / "final.dump")
        center = frame.positions[:, :2].mean(axis=0)
        spread = np.linalg.norm(frame.positions[:, :2] - center, axis=1)
        cylinder_radius = 0.0205
        assert (spread > cylinder_radius + 0.0025).mean() > 0.2
        assert entry["measures"]["heap_radius_m"] > cylinder_radius


def test_the_cylinder_is_written_at_the_top_of_its_lift_before_it_is_removed(heaps):
    """final_cylinder.vtp, the cylinder where the deck removes it: the input cylinder.stl
    lifted rigidly by lift_speed * lift time (the lift distance), and kept although a run
    keeps only its final frame by default."""
    _, scene, _ = render_text(build_specs(load_workflow(SMOKE))[0])
    v = scene.variables
    for entry in heaps.values():
        run_dir = Path(entry["run_dir"])
        dt = json.loads((run_dir / RENDER_NAME).read_text())["timestep"]
        lift = v["lift_speed"] * v["lift_steps"] * dt
        assert lift == pytest.approx(v["lift_distance"], rel=0.01)
        start = read_stl_triangles(run_dir / v["mesh_file"])
        moves = (read_vtp_triangles(final_rig_vtp(run_dir, "cylinder")) - start).reshape(-1, 3)
        assert np.abs(moves - [0.0, 0.0, lift]).max() < 1e-6, (moves.min(0), moves.max(0))
        assert not list(run_dir.glob("lift_cylinder_*"))  # the lift's frames were pruned
