"""The rotating-drum test on the real engine: a thin drum with 500 particles."""

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from orchestrator.io.dump import read_dump_frames
from orchestrator.io.enginelog import parse_log
from orchestrator.io.series import read_series
from orchestrator.io.vtk import read_stl_triangles, read_vtp_triangles
from orchestrator.layout import LOG_NAME, RENDER_NAME, final_rig_vtp
from orchestrator.run.deck import render_text
from orchestrator.run.runspec import build_specs
from orchestrator.workflow.load import load_workflow
from tests.conftest import REPO
from tests.smoke.cli_run import mean, paired_differences, run_paired

pytestmark = pytest.mark.engine

SMOKE = REPO / "workflows" / "rotating_drum_smoke.yaml"
PARTICLES = 500
#: Engine seeds, the same at both sliding frictions (paired).
SEEDS = (1, 2, 3)


@pytest.fixture(scope="module")
def paired(tmp_path_factory) -> dict[float, list[dict]]:
    """The smoke deck at sliding friction 0.2 and 0.7 (rolling friction 0.02), each at
    SEEDS, keeping the measured frames (a run keeps only its final frame by default)."""
    data = yaml.safe_load(SMOKE.read_text())
    data["output"] = {"keep_dumps": "all"}
    workflow = tmp_path_factory.mktemp("workflow") / SMOKE.name
    workflow.write_text(yaml.safe_dump(data))
    levels = {mu: [f"sliding_friction={mu}"] for mu in (0.2, 0.7)}
    return run_paired(workflow, tmp_path_factory, levels, SEEDS)


@pytest.fixture(scope="module")
def drums(paired) -> dict[float, dict]:
    """The first seed's runs, for the checks that each single run must pass."""
    return {mu: runs[0] for mu, runs in paired.items()}


def test_both_runs_complete_in_the_rolling_regime_with_a_plausible_angle(drums):
    for entry in drums.values():
        assert entry["status"] == "complete"
        measures = entry["measures"]
        assert 1e-4 < measures["froude"] < 1e-2
        assert measures["frames_measured"] == 6
        assert 20.0 < measures["dynamic_aor_deg"] < 50.0


def test_sliding_friction_raises_the_dynamic_angle_over_three_paired_seeds(paired):
    """Measured (bench/trend_scatter.py, seeds 1-5): 9.7, 4.9, 7.5, 3.8, 5.5 deg, a paired
    difference of 6.3 +- 2.3 deg (sd), SE 1.33 over the 3 seeds run here: 2.0 <= 6.3 - 3 SE
    = 2.3.
    (One seed would allow no margin: 6.3 - 3 sd < 0.)"""
    differences = paired_differences(paired[0.2], paired[0.7], "dynamic_aor_deg")
    assert mean(differences) >= 2.0, f"sliding 0.7 - 0.2 per seed: {differences} deg"


def test_every_inserted_particle_stays_inside_the_closed_drum(drums):
    for entry in drums.values():
        run_dir = Path(entry["run_dir"])
        summary = parse_log((run_dir / LOG_NAME).read_text())
        assert summary.inserted == PARTICLES
        assert not summary.has("DEMCAL_DELETE")
        counts = read_series(run_dir / "counts.txt")
        assert np.all(counts["inside"] == PARTICLES) and np.all(counts["atoms"] == PARTICLES)
        assert entry["measures"]["particles_in_drum"] == entry["measures"]["particles"]


def test_the_measured_frames_show_a_turning_bed_with_a_flat_surface(drums):
    """The surface angle agrees with the tilt of the bed's centroid (a flat chord puts the
    centroid on its perpendicular through the axis), and the bed moves with the drum."""
    for entry in drums.values():
        frames = read_dump_frames(Path(entry["run_dir"]) / "frames.dump")
        tilt = np.mean(
            [
                np.degrees(np.arctan2(-f.positions[:, 0].mean(), -f.positions[:, 2].mean()))
                for f in frames
            ]
        )
        assert abs(abs(tilt) - entry["measures"]["dynamic_aor_deg"]) < 4.0
        speeds = [np.linalg.norm(f.velocities, axis=1).mean() for f in frames]
        assert min(speeds) > 0.01


def about_y(points: np.ndarray, angle: float) -> np.ndarray:
    """``points`` turned by ``angle`` (rad) about the y axis, right-handed."""
    c, s = np.cos(angle), np.sin(angle)
    x, y, z = points[..., 0], points[..., 1], points[..., 2]
    return np.stack([c * x + s * z, y, -s * x + c * z], axis=-1)


def test_the_drum_at_the_end_has_turned_by_omega_t_from_its_start(drums):
    """final_drum.vtp (the engine's dump mesh/stl of the drum after the last step) is the
    input drum.stl turned about the axis by omega * (spin-up + measured time), triangle
    by triangle: the rig stands where the particles of final.vtp saw it."""
    _, scene, _ = render_text(build_specs(load_workflow(SMOKE))[0])
    v = scene.variables
    for entry in drums.values():
        run_dir = Path(entry["run_dir"])
        dt = json.loads((run_dir / RENDER_NAME).read_text())["timestep"]
        angle = v["angular_velocity"] * (v["spin_up_steps"] + v["measure_steps"]) * dt
        start = read_stl_triangles(run_dir / v["mesh_file"])
        end = read_vtp_triangles(final_rig_vtp(run_dir, "drum"))
        assert end.shape == start.shape
        # The dump writes 6 significant digits: 1e-6 m is 2e-5 rad at the drum's radius.
        assert np.abs(end - about_y(start, angle)).max() < 1e-6
        assert np.abs(end - start).max() > 0.1 * v["drum_radius"]  # it did turn
        rim = np.hypot(start[..., 0], start[..., 2]) > 0.5 * v["drum_radius"]
        turned = np.arctan2(end[..., 0], end[..., 2]) - np.arctan2(start[..., 0], start[..., 2])
        turned = np.degrees(np.angle(np.exp(1j * turned[rim])))
        assert np.abs(turned - np.degrees(angle)).max() < 1e-3, (turned.mean(), angle)
