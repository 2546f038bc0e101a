"""Confined compression on the real engine: stiffness follows the particles' modulus."""

from pathlib import Path

import numpy as np
import pytest

from orchestrator.io.dump import read_dump
from orchestrator.io.series import read_series
from orchestrator.run.deck import render_text
from orchestrator.run.runspec import build_specs
from orchestrator.workflow.load import load_workflow
from tests.conftest import REPO
from tests.smoke.cli_run import run_workflow

pytestmark = pytest.mark.engine

SMOKE = REPO / "workflows" / "confined_compression_smoke.yaml"
MODULI = (5.0e6, 2.0e7)


@pytest.fixture(scope="module")
def tests_by_modulus(tmp_path_factory) -> dict[float, dict]:
    return {
        e: run_workflow(SMOKE, tmp_path_factory.mktemp(f"E{e:g}"), f"youngs_modulus={e}")[0]
        for e in MODULI
    }


def test_the_piston_reaches_the_peak_stress_and_comes_back_unloaded(tests_by_modulus):
    for entry in tests_by_modulus.values():
        assert entry["status"] == "complete"
        m = entry["measures"]
        assert m["max_stress_pa"] == pytest.approx(5000.0, rel=0.05)
        assert 0.0 < m["residual_strain"] < m["max_strain"] < 0.3
        series = read_series(Path(entry["run_dir"]) / "compression.txt")
        unloading = series["phase"] < 0
        assert series["force"][unloading][-1] < 0.02 * series["force"].max()


def test_stiffness_rises_with_youngs_modulus(tests_by_modulus):
    soft, stiff = (tests_by_modulus[e]["measures"] for e in MODULI)
    assert stiff["bulk_stiffness_loading_pa"] > 1.3 * soft["bulk_stiffness_loading_pa"]
    assert stiff["bulk_stiffness_unloading_pa"] > 1.3 * soft["bulk_stiffness_unloading_pa"]
    assert stiff["max_strain"] < soft["max_strain"]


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
