"""The rotating-drum test on the real engine: a thin drum with 500 particles."""

from pathlib import Path

import numpy as np
import pytest
import yaml

from orchestrator.io.dump import read_dump_frames
from orchestrator.io.enginelog import parse_log
from orchestrator.io.series import read_series
from orchestrator.layout import LOG_NAME
from tests.conftest import REPO
from tests.smoke.cli_run import run_levels

pytestmark = pytest.mark.engine

SMOKE = REPO / "workflows" / "rotating_drum_smoke.yaml"
PARTICLES = 500


@pytest.fixture(scope="module")
def drums(tmp_path_factory) -> dict[float, dict]:
    """The smoke deck at sliding friction 0.2 and 0.7 (rolling friction 0.02), keeping the
    measured frames (a run keeps only its final frame by default)."""
    data = yaml.safe_load(SMOKE.read_text())
    data["output"] = {"keep_dumps": "all"}
    workflow = tmp_path_factory.mktemp("workflow") / SMOKE.name
    workflow.write_text(yaml.safe_dump(data))
    return run_levels(workflow, tmp_path_factory, "sliding_friction", (0.2, 0.7))


def test_both_runs_complete_in_the_rolling_regime_with_a_plausible_angle(drums):
    for entry in drums.values():
        assert entry["status"] == "complete"
        measures = entry["measures"]
        assert 1e-4 < measures["froude"] < 1e-2
        assert measures["frames_measured"] == 6
        assert 20.0 < measures["dynamic_aor_deg"] < 50.0


def test_sliding_friction_raises_the_dynamic_angle_by_at_least_3_degrees(drums):
    low, high = drums[0.2]["measures"], drums[0.7]["measures"]
    assert high["dynamic_aor_deg"] - low["dynamic_aor_deg"] >= 3.0, (low, high)


def test_every_inserted_particle_stays_inside_the_closed_drum(drums):
    for entry in drums.values():
        run_dir = Path(entry["run_dir"])
        summary = parse_log((run_dir / LOG_NAME).read_text())
        assert summary.inserted == PARTICLES
        assert not summary.has("DEMCAL_DELETE")
        counts = read_series(run_dir / "counts.txt")
        assert np.all(counts["inside"] == PARTICLES) and np.all(counts["atoms"] == PARTICLES)
        assert entry["measures"]["particles_in_drum"] == entry["measures"]["particles"]


def test_the_measured_frames_show_a_turning_bed_with_a_flat_surface(drums):
    """The surface angle agrees with the tilt of the bed's centroid (a flat chord puts the
    centroid on its perpendicular through the axis), and the bed moves with the drum."""
    for entry in drums.values():
        frames = read_dump_frames(Path(entry["run_dir"]) / "frames.dump")
        tilt = np.mean(
            [
                np.degrees(np.arctan2(-f.positions[:, 0].mean(), -f.positions[:, 2].mean()))
                for f in frames
            ]
        )
        assert abs(abs(tilt) - entry["measures"]["dynamic_aor_deg"]) < 4.0
        speeds = [np.linalg.norm(f.velocities, axis=1).mean() for f in frames]
        assert min(speeds) > 0.01
