"""The discharge test on the real engine (workflows/discharge_smoke.yaml)."""

import math
from pathlib import Path

import numpy as np
import pytest

from orchestrator.io.dump import read_dump
from orchestrator.io.enginelog import parse_log
from orchestrator.io.series import read_series
from tests.conftest import REPO
from tests.smoke.cli_run import run_levels, run_workflow

pytestmark = pytest.mark.engine

SMOKE = REPO / "workflows" / "discharge_smoke.yaml"
ORIFICES = (0.04, 0.03)  # m: 8 and 6 particle diameters


def run(out: Path, orifice: float) -> dict:
    (entry,) = run_workflow(SMOKE, out, f"experiments.0.geometry.orifice_diameter={orifice}")
    assert entry["status"] == "complete", entry
    return entry


@pytest.fixture(scope="module")
def discharged(tmp_path_factory) -> dict[float, dict]:
    runs = run_levels(SMOKE, tmp_path_factory, "experiments.0.geometry.orifice_diameter", ORIFICES)
    assert all(entry["status"] == "complete" for entry in runs.values()), runs
    return runs


def test_the_bin_empties_down_to_its_dead_zones(discharged):
    for entry in discharged.values():
        m = entry["measures"]
        assert m["flowed"] is True
        assert 0.0 < m["discharge_time_s"] < 3.0
        assert 1300 < m["bulk_density_kg_m3"] < 1600
        assert 0 < m["particles_remaining"] < m["particles_deleted"]


def test_a_smaller_orifice_discharges_slower(discharged):
    """One seed suffices. Measured (bench/trend_scatter.py, paired seeds 1-5), 6 d against
    8 d: flow-rate ratio 0.45 +- 0.06 (sd), so 0.7 >= 0.45 + 3 sd = 0.62; discharge time
    0.54 +- 0.14 s longer and remaining mass 0.025 +- 0.006 kg more, both above 0 + 3 sd."""
    wide, narrow = (discharged[d]["measures"] for d in ORIFICES)
    assert narrow["mass_flow_rate_kg_s"] < 0.7 * wide["mass_flow_rate_kg_s"], (wide, narrow)
    assert narrow["discharge_time_s"] > wide["discharge_time_s"]
    assert narrow["mass_remaining_kg"] > wide["mass_remaining_kg"]


def test_every_inserted_particle_is_in_the_bin_falling_or_deleted(discharged):
    for entry in discharged.values():
        run_dir = Path(entry["run_dir"])
        m = entry["measures"]
        inserted = parse_log((run_dir / "log.liggghts").read_text()).inserted
        frame = read_dump(run_dir / "final.dump")
        assert inserted > 1000
        assert (
            inserted == m["particles_remaining"] + m["particles_falling"] + m["particles_deleted"]
        )
        assert len(frame) == m["particles_remaining"] + m["particles_falling"]
        assert np.linalg.norm(frame.velocities, axis=1).mean() < 0.02


def test_the_mass_that_left_the_bin_is_the_mass_deleted_below_it(discharged):
    for entry in discharged.values():
        run_dir = Path(entry["run_dir"])
        series = read_series(run_dir / "series.txt")
        tally = read_series(run_dir / "tally.txt")
        left = series["mass_bin"][0] - entry["measures"]["mass_remaining_kg"]
        assert math.isclose(tally["deleted_mass"][-1], left, rel_tol=1e-3)
        assert np.all(np.diff(series["mass_bin"]) <= 0.0)


def test_an_orifice_four_particles_wide_arches_and_is_reported_as_no_flow(tmp_path):
    m = run(tmp_path, 0.02)["measures"]
    assert m["flowed"] is False
    assert m["mass_flow_rate_kg_s"] == 0.0
    assert math.isnan(m["discharge_time_s"])
    assert m["particles_remaining"] > 0.9 * (m["particles_remaining"] + m["particles_deleted"])
