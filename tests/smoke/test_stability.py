"""Stability on the real engine (issue 8): soft heavy particles are flagged, and a time
step past the guard is stopped by the engine and classified, in a few seconds.

The slow sweeps behind these (all fractions, all moduli, more seeds) are in
bench/timestep.py and bench/soft_particles.py; their numbers are in bench/README.md.
"""

import json
from pathlib import Path

import pytest

from orchestrator.measures.overlap import OVERLAP_WARNING_RATIO
from tests.conftest import REPO
from tests.smoke.cli_run import run_workflow

pytestmark = pytest.mark.engine

SMOKE = REPO / "workflows" / "lifting_cylinder_smoke.yaml"
#: 20 mm spheres as dense as steel; the lift speed scales with the size (~1-2 s a run).
HEAVY = ("material.radius=0.02", "material.density=7800", "experiments.0.geometry.lift_speed=0.2")


@pytest.fixture(scope="module")
def heavy(tmp_path_factory):
    runs = {}
    for modulus in (5e6, 1e8):
        out = tmp_path_factory.mktemp(f"heavy{modulus:g}")
        (entry,) = run_workflow(SMOKE, out, *HEAVY, f"material.youngs_modulus={modulus}")
        runs[modulus] = entry
    return runs


def test_the_softest_heavy_heap_overlaps_more_than_five_percent_and_is_flagged(heavy):
    soft = heavy[5e6]
    assert soft["status"] == "complete"
    assert soft["measures"]["max_overlap_ratio"] > OVERLAP_WARNING_RATIO
    assert any(w.startswith("overlap_too_large") for w in soft["warnings"])
    stored = json.loads((Path(soft["run_dir"]) / "result.json").read_text())
    assert any(w.startswith("overlap_too_large") for w in stored["warnings"])


def test_twenty_times_stiffer_overlaps_about_seven_times_less(heavy):
    """Hertz: the static overlap goes as E^(-2/3); 20^(2/3) = 7.4. Measured (bench/
    trend_scatter.py, paired seeds 1-5): 5.2, 6.7, 6.4, 6.6, 7.9, 6.6 +- 1.0 (sd), so one
    seed holds 3.5 < ratio < 12 (6.6 -+ 3 sd = 3.7 .. 9.5)."""
    soft = heavy[5e6]["measures"]["max_overlap_ratio"]
    stiff = heavy[1e8]["measures"]["max_overlap_ratio"]
    assert stiff < OVERLAP_WARNING_RATIO
    assert not any(w.startswith("overlap_too_large") for w in heavy[1e8].get("warnings", []))
    assert 3.5 < soft / stiff < 12.0


def test_twice_the_rayleigh_time_past_the_guard_is_stopped_by_the_engine(tmp_path):
    from orchestrator.api import run_once

    overrides = [
        "experiments.0.geometry.particles=150",
        "experiments.0.fidelity.timestep_fraction=2.0",
        "experiments.0.fidelity.max_timestep_fraction=2.5",
    ]
    (result,) = run_once(SMOKE, overrides, [], tmp_path)
    assert result.status == "failed"
    assert result.failure_kind == "engine_error"
    assert "check/timestep/gran" in result.failure_reason
