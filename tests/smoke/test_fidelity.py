"""`demcal fidelity` on the real engine: a two-rung particle ladder of the lifting
cylinder, three seeds each (six runs of 150-300 particles)."""

import contextlib
import io
import json
import statistics

import pandas as pd
import pytest
import yaml

from orchestrator.cli.commands import main
from orchestrator.sweep.ledger import Ledger
from orchestrator.workflow.load import load_workflow
from tests.conftest import REPO

pytestmark = pytest.mark.engine

SMOKE = REPO / "workflows" / "lifting_cylinder_smoke.yaml"
COUNTS = (150, 300)
SEEDS = 3


def ladder_workflow(directory):
    data = yaml.safe_load(SMOKE.read_text())
    data["fidelity"] = {"timestep_fraction": 0.2, "settle_max_time_s": 1.0}
    data["fidelity_ladder"] = {
        "rungs": [
            {
                "name": f"p{n}",
                "knob": "particles",
                "overrides": {"experiment.geometry.particles": n},
            }
            for n in COUNTS
        ]
    }
    path = directory / "ladder.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def fidelity(workflow, out, *extra):
    argv = ["fidelity", str(workflow), "--seeds", str(SEEDS), "--out", str(out), "--format", "json"]
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        status = main([*argv, *extra])
    assert status == 0, buffer.getvalue()
    return json.loads(buffer.getvalue())


@pytest.fixture(scope="module")
def ladder(tmp_path_factory):
    directory = tmp_path_factory.mktemp("fidelity")
    workflow = ladder_workflow(directory)
    out = directory / "out"
    summary = fidelity(workflow, out, "--apply", str(directory / "applied.yaml"))
    table = pd.read_csv(out / "fidelity" / "lifting_cylinder" / "fidelity.csv")
    return {"dir": directory, "workflow": workflow, "out": out, "summary": summary, "table": table}


def test_every_run_completes_with_a_heap_and_a_small_overlap(ladder):
    table = ladder["table"].set_index("rung")
    assert list(table["complete"]) == [SEEDS, SEEDS]
    assert table.loc["p300", "heap_formed_mean"] == 1.0
    assert table["aor_deg_mean"].between(10.0, 45.0).all()
    assert (table["max_overlap_ratio_mean"] > 0).all()
    assert (table["max_overlap_ratio_mean"] < 0.05).all()


def test_twice_the_particles_is_more_than_twice_the_engine_work(ladder):
    table = ladder["table"].set_index("rung")
    # the rig grows with the fill, so the lift lasts longer too: work ~ N^(4/3)
    ratio = table.loc["p300", "particle_steps_mean"] / table.loc["p150", "particle_steps_mean"]
    assert ratio > 1.8


def test_deviation_is_measured_from_the_most_faithful_rung(ladder):
    table = ladder["table"].set_index("rung")
    knob = ladder["summary"]["knobs"]["particles"]
    assert knob["reference"] == "p300"
    assert table.loc["p300", "aor_deg_deviation"] == 0.0
    # the expected deviation from the runs themselves (the ledger), not from the report's
    # own means: the mean angle of the three 150-particle runs minus the 300-particle ones
    with Ledger.of(ladder["out"], create=False) as ledger:
        rows = ledger.rows(status="complete")
    angles = {
        n: [r["measures"]["aor_deg"] for r in rows if r["measures"]["particles"] == n]
        for n in COUNTS
    }
    assert [len(angles[n]) for n in COUNTS] == [SEEDS, SEEDS]
    difference = statistics.fmean(angles[150]) - statistics.fmean(angles[300])
    assert table.loc["p150", "aor_deg_deviation"] == pytest.approx(difference, abs=1e-9)
    assert table.loc["p150", "aor_deg_std"] > 0  # seeds differ
    # within the smoke target's error, and resolved by the seeds
    within = abs(difference) <= 1.0 and table.loc["p150", "aor_deg_deviation_se"] <= 1.0
    same_heaps = table.loc["p150", "heap_formed_mean"] == table.loc["p300", "heap_formed_mean"]
    assert knob["recommended"] == ("p150" if within and same_heaps else "p300")


def test_charts_and_the_applied_workflow_are_written(ladder):
    report = ladder["out"] / "fidelity" / "lifting_cylinder"
    for name in ("runtime_vs_deviation_particles.png", "measures_vs_particles.png"):
        assert (report / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    applied = load_workflow(ladder["dir"] / "applied.yaml")
    recommended = ladder["summary"]["knobs"]["particles"]["recommended"]
    assert applied.experiments[0].geometry["particles"] == int(recommended[1:])


def test_a_second_ladder_runs_nothing_again(ladder):
    fidelity(ladder["workflow"], ladder["out"])
    with Ledger.of(ladder["out"], create=False) as ledger:
        rows = ledger.rows()
    assert len(rows) == len(COUNTS) * SEEDS
    assert all(r["attempts"] == 1 and r["status"] == "complete" for r in rows)
