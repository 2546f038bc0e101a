"""Confined compression on the real engine: stiffness follows the particles' modulus."""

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
from tests.smoke.cli_run import mean, run_paired

pytestmark = pytest.mark.engine

SMOKE = REPO / "workflows" / "confined_compression_smoke.yaml"
MODULI = (5.0e6, 2.0e7)
#: Engine seeds, the same at both moduli (paired).
SEEDS = (1, 2)


@pytest.fixture(scope="module")
def paired(tmp_path_factory) -> dict[float, list[dict]]:
    levels = {e: [f"youngs_modulus={e}"] for e in MODULI}
    return run_paired(SMOKE, tmp_path_factory, levels, SEEDS)


@pytest.fixture(scope="module")
def tests_by_modulus(paired) -> dict[float, dict]:
    """The first seed's runs, for the checks that each single run must pass."""
    return {e: runs[0] for e, runs in paired.items()}


def test_the_piston_reaches_the_peak_stress_and_comes_back_unloaded(tests_by_modulus):
    for entry in tests_by_modulus.values():
        assert entry["status"] == "complete"
        m = entry["measures"]
        assert m["max_stress_pa"] == pytest.approx(5000.0, rel=0.05)
        assert 0.0 < m["residual_strain"] < m["max_strain"] < 0.3
        series = read_series(Path(entry["run_dir"]) / "compression.txt")
        unloading = series["phase"] < 0
        assert series["force"][unloading][-1] < 0.02 * series["force"].max()


def test_unloading_stiffness_rises_with_youngs_modulus_over_two_paired_seeds(paired):
    """Measured (bench/trend_scatter.py, paired seeds 1-5), 2e7 over 5e6 Pa: unloading
    stiffness ratio 1.60, 1.95, 2.22, 1.74, 2.06, 1.92 +- 0.25 (sd), SE 0.18 over 2 seeds:
    1.3 <= 1.92 - 3 SE = 1.39 (Hertz alone would give 4^(2/3) = 2.5). The loading
    stiffness (1.53 +- 0.34: rearrangement, not contact stiffness) and the peak strain
    (0.024 +- 0.022 lower, reversed on seed 5) scatter too much to hold any margin."""
    ratios = [
        stiff["measures"]["bulk_stiffness_unloading_pa"]
        / soft["measures"]["bulk_stiffness_unloading_pa"]
        for soft, stiff in zip(*(paired[e] for e in MODULI), strict=True)
    ]
    assert mean(ratios) > 1.3, ratios


def test_unloading_is_stiffer_than_loading(tests_by_modulus):
    for entry in tests_by_modulus.values():
        m = entry["measures"]
        assert m["bulk_stiffness_unloading_pa"] > 1.5 * m["bulk_stiffness_loading_pa"]


def test_every_particle_stays_in_the_cylinder_under_the_piston(tests_by_modulus):
    _, scene, _ = render_text(build_specs(load_workflow(SMOKE))[0])
    for entry in tests_by_modulus.values():
        frame = read_dump(Path(entry["run_dir"]) / "final.dump")
        assert len(frame) == scene.variables["particles"]
        rho = np.hypot(frame.positions[:, 0], frame.positions[:, 1])
        assert rho.max() < 10 * frame.radii.max()
        assert frame.positions[:, 2].min() > 0


def test_the_piston_at_the_end_is_where_the_unloading_left_it(tests_by_modulus):
    """final_piston.vtp is the input piston.stl translated rigidly along the axis to its
    start (bed height + clearance) less the travel of the series' last sample; it rose a
    little more after that sample (at most one sample's travel), and it rests on the
    unloaded bed. The cylinder stands where it was."""
    _, scene, _ = render_text(build_specs(load_workflow(SMOKE))[0])
    v = scene.variables
    for entry in tests_by_modulus.values():
        run_dir = Path(entry["run_dir"])
        dt = json.loads((run_dir / RENDER_NAME).read_text())["timestep"]
        start = read_stl_triangles(run_dir / v["piston_file"])
        moves = (read_vtp_triangles(final_rig_vtp(run_dir, "piston")) - start).reshape(-1, 3)
        lift = moves[0, 2]
        # rigid and along z, to the 6 significant digits of the dump (x, y up to 0.03 m)
        assert np.abs(moves - [0.0, 0.0, lift]).max() < 1e-6
        series = read_series(run_dir / v["series_file"])
        at_last_sample = series["bed_height"][-1] + v["piston_clearance"] - series["travel"][-1]
        one_sample = v["piston_speed"] * v["sample_steps"] * dt
        assert -1e-6 <= lift - at_last_sample <= one_sample + 1e-6, (lift, at_last_sample)
        assert series["travel"].max() - series["travel"][-1] > 10 * one_sample  # it came back
        frame = read_dump(run_dir / "final.dump")
        top = (frame.positions[:, 2] + frame.radii).max()
        assert abs(lift - top) < 0.25 * frame.radii.max(), (lift, top)
        cylinder = read_stl_triangles(run_dir / v["cylinder_file"])
        end = read_vtp_triangles(final_rig_vtp(run_dir, "cylinder"))
        assert np.abs(end - cylinder).max() < 1e-6
