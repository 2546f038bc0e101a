"""The draw-down test on the real engine, as a thin slab (workflows/draw_down_smoke.yaml)."""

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

SMOKE = REPO / "workflows" / "draw_down_smoke.yaml"


def run(out: Path, *overrides: str) -> dict:
    (entry,) = run_workflow(SMOKE, out, *overrides)
    assert entry["status"] == "complete", entry
    return entry


@pytest.fixture(scope="module")
def drained(tmp_path_factory) -> dict[float, dict]:
    """The smoke deck at rolling friction 0.1 and 0.4, sliding friction 0.5."""
    runs = run_levels(
        SMOKE, tmp_path_factory, "rolling_friction", (0.1, 0.4), "sliding_friction=0.5"
    )
    assert all(entry["status"] == "complete" for entry in runs.values()), runs
    return runs


def inserted(run_dir: Path) -> int:
    return parse_log((run_dir / "log.liggghts").read_text()).inserted


def test_material_drains_into_a_heap_and_leaves_failure_surfaces(drained):
    for entry in drained.values():
        m = entry["measures"]
        assert m["flowed"] is True
        assert 20.0 < m["aor_lower_deg"] < 45.0
        assert 25.0 < m["shear_angle_upper_deg"] < 65.0
        assert m["mass_flow_rate_kg_s"] > 0.0
        assert 0.2 < m["mass_lower_kg"] / (m["mass_upper_kg"] + m["mass_lower_kg"]) < 0.8


def test_rolling_friction_raises_the_lower_box_angle(drained):
    low, high = drained[0.1]["measures"], drained[0.4]["measures"]
    assert high["aor_lower_deg"] - low["aor_lower_deg"] >= 1.5, (low, high)


def test_rolling_friction_holds_more_material_in_the_upper_box(drained):
    low, high = drained[0.1]["measures"], drained[0.4]["measures"]
    assert high["shear_angle_upper_deg"] > low["shear_angle_upper_deg"] + 6.0
    assert high["mass_upper_kg"] > 1.05 * low["mass_upper_kg"]


def test_every_inserted_particle_is_in_one_of_the_boxes_at_rest(drained):
    for entry in drained.values():
        run_dir = Path(entry["run_dir"])
        m = entry["measures"]
        frame = read_dump(run_dir / "final.dump")
        count = inserted(run_dir)
        assert count > 500
        assert count == len(frame) == m["particles_upper"] + m["particles_lower"]
        assert np.linalg.norm(frame.velocities, axis=1).mean() < 0.02


def test_the_mass_passing_the_slot_is_what_the_lower_box_holds(drained):
    for entry in drained.values():
        run_dir = Path(entry["run_dir"])
        series = read_series(run_dir / "series.txt")
        m = entry["measures"]
        total = series["mass_upper"] + series["mass_lower"]
        assert np.allclose(total, total[0])
        assert series["mass_lower"][0] == 0.0
        assert np.all(np.diff(series["mass_lower"]) >= 0.0)
        assert math.isclose(series["mass_lower"][-1], m["mass_lower_kg"], rel_tol=1e-4)


def test_a_slot_two_particles_wide_arches_and_is_reported_as_no_flow(tmp_path):
    entry = run(tmp_path, "experiments.0.geometry.opening_width=0.01")
    m = entry["measures"]
    assert m["flowed"] is False
    assert m["mass_flow_rate_kg_s"] == 0.0
    assert math.isnan(m["aor_lower_deg"])
    assert m["mass_upper_kg"] > 0.9 * (m["mass_upper_kg"] + m["mass_lower_kg"])
