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
#: An engine seed that no run of the solver uses (they use the workflow's seed, 1).
FRESH_SEED = 101
#: The bulk density's seed-to-seed standard deviation: 1429, 1431, 1440, 1436, 1426 kg/m3
#: on seeds 1-5 at sliding friction 0.2 (bench/trend_scatter.py), sd 5.6.
SCATTER_KG_M3 = 6.0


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
    """One seed suffices. Measured (bench/trend_scatter.py, paired seeds 1-5), sliding 0.2
    minus 0.7: core packing 0.032 +- 0.005 (sd), so 0.01 <= 0.032 - 3 sd = 0.018; whole
    box 0.029 +- 0.004 and bulk density 73 +- 11 kg/m3, both far above 0 + 3 sd."""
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


def test_the_density_found_gives_the_target_bulk_density_on_a_fresh_seed(tmp_path):
    """The solver's answer, rerun with an engine seed none of its runs used, pours the
    target's bulk density within its error plus three seed standard deviations (the
    packing scatters by SCATTER between seeds, bench/trend_scatter.py)."""
    solution = run_workflow(SMOKE, tmp_path / "solve", command="density")
    assert solution["converged"] is True
    assert 2 <= len(solution["runs"]) <= 3
    packings = [r["packing_fraction"] for r in solution["runs"]]
    assert max(packings) - min(packings) < 0.01  # packing barely depends on density
    (rerun,) = run_workflow(
        SMOKE,
        tmp_path / "rerun",
        f"material.density={solution['density']}",
        f"experiments.0.seed={FRESH_SEED}",
    )
    assert rerun["status"] == "complete", rerun
    bulk = rerun["measures"]["bulk_density_kg_m3"]
    assert abs(bulk - 1500.0) <= 15.0 + 3 * SCATTER_KG_M3, (solution["density"], bulk)
