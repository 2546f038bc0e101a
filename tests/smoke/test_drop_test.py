"""The drop test on the real engine: it must give back the restitution it was given."""

from pathlib import Path

import pytest

from orchestrator.api import run_once
from orchestrator.io.dump import read_dump
from tests.conftest import REPO

pytestmark = pytest.mark.engine

SMOKE = REPO / "workflows" / "drop_test_smoke.yaml"
INPUTS = (0.3, 0.5, 0.8)
#: The restitution entry a variant must not read, set far from every input.
OTHER = 0.95


@pytest.fixture(scope="module")
def drops(tmp_path_factory) -> dict[tuple[str, float], dict]:
    """Each variant at each input restitution, the other entry of the matrix at OTHER."""
    results = {}
    for e in INPUTS:
        out = tmp_path_factory.mktemp(f"e{e}")
        for label, values in (
            ("particle_wall", [f"wall_restitution={e}", f"restitution={OTHER}"]),
            ("particle_particle", [f"restitution={e}", f"wall_restitution={OTHER}"]),
        ):
            (result,) = run_once(SMOKE, values, [label], out)
            assert result.status == "complete", result.failure_reason
            results[label, e] = result.to_json()
    return results


@pytest.mark.parametrize("label", ["particle_wall", "particle_particle"])
@pytest.mark.parametrize("e", INPUTS)
def test_recovers_the_input_restitution_within_3_percent(drops, label, e):
    measured = drops[label, e]["measures"]["restitution"]
    assert measured == pytest.approx(e, rel=0.03), f"{label}: input {e}, measured {measured:.4f}"


def test_the_impact_speed_is_that_of_the_free_fall(drops):
    for entry in drops.values():
        assert entry["measures"]["impact_velocity_m_s"] == pytest.approx(
            (2 * 9.81 * 0.05) ** 0.5, rel=0.01
        )
        assert entry["measures"]["rebounded"] is True


def test_gravity_during_the_wall_contact_only_lowers_the_kinematic_value(drops):
    for e in INPUTS:
        m = drops["particle_wall", e]["measures"]
        assert m["restitution_kinematic"] < m["restitution"] < m["restitution_kinematic"] + 0.03


def test_the_particles_are_still_in_the_domain_and_moving_apart(drops):
    for (label, _), entry in drops.items():
        frame = read_dump(Path(entry["run_dir"]) / "final.dump")
        assert len(frame) == (1 if label == "particle_wall" else 2)
        if label == "particle_wall":
            assert frame.positions[0, 2] > frame.radii[0]
        else:
            upper, lower = frame.positions[frame.ids.argsort(), 2]  # ids 1 (upper), 2
            assert upper - lower > 2 * frame.radii[0]
