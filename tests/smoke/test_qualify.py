"""``demcal qualify`` on the real engine, on the cheapest deck that can qualify: the drop
test (one sphere; scale invariant, chapter Table 1.2). 20 runs of well under a second:
the deck as given and a half time step, at the low and high wall restitution, 5 seeds."""

import contextlib
import io
import json

import pytest

from orchestrator.cli.commands import main
from tests.conftest import REPO

pytestmark = pytest.mark.engine

SMOKE = REPO / "workflows" / "drop_test_smoke.yaml"


@pytest.fixture(scope="module")
def qualified(tmp_path_factory):
    out = tmp_path_factory.mktemp("qualify")
    args = ["qualify", str(SMOKE), "--experiment", "particle_wall", "--knobs"]
    args += ["timestep_fraction", "--out", str(out), "--format", "json"]
    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout):
        status = main(args)
    return status, json.loads(stdout.getvalue()), out


def test_the_drop_test_qualifies_at_its_smoke_size(qualified):
    status, report, _ = qualified
    v = report["verdicts"]["restitution"]
    assert v["verdict"] == "qualifies", v["reasons"]
    assert status == 0
    # one sphere dropped straight down: the seed cannot scatter it
    assert max(v["seed_std"].values()) < 0.002
    # the restitution answers to the input 0.1 -> 0.95 (the deck is within 3 % of it)
    assert v["change"] == pytest.approx(0.85, abs=0.05)
    assert v["change_bands"] > 4
    (low, high) = (d for d in v["deviations"] if d["knob"] == "timestep_fraction")
    assert abs(low["deviation"]) < 0.01 and abs(high["deviation"]) < 0.01


def test_every_run_is_in_the_ledger_with_its_cost(qualified):
    _, report, out = qualified
    costs = report["costs"]
    assert {(c["rung"], c["set"]) for c in costs} == {
        ("as given", "low"),
        ("as given", "high"),
        ("timestep_fraction=0.025", "low"),
        ("timestep_fraction=0.025", "high"),
    }
    assert all(c["complete"] == 5 for c in costs)
    given = [c["particle_steps"] for c in costs if c["rung"] == "as given"]
    finer = [c["particle_steps"] for c in costs if c["rung"] != "as given"]
    assert min(finer) > 1.5 * max(given)  # half the step: about twice the steps
    assert (out / "qualify" / "particle_wall" / "qualify.png").stat().st_size > 0
