"""The shear box (ledge) test on the real engine, as a thin slab (shear_box_smoke.yaml)."""

from pathlib import Path

import numpy as np
import pytest

from orchestrator.io.dump import read_dump
from orchestrator.io.enginelog import parse_log
from orchestrator.io.series import read_series
from tests.conftest import REPO
from tests.smoke.cli_run import mean, paired_differences, run_paired

pytestmark = pytest.mark.engine

SMOKE = REPO / "workflows" / "shear_box_smoke.yaml"
#: Engine seeds, the same at both rolling frictions (paired); the margin below is set
#: for three (mean - 3 SE).
SEEDS = (1, 2, 3)


@pytest.fixture(scope="module")
def paired(tmp_path_factory) -> dict[float, list[dict]]:
    """The smoke deck at rolling friction 0.1 and 0.4, sliding friction 0.5, each at SEEDS."""
    levels = {rf: [f"rolling_friction={rf}", "sliding_friction=0.5"] for rf in (0.1, 0.4)}
    runs = run_paired(SMOKE, tmp_path_factory, levels, SEEDS)
    assert all(e["status"] == "complete" for entries in runs.values() for e in entries), runs
    return runs


@pytest.fixture(scope="module")
def slumped(paired) -> dict[float, dict]:
    """The first seed's runs, for the checks that each single run must pass."""
    return {rf: runs[0] for rf, runs in paired.items()}


def test_a_failure_surface_is_left_in_the_box(slumped):
    for entry in slumped.values():
        m = entry["measures"]
        assert 25.0 < m["shear_angle_deg"] < 65.0
        assert m["particles_remaining"] > 0
        assert m["particles_deleted"] > 0


def test_rolling_friction_raises_the_shear_angle_over_three_paired_seeds(paired):
    """Measured (bench/trend_scatter.py, seeds 1-5): 5.7, 10.0, 9.3, 4.0, 12.0 deg, a paired
    difference of 8.2 +- 3.3 deg (sd), SE 3.3 / sqrt(3) = 1.9 over the 3 seeds run here:
    2.4 deg <= 8.2 - 3 SE = 2.5.
    (One seed scatters 3.3 deg: no single-seed margin holds.)"""
    differences = paired_differences(paired[0.1], paired[0.4], "shear_angle_deg")
    assert mean(differences) >= 2.4, f"rolling 0.4 - 0.1 per seed: {differences} deg"


def test_rolling_friction_keeps_more_mass_in_the_box_on_every_seed(paired):
    """Measured ratios 1.24, 1.13, 1.22, 1.19, 1.26: 1.21 +- 0.05 (sd), so even one seed
    holds 1.05 (<= 1.21 - 3 sd = 1.06); asserted on each seed run."""
    for low, high in zip(paired[0.1], paired[0.4], strict=True):
        ratio = high["measures"]["mass_remaining_kg"] / low["measures"]["mass_remaining_kg"]
        assert ratio > 1.05, (low["measures"], high["measures"])


def test_every_inserted_particle_is_in_the_box_falling_or_deleted(slumped):
    for entry in slumped.values():
        run_dir = Path(entry["run_dir"])
        m = entry["measures"]
        frame = read_dump(run_dir / "final.dump")
        inserted = parse_log((run_dir / "log.liggghts").read_text()).inserted
        assert inserted > 500
        assert (
            inserted == m["particles_remaining"] + m["particles_falling"] + m["particles_deleted"]
        )
        assert len(frame) == m["particles_remaining"] + m["particles_falling"]
        assert np.linalg.norm(frame.velocities, axis=1).mean() < 0.02


def test_the_mass_that_left_the_box_is_the_mass_deleted_below_the_ledge(slumped):
    for entry in slumped.values():
        run_dir = Path(entry["run_dir"])
        series = read_series(run_dir / "series.txt")
        tally = read_series(run_dir / "tally.txt")
        m = entry["measures"]
        left = series["mass_box"][0] - m["mass_remaining_kg"]
        assert np.isclose(tally["deleted_mass"][-1], left, rtol=1e-3)
        assert np.all(np.diff(series["deleted_mass"]) >= 0.0)
