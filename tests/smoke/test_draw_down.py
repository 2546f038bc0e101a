"""The draw-down test on the real engine, as a thin slab (workflows/draw_down_smoke.yaml)."""

import math
from pathlib import Path

import numpy as np
import pytest

from orchestrator.io.dump import read_dump
from orchestrator.io.enginelog import parse_log
from orchestrator.io.series import read_series
from tests.conftest import REPO
from tests.smoke.cli_run import mean, paired_differences, run_paired, run_workflow

pytestmark = pytest.mark.engine

SMOKE = REPO / "workflows" / "draw_down_smoke.yaml"
#: Engine seeds, the same at both rolling frictions (paired). Seed 4 arches at rolling
#: 0.4 (the slot is 5 d: no flow, no lower heap), so it is none of them. Two seeds: each
#: run takes ~25 s, and the margins below are set for two (mean - 3 SE).
SEEDS = (1, 2)


def run(out: Path, *overrides: str) -> dict:
    (entry,) = run_workflow(SMOKE, out, *overrides)
    assert entry["status"] == "complete", entry
    return entry


@pytest.fixture(scope="module")
def paired(tmp_path_factory) -> dict[float, list[dict]]:
    """The smoke deck at rolling friction 0.1 and 0.4, sliding friction 0.5, each at SEEDS."""
    levels = {rf: [f"rolling_friction={rf}", "sliding_friction=0.5"] for rf in (0.1, 0.4)}
    runs = run_paired(SMOKE, tmp_path_factory, levels, SEEDS)
    assert all(e["status"] == "complete" for entries in runs.values() for e in entries), runs
    return runs


@pytest.fixture(scope="module")
def drained(paired) -> dict[float, dict]:
    """The first seed's runs, for the checks that each single run must pass."""
    return {rf: runs[0] for rf, runs in paired.items()}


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


def test_rolling_friction_raises_the_lower_box_angle_over_two_paired_seeds(paired):
    """Measured (bench/trend_scatter.py, seeds 1-3 and 5; seed 4 arched): 3.1, 4.1, 6.6,
    3.5 deg, a paired difference of 4.3 +- 1.6 deg (sd), SE 1.6 / sqrt(2) = 1.13 over the
    2 seeds run here: 0.9 deg <= 4.3 - 3 SE = 0.9. (One seed would allow no margin:
    4.3 - 3 sd < 0.)"""
    differences = paired_differences(paired[0.1], paired[0.4], "aor_lower_deg")
    assert mean(differences) >= 0.9, f"rolling 0.4 - 0.1 per seed: {differences} deg"


def test_rolling_friction_holds_more_material_in_the_upper_box(paired):
    """Measured as above: upper shear angle 20.6, 13.7, 12.6, 12.0 deg steeper, 14.7 +- 4.0
    (sd), SE 2.8 over 2 seeds: 6.0 <= 14.7 - 3 SE = 6.2. Upper mass ratio 1.15, 1.18,
    1.15, 1.10 where it flowed (1.82 where it arched), 1.15 +- 0.03, SE 0.023 over 2
    seeds: 1.05 <= 1.15 - 3 SE = 1.08."""
    upper = paired_differences(paired[0.1], paired[0.4], "shear_angle_upper_deg")
    assert mean(upper) >= 6.0, f"rolling 0.4 - 0.1 per seed: {upper} deg"
    ratios = [
        high["measures"]["mass_upper_kg"] / low["measures"]["mass_upper_kg"]
        for low, high in zip(paired[0.1], paired[0.4], strict=True)
    ]
    assert mean(ratios) > 1.05, ratios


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
