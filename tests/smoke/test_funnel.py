"""The funnel test on the real engine: 1000 particles through a 7-diameter outlet."""

import math
from pathlib import Path

import numpy as np
import pytest

from orchestrator.io.dump import read_dump
from orchestrator.io.enginelog import parse_log
from orchestrator.io.series import read_series
from orchestrator.layout import LOG_NAME
from tests.conftest import REPO
from tests.smoke.cli_run import mean, paired_differences, run_paired

pytestmark = pytest.mark.engine

SMOKE = REPO / "workflows" / "funnel_smoke.yaml"
PARTICLES = 1000
OUTLET = 0.035
DIAMETER = 0.005
#: Engine seeds, the same at both rolling frictions (paired).
SEEDS = (1, 2)


@pytest.fixture(scope="module")
def paired(tmp_path_factory) -> dict[float, list[dict]]:
    """The smoke deck at rolling friction 0.1 and 0.4, sliding friction 0.5, each at SEEDS."""
    levels = {rf: [f"rolling_friction={rf}", "sliding_friction=0.5"] for rf in (0.1, 0.4)}
    return run_paired(SMOKE, tmp_path_factory, levels, SEEDS)


@pytest.fixture(scope="module")
def pours(paired) -> dict[float, dict]:
    """The first seed's runs, for the checks that each single run must pass."""
    return {rf: runs[0] for rf, runs in paired.items()}


def test_both_funnels_empty_into_a_heap(pours):
    for entry in pours.values():
        assert entry["status"] == "complete"
        m = entry["measures"]
        assert m["flowed"] is True and m["heap_formed"] is True
        assert m["particles_funnel"] == 0 and m["mass_funnel_kg"] == 0.0
        assert 10.0 < m["aor_deg"] < 40.0


def test_rolling_friction_raises_the_poured_angle_by_4_degrees_over_two_paired_seeds(paired):
    """Measured (bench/trend_scatter.py, seeds 1-5): 10.6, 7.5, 11.6, 7.6, 7.2 deg, a paired
    difference of 8.9 +- 2.1 deg (sd), SE 1.45 over 2 seeds: 4.0 deg <= 8.9 - 3 SE = 4.6.
    (One seed would allow only 2.8 deg.)"""
    differences = paired_differences(paired[0.1], paired[0.4], "aor_deg")
    assert mean(differences) >= 4.0, f"rolling 0.4 - 0.1 per seed: {differences} deg"


def test_every_inserted_particle_is_in_the_funnel_or_on_the_floor_throughout(pours):
    for entry in pours.values():
        run_dir = Path(entry["run_dir"])
        summary = parse_log((run_dir / LOG_NAME).read_text())
        assert summary.inserted == PARTICLES and not summary.has("DEMCAL_DELETE")
        series = read_series(run_dir / "series.txt")
        assert np.all(series["n_funnel"] + series["n_floor"] == PARTICLES)
        frame = read_dump(run_dir / "final.dump")
        assert len(frame) == len(set(frame.ids.tolist())) == PARTICLES


def test_the_discharge_rate_and_time_agree_with_beverloo_and_the_mass(pours):
    """Beverloo's W = C rho_b sqrt(g) (D0 - k d)^2.5 with C = 0.58, k = 1.5 and a poured
    packing of 0.6 predicts the rate within a factor of 2 (the funnel is conical, not the
    flat-bottomed bin of the law), and the 95 % time is close to 0.95 M / W: no trickle."""
    beverloo = 0.58 * 0.6 * 2500 * math.sqrt(9.81) * (OUTLET - 1.5 * DIAMETER) ** 2.5
    for entry in pours.values():
        m = entry["measures"]
        series = read_series(Path(entry["run_dir"]) / "series.txt")
        total = float(series["mass_total"][0])
        assert 0.5 < m["mass_flow_rate_kg_s"] / beverloo < 2.0
        assert 0.8 < m["discharge_time_s"] * m["mass_flow_rate_kg_s"] / (0.95 * total) < 1.3


def test_the_heap_rests_on_the_floor_under_the_outlet(pours):
    for entry in pours.values():
        frame = read_dump(Path(entry["run_dir"]) / "final.dump")
        speed = np.linalg.norm(frame.velocities, axis=1)
        assert np.sqrt(np.mean(speed**2)) < 0.005 and np.mean(speed > 0.02) < 0.01
        assert (frame.positions[:, 2] - frame.radii).min() > -1e-4
        top = frame.positions[:, 2] > np.quantile(frame.positions[:, 2], 0.9)
        assert np.linalg.norm(frame.positions[top, :2].mean(axis=0)) < OUTLET / 2
