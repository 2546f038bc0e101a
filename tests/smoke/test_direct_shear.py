"""Direct shear on the real engine: friction angle and cohesion respond to the contacts."""

import json
from pathlib import Path

import numpy as np
import pytest

from orchestrator.io.dump import read_dump
from orchestrator.io.series import read_series
from orchestrator.io.vtk import read_stl_triangles, read_vtp_triangles
from orchestrator.layout import RENDER_NAME, final_rig_vtp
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
    """Each cell keeps what the strike-off left of its pour (fewer particles than poured)
    and loses none after it: every particle ends in a cell's band, above the floor."""
    spec = build_specs(load_workflow(SMOKE))[0]
    _, scene, _ = render_text(spec)
    cells = scene.variables["cells"]
    for entry in boxes.values():
        frame = read_dump(Path(entry["run_dir"]) / "final.dump")
        y = frame.positions[:, 1]
        counts = [((y > c["yband_lo"]) & (y < c["yband_hi"])).sum() for c in cells]
        assert sum(counts) == len(frame)
        for n in counts:
            assert 0.5 * scene.variables["particles"] < n < scene.variables["particles"]
        assert frame.positions[:, 2].min() > 0


def test_the_sample_is_struck_off_at_its_height_so_the_plane_halves_it(boxes):
    """At the start of the shear each lid rests on a sample as tall as the geometry says
    (to a particle diameter), twice the height of the shear plane."""
    spec = build_specs(load_workflow(SMOKE))[0]
    v = render_text(spec)[1].variables
    for entry in boxes.values():
        series = read_series(Path(entry["run_dir"]) / v["series_file"])
        for cell in v["cells"]:
            top = series[f"lid_{cell['index']}"][0]
            assert abs(top - 2.0 * v["shear_plane"]) < 2.0 * spec.material.max_radius, top


def translation(run_dir: Path, mesh: str) -> np.ndarray:
    """How far ``mesh`` moved from its input STL to final_<mesh>.vtp, corner by corner."""
    start = read_stl_triangles(run_dir / f"{mesh}.stl")
    end = read_vtp_triangles(final_rig_vtp(run_dir, mesh))
    assert end.shape == start.shape, mesh
    return (end - start).reshape(-1, 3)


def assert_moved_by(moves: np.ndarray, by) -> None:
    """Every corner moved by ``by`` (m), to the 6 significant digits of the dump."""
    assert np.abs(moves - np.asarray(by)).max() < 1e-6, (moves.min(axis=0), moves.max(axis=0))


def test_the_rig_at_the_end_stands_where_the_shear_and_the_servo_left_it(boxes):
    """final_<mesh>.vtp: each lower half (box and flange) translated rigidly by
    -shear_speed * shear time along x, the upper half where it stood, and each lid lifted
    rigidly onto its sample, at the height the servo reported at the last sample (within
    what vel_max allows over one sample), resting on the top particles of its cell."""
    _, scene, _ = render_text(build_specs(load_workflow(SMOKE))[0])
    v = scene.variables
    for entry in boxes.values():
        run_dir = Path(entry["run_dir"])
        dt = json.loads((run_dir / RENDER_NAME).read_text())["timestep"]
        travel = v["shear_speed"] * v["shear_steps"] * dt
        assert travel > 0.005  # 6 mm: far above the 6 significant digits of the dump
        series = read_series(run_dir / v["series_file"])
        frame = read_dump(run_dir / "final.dump")
        for cell in v["cells"]:
            k = cell["index"]
            for mesh in (f"lower_{k}", f"lower_flange_{k}"):
                assert_moved_by(translation(run_dir, mesh), [-travel, 0.0, 0.0])
            assert_moved_by(translation(run_dir, f"upper_flange_{k}"), [0.0, 0.0, 0.0])
            lift = translation(run_dir, f"lid_{k}")
            assert_moved_by(lift, [0.0, 0.0, lift[0, 2]])  # rigid, vertical
            servo_step = v["servo_speed"] * v["sample_steps"] * dt
            assert abs(lift[0, 2] - series[f"lid_{k}"][-1]) <= servo_step + 1e-6
            in_cell = (frame.positions[:, 1] > cell["yband_lo"]) & (
                frame.positions[:, 1] < cell["yband_hi"]
            )
            top = (frame.positions[in_cell, 2] + frame.radii[in_cell]).max()
            # Pressed into the top particles (measured 0.10-0.14 r deep), not floating.
            assert abs(lift[0, 2] - top) < 0.5 * frame.radii.max(), (k, lift[0, 2], top)
        assert_moved_by(translation(run_dir, "upper"), [0.0, 0.0, 0.0])
