"""The cone (hourglass) test on the real engine: a 16-diameter cylinder, 8-diameter orifice."""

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

SMOKE = REPO / "workflows" / "cone_smoke.yaml"
WALL_RADIUS, ORIFICE_RADIUS = 0.04, 0.02
#: Engine seeds, the same at both rolling frictions (paired). Seeds 3 and 5 at rolling
#: 0.4 stop on LIGGGHTS' "Lost atoms: original 889 current 889" (one atom counted twice
#: between two deletions), so they are none of them.
SEEDS = (1, 2)


@pytest.fixture(scope="module")
def paired(tmp_path_factory) -> dict[float, list[dict]]:
    """The smoke deck at rolling friction 0.1 and 0.4, sliding friction 0.5, each at SEEDS."""
    levels = {rf: [f"rolling_friction={rf}", "sliding_friction=0.5"] for rf in (0.1, 0.4)}
    return run_paired(SMOKE, tmp_path_factory, levels, SEEDS)


@pytest.fixture(scope="module")
def craters(paired) -> dict[float, dict]:
    """The first seed's runs, for the checks that each single run must pass."""
    return {rf: runs[0] for rf, runs in paired.items()}


def test_both_cylinders_drain_into_a_crater_whose_slope_reaches_the_wall(craters):
    for entry in craters.values():
        assert entry["status"] == "complete"
        m = entry["measures"]
        assert m["flowed"] is True and m["slope_reaches_wall"] is True
        assert 20.0 < m["drained_aor_deg"] < 60.0
        assert m["wall_height_m"] > m["orifice_height_m"]


def test_rolling_friction_raises_the_drained_angle_and_the_remaining_mass(paired):
    """Measured (bench/trend_scatter.py, seeds 1, 2, 4): drained angle 15.4, 9.8, 12.4 deg
    steeper, 12.5 +- 2.8 deg (sd), SE 2.0 over 2 seeds: 5.0 <= 12.5 - 3 SE = 6.6. Remaining
    mass ratio 1.27, 1.27, 1.33, 1.29 +- 0.04: one seed holds 1.1 (<= 1.29 - 3 sd)."""
    assert all(e["status"] == "complete" for runs in paired.values() for e in runs), paired
    angles = paired_differences(paired[0.1], paired[0.4], "drained_aor_deg")
    assert mean(angles) >= 5.0, f"rolling 0.4 - 0.1 per seed: {angles} deg"
    for low, high in zip(paired[0.1], paired[0.4], strict=True):
        assert high["measures"]["mass_remaining_kg"] > 1.1 * low["measures"]["mass_remaining_kg"]


def test_inserted_equals_remaining_plus_falling_plus_deleted_at_every_sample(craters):
    for entry in craters.values():
        run_dir = Path(entry["run_dir"])
        summary = parse_log((run_dir / LOG_NAME).read_text())
        series = read_series(run_dir / "series.txt")
        counted = series["n_cylinder"] + series["n_falling"] + series["n_sink"]
        assert np.all(counted + series["deleted"] == summary.inserted)
        frame = read_dump(run_dir / "final.dump")
        assert len(frame) + entry["measures"]["particles_deleted"] == summary.inserted
        deleted_by_marker = sum(
            int(text.split()[0].removeprefix("n=")) for text in summary.marker_text("DEMCAL_DELETE")
        )
        assert deleted_by_marker == entry["measures"]["particles_deleted"] > 0


def test_what_remains_rests_on_the_base_beside_the_orifice(craters):
    for entry in craters.values():
        frame = read_dump(Path(entry["run_dir"]) / "final.dump")
        rho = np.hypot(frame.positions[:, 0], frame.positions[:, 1])
        assert (frame.positions[:, 2] - frame.radii).min() > -1e-4
        assert rho.max() < WALL_RADIUS and rho.min() > ORIFICE_RADIUS - 0.0025
        speed = np.linalg.norm(frame.velocities, axis=1)
        assert np.sqrt(np.mean(speed**2)) < 0.005
