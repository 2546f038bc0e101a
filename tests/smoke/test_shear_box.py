"""The shear box (ledge) test on the real engine, as a thin slab (shear_box_smoke.yaml)."""

from pathlib import Path

import numpy as np
import pytest

from orchestrator.io.dump import read_dump
from orchestrator.io.enginelog import parse_log
from orchestrator.io.series import read_series
from tests.conftest import REPO
from tests.smoke.cli_run import run_levels

pytestmark = pytest.mark.engine

SMOKE = REPO / "workflows" / "shear_box_smoke.yaml"


@pytest.fixture(scope="module")
def slumped(tmp_path_factory) -> dict[float, dict]:
    """The smoke deck at rolling friction 0.1 and 0.4, sliding friction 0.5."""
    runs = run_levels(
        SMOKE, tmp_path_factory, "rolling_friction", (0.1, 0.4), "sliding_friction=0.5"
    )
    assert all(entry["status"] == "complete" for entry in runs.values()), runs
    return runs


def test_a_failure_surface_is_left_in_the_box(slumped):
    for entry in slumped.values():
        m = entry["measures"]
        assert 25.0 < m["shear_angle_deg"] < 65.0
        assert m["particles_remaining"] > 0
        assert m["particles_deleted"] > 0


def test_rolling_friction_raises_the_shear_angle_and_the_remaining_mass(slumped):
    low, high = slumped[0.1]["measures"], slumped[0.4]["measures"]
    assert high["shear_angle_deg"] - low["shear_angle_deg"] >= 3.0, (low, high)
    assert high["mass_remaining_kg"] > 1.05 * low["mass_remaining_kg"]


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
