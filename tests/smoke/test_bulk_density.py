"""The bulk-density test and the particle-density solver on the real engine."""

from pathlib import Path

import pytest

from orchestrator.experiments.bulk_density import rig
from orchestrator.io.dump import read_dump
from orchestrator.io.enginelog import parse_log
from orchestrator.layout import LOG_NAME
from orchestrator.run.runspec import build_specs
from orchestrator.workflow.load import load_workflow
from tests.conftest import REPO
from tests.smoke.cli_run import run_workflow

pytestmark = pytest.mark.engine

SMOKE = REPO / "workflows" / "bulk_density_smoke.yaml"
FRICTIONS = (0.2, 0.7)


@pytest.fixture(scope="module")
def beds(tmp_path_factory) -> dict[float, dict]:
    """The smoke container poured at low and high particle-particle sliding friction."""
    return {
        mu: run_workflow(SMOKE, tmp_path_factory.mktemp(f"mu{mu}"), f"sliding_friction={mu}")[0]
        for mu in FRICTIONS
    }


def test_poured_spheres_pack_between_loose_and_close_random_packing(beds):
    for mu, entry in beds.items():
        assert entry["status"] == "complete", entry
        core = entry["measures"]["core_packing_fraction"]
        assert 0.55 <= core <= 0.64, f"sliding friction {mu}: core packing {core:.4f}"


def test_higher_sliding_friction_packs_looser(beds):
    low, high = (beds[mu]["measures"] for mu in FRICTIONS)
    assert high["core_packing_fraction"] < low["core_packing_fraction"] - 0.01
    assert high["packing_fraction"] < low["packing_fraction"]
    assert high["bulk_density_kg_m3"] < low["bulk_density_kg_m3"]


def test_the_walls_thin_the_packing_of_the_whole_container(beds):
    for entry in beds.values():
        m = entry["measures"]
        assert 0.5 < m["packing_fraction"] < m["core_packing_fraction"]
        assert m["bulk_density_kg_m3"] == pytest.approx(2500.0 * m["packing_fraction"], rel=1e-4)


def test_every_inserted_particle_is_weighed_or_struck_off(beds):
    spec = build_specs(load_workflow(SMOKE))[0]
    for entry in beds.values():
        run_dir = Path(entry["run_dir"])
        m = entry["measures"]
        final = read_dump(run_dir / "final.dump")
        struck = parse_log((run_dir / LOG_NAME).read_text()).marker_text("DEMCAL_DELETE")
        assert m["particles_inserted"] == rig(spec).particles
        assert len(final) + m["particles_struck"] == m["particles_inserted"]
        assert struck == [f"struck={m['particles_struck']} of {m['particles_inserted']}"]
        assert m["particles"] >= len(final) - 3  # a few may sit just above the rim
        assert (final.positions[:, 2] > 0).all()


def test_density_solver_meets_the_target_in_two_or_three_runs(tmp_path):
    (solution,) = [run_workflow(SMOKE, tmp_path, command="density")]
    assert solution["converged"] is True
    assert 2 <= len(solution["runs"]) <= 3
    last = solution["runs"][-1]
    assert abs(last["bulk_density"] - 1500.0) <= 15.0
    packings = [r["packing_fraction"] for r in solution["runs"]]
    assert max(packings) - min(packings) < 0.01  # packing barely depends on density
