"""The plane tests as periodic slices (fidelity.periodic_depth) on the real engine.

The smoke workflows of the draw-down and the shear box with ``periodic_depth: true``:
the same depth, no front and back walls, a periodic y boundary the plate, the door and
the ledge span. Nothing may pass those meshes at the seam y = +-depth/2.

That the walls steepen the draw-down's upper failure surfaces is not asserted here: the
walled minus the periodic slab measured 4.5, 6.9, 4.4, 0.8, 2.8 deg on seeds 1-5
(3.9 +- 2.3 deg, bench/trend_scatter.py periodic_depth), so a margin of 2 deg at 3 SE
would take 14 paired draw-downs (some 8 minutes of engine time). It is a bench result
(bench/slab.py, bench/trend_scatter.py), not a CI check.
"""

from pathlib import Path

import numpy as np
import pytest

from orchestrator.io.dump import read_dump
from orchestrator.io.enginelog import parse_log
from orchestrator.io.series import read_series
from tests.conftest import REPO
from tests.smoke.cli_run import run_workflow

pytestmark = pytest.mark.engine

PERIODIC = "fidelity.periodic_depth=true"
#: The smoke decks' depth (m) and neighbour skin (the particle radius, m).
DEPTH = {"draw_down": 0.04, "shear_box": 0.03}
SKIN = 0.0025


def smoke(kind: str) -> Path:
    return REPO / "workflows" / f"{kind}_smoke.yaml"


def run(kind: str, out: Path, *overrides: str) -> dict:
    (entry,) = run_workflow(smoke(kind), out, *overrides)
    assert entry["status"] == "complete", entry
    return entry


@pytest.fixture(scope="module")
def draw_down(tmp_path_factory) -> dict:
    return run("draw_down", tmp_path_factory.mktemp("draw_down_periodic"), PERIODIC)


@pytest.fixture(scope="module")
def shear_box(tmp_path_factory) -> dict:
    return run("shear_box", tmp_path_factory.mktemp("shear_box_periodic"), PERIODIC)


def outputs(entry: dict):
    run_dir = Path(entry["run_dir"])
    log = parse_log((run_dir / "log.liggghts").read_text())
    return run_dir, log, read_dump(run_dir / "final.dump"), read_series(run_dir / "series.txt")


@pytest.mark.parametrize("kind", ["draw_down", "shear_box"])
def test_the_deck_is_periodic_and_keeps_every_particle_in_the_period(kind, request):
    run_dir, log, frame, _ = outputs(request.getfixturevalue(kind))
    deck = (run_dir / "deck.in").read_text()
    assert "boundary f p f" in deck and "yplane" not in deck
    assert log.inserted > 500
    y = frame.positions[:, 1]
    half = DEPTH[kind] / 2
    assert np.all(np.abs(y) <= half + SKIN / 2), (y.min(), y.max())
    assert np.linalg.norm(frame.velocities, axis=1).mean() < 0.02


def test_draw_down_nothing_passes_the_closed_plate_and_no_mass_is_lost(draw_down):
    _, log, frame, series = outputs(draw_down)
    m = draw_down["measures"]
    assert series["mass_lower"][0] == 0.0
    total = series["mass_upper"] + series["mass_lower"]
    assert np.allclose(total, total[0])
    assert log.inserted == len(frame) == m["particles_upper"] + m["particles_lower"]
    assert np.isclose(m["mass_upper_kg"] + m["mass_lower_kg"], total[0], rtol=1e-4)


def test_draw_down_drains_into_a_ridge_and_leaves_failure_surfaces(draw_down):
    m = draw_down["measures"]
    assert m["flowed"] is True
    assert m["mass_flow_rate_kg_s"] > 0.0
    assert 15.0 < m["aor_lower_deg"] < 45.0
    assert 20.0 < m["shear_angle_upper_deg"] < 65.0
    assert 0.2 < m["mass_lower_kg"] / (m["mass_upper_kg"] + m["mass_lower_kg"]) < 0.8


def test_shear_box_the_ledge_holds_the_fill_and_the_mass_balance_closes(shear_box):
    run_dir, log, frame, series = outputs(shear_box)
    m = shear_box["measures"]
    tally = read_series(run_dir / "tally.txt")
    assert np.isclose(series["mass_box"][0], float(frame.masses.sum()) + tally["deleted_mass"][-1])
    in_frame = m["particles_remaining"] + m["particles_falling"]
    assert log.inserted == in_frame + m["particles_deleted"]
    assert len(frame) == in_frame
    left = series["mass_box"][0] - m["mass_remaining_kg"]
    assert np.isclose(tally["deleted_mass"][-1], left, rtol=1e-3)


def test_shear_box_leaves_a_failure_surface(shear_box):
    m = shear_box["measures"]
    assert 20.0 < m["shear_angle_deg"] < 65.0
    assert m["particles_remaining"] > 0
    assert m["particles_deleted"] > 0
