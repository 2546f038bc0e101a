"""The staged procedure (chapter Figure 1.6) on the real engine at smoke fidelity."""

import pytest

from orchestrator.stages import run_stages
from tests.conftest import REPO

pytestmark = pytest.mark.engine


def test_the_staged_example_runs_every_stage_and_carries_values_forward(tmp_path):
    staged = run_stages(REPO / "workflows" / "staged_smoke.yaml", out=tmp_path)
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
    last = density.details["solution"]["runs"][-1]
    assert abs(last["bulk_density"] - 1500.0) <= 30.0
    # the direct stages assign the lab value and the model reproduces it within the band
    drop = by_name["wall_restitution"].details["checks"]["wall_drop"]["targets"]["restitution"]
    assert by_name["wall_restitution"].values == {"wall_restitution": 0.45} and drop["within"]
    assert by_name["bulk_friction"].verdict in {"unique", "ambiguous"}
    assert by_name["bulk_friction"].fixed["density"] == pytest.approx(density.values["density"])
    funnel = by_name["validation"].details["checks"]["funnel"]
    assert funnel["status"] == "complete" and "aor_deg" in funnel["targets"]
    assert staged.final["rolling_friction"] == by_name["bulk_friction"].values["rolling_friction"]
