"""The inclined wall on the real engine: a non-rolling body slides at atan(mu_wall)."""

import math
from pathlib import Path

import pytest

from orchestrator.io.dump import read_dump
from tests.conftest import REPO
from tests.smoke.cli_run import run_workflow

pytestmark = pytest.mark.engine

SMOKE = REPO / "workflows" / "inclined_wall_smoke.yaml"
WALL_FRICTIONS = (0.2, 0.4, 0.7)


@pytest.fixture(scope="module")
def tilts(tmp_path_factory) -> dict[float, dict]:
    """One run per wall friction; particle-particle friction far off (it must not count)."""
    return {
        mu: run_workflow(
            SMOKE,
            tmp_path_factory.mktemp(f"mu{mu}"),
            f"wall_sliding_friction={mu}",
            "sliding_friction=0.05",
        )[0]
        for mu in WALL_FRICTIONS
    }


@pytest.mark.parametrize("mu", WALL_FRICTIONS)
def test_slides_near_the_wall_friction_angle(tilts, mu):
    m = tilts[mu]["measures"]
    assert m["slid"] is True
    expected = math.degrees(math.atan(mu))
    assert m["wall_friction_angle_deg"] == pytest.approx(expected, abs=0.5)
    assert m["wall_friction_coefficient"] == pytest.approx(mu, rel=0.03)
    assert expected <= m["threshold_angle_deg"] < expected + 2.0


def test_the_body_slid_down_the_slope_on_the_wall_without_lifting_off(tilts):
    for entry in tilts.values():
        frame = read_dump(Path(entry["run_dir"]) / "final.dump")
        assert len(frame) == 1
        radius = frame.radii[0]
        assert frame.positions[0, 0] > 2 * radius  # the run stops after one diameter
        assert frame.positions[0, 2] == pytest.approx(radius, rel=0.05)
