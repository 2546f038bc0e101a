"""The staged procedure (chapter Figure 1.6) on the real engine at smoke fidelity."""

import pytest

from orchestrator.api import run_once
from orchestrator.stages import run_stages
from tests.conftest import REPO

pytestmark = pytest.mark.engine

STAGED = REPO / "workflows" / "staged_smoke.yaml"


def test_the_staged_example_runs_every_stage_and_carries_values_forward(tmp_path):
    staged = run_stages(STAGED, out=tmp_path / "staged")
    by_name = {s.name: s for s in staged.stages}
    assert staged.ok, staged.message
    assert list(by_name) == [
        "density",
        "wall_restitution",
        "wall_friction",
        "bulk_friction",
        "validation",
    ]
    density = by_name["density"]
    assert density.verdict == "converged"
    # converged means its last run was within the band; independent of that, the density
    # found pours the target on an engine seed none of the stage's runs used, within the
    # band plus three seed standard deviations (6 kg/m3, bench/trend_scatter.py)
    (rerun,) = run_once(
        STAGED,
        [f"material.density={density.values['density']}", "experiments.0.seed=101"],
        ["density_box"],
        tmp_path / "rerun",
    )
    assert rerun.status == "complete", rerun.failure_reason
    assert abs(rerun.measures["bulk_density_kg_m3"] - 1500.0) <= 30.0 + 3 * 6.0
    # the direct stages assign the lab value and the model reproduces it within the band
    drop = by_name["wall_restitution"].details["checks"]["wall_drop"]["targets"]["restitution"]
    assert by_name["wall_restitution"].values == {"wall_restitution": 0.45} and drop["within"]
    assert by_name["bulk_friction"].verdict in {"unique", "ambiguous"}
    assert by_name["bulk_friction"].fixed["density"] == pytest.approx(density.values["density"])
    funnel = by_name["validation"].details["checks"]["funnel"]
    assert funnel["status"] == "complete" and "aor_deg" in funnel["targets"]
    assert staged.final["rolling_friction"] == by_name["bulk_friction"].values["rolling_friction"]
