"""The cone (hourglass) test on the real engine: a 16-diameter cylinder, 8-diameter orifice."""

from pathlib import Path

import numpy as np
import pytest

from orchestrator.io.dump import read_dump
from orchestrator.io.enginelog import parse_log
from orchestrator.io.series import read_series
from orchestrator.layout import LOG_NAME
from tests.conftest import REPO
from tests.smoke.cli_run import run_levels

pytestmark = pytest.mark.engine

SMOKE = REPO / "workflows" / "cone_smoke.yaml"
WALL_RADIUS, ORIFICE_RADIUS = 0.04, 0.02


@pytest.fixture(scope="module")
def craters(tmp_path_factory) -> dict[float, dict]:
    """The smoke deck at rolling friction 0.1 and 0.4, sliding friction 0.5."""
    return run_levels(
        SMOKE, tmp_path_factory, "rolling_friction", (0.1, 0.4), "sliding_friction=0.5"
    )


def test_both_cylinders_drain_into_a_crater_whose_slope_reaches_the_wall(craters):
    for entry in craters.values():
        assert entry["status"] == "complete"
        m = entry["measures"]
        assert m["flowed"] is True and m["slope_reaches_wall"] is True
        assert 20.0 < m["drained_aor_deg"] < 60.0
        assert m["wall_height_m"] > m["orifice_height_m"]


def test_rolling_friction_raises_the_drained_angle_and_the_remaining_mass(craters):
    low, high = craters[0.1]["measures"], craters[0.4]["measures"]
    assert high["drained_aor_deg"] - low["drained_aor_deg"] >= 5.0, (low, high)
    assert high["mass_remaining_kg"] > 1.1 * low["mass_remaining_kg"]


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
