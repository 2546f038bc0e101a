"""Calibrations on the real engine against targets made at a point that is no node of
their design, by an engine seed that no calibration run uses (issue 20, item 4): a 4x4
factorial (through the API, then resumed by ``demcal calibrate`` and redone by ``demcal
analyse``) and a GSMC loop.

The drop test: particle-wall restitution is read by the particle_wall variant and the
particle-particle one by the particle_particle variant, each within 3 % of its input and
without seed scatter (tests/smoke/test_drop_test.py), so the two bands cross at right
angles and one design has one expected verdict: unique, the region a small box around
the truth. (A lifting-cylinder calibration is no such check at smoke size: at 300
particles its angle moved 5 deg across the whole box against ~3 deg of seed scatter, and
its 3 deg bands covered 95 % of the box; see bench/trend_scatter.py.)
"""

import contextlib
import io
import json

import pytest
import yaml

from orchestrator.api import calibrate, run_once
from orchestrator.cli.commands import main
from orchestrator.sweep.ledger import Ledger
from tests.conftest import REPO

pytestmark = pytest.mark.engine

SMOKE = REPO / "workflows" / "drop_test_smoke.yaml"
#: The factorial's nodes are 0.2 / 0.4 / 0.6 / 0.8 in each; the truth is none of them.
#: (Four levels: on three, the surfaces of these exactly linear measures come out with a
#: 0.47 length scale and a posterior std of 0.07 between nodes, wider than any band, see
#: tests/unit/calibrate/test_surrogate.py; on four, 0.001.)
TRUTH = {"restitution": 0.37, "wall_restitution": 0.64}
#: The calibration runs use the workflow's seed (1); the truth's runs this one.
TRUTH_SEED = 101
ERROR = 0.02
#: The measure each variant reads (``label.measure``: both variants have it).
READS = {"particle_wall": "wall_restitution", "particle_particle": "restitution"}


def workflow_with(targets: dict[str, float] | None = None) -> dict:
    data = yaml.safe_load(SMOKE.read_text())
    for experiment in data["experiments"]:
        value = (targets or {}).get(experiment["name"])
        experiment["targets"] = {"restitution": {"value": value, "error": ERROR}} if value else {}
    data["parameters"] = {name: {"low": 0.2, "high": 0.8} for name in TRUTH}
    data["calibration"] = {"method": "factorial", "levels": 4}
    data["executor"] = {"kind": "local", "workers": 1}  # CI runs two test files at once
    return data


def lab(values: dict[str, float], out) -> dict[str, float]:
    """The truth's restitution per variant, at ``values``, seed TRUTH_SEED."""
    overrides = [f"{k}={v}" for k, v in values.items()]
    seeds = [f"experiments.{k}.seed={TRUTH_SEED}" for k in range(2)]
    results = run_once(workflow_with(), overrides + seeds, out=out)
    assert all(r.status == "complete" for r in results), [r.failure_reason for r in results]
    return {r.label: r.measures["restitution"] for r in results}


def cli(*argv: str) -> dict:
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        status = main([*argv, "--format", "json"])
    assert status == 0, buffer.getvalue()
    return json.loads(buffer.getvalue())


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory):
    measured = lab(TRUTH, tmp_path_factory.mktemp("truth"))
    directory = tmp_path_factory.mktemp("calibration")
    workflow = directory / "calibration.yaml"
    workflow.write_text(yaml.safe_dump(workflow_with(measured)))
    out = directory / "out"
    return calibrate(workflow, out=out), workflow, out


def test_the_grid_ran_once_at_its_nodes_and_seed_apart_from_the_truth(calibrated):
    calibration, _, out = calibrated
    assert calibration.result.runs == 16 and calibration.result.failed == 0
    with Ledger.of(out, create=False) as ledger:
        rows = ledger.rows()
    assert len(rows) == 32  # 16 sets x 2 variants
    assert {row["seed"] for row in rows} == {1}
    points = {tuple(sorted(row["parameters"].items())) for row in rows}
    assert len(points) == 16 and tuple(sorted(TRUTH.items())) not in points


def test_crossing_bands_give_a_unique_region_around_the_truth(calibrated):
    calibration, _, out = calibrated
    result = calibration.result
    assert result.verdict == "unique"
    assert result.region.contains(TRUTH), (result.region.extents, result.region.probability(TRUTH))
    for name, value in TRUTH.items():
        low, high = result.region.extents[name]
        assert low <= value <= high
        assert high - low <= 0.2 * 0.6  # the verdict's own bound, in the parameter's units
        assert result.parameters[name] == pytest.approx(value, abs=0.03)  # not a node
    for corner in (
        {"restitution": 0.2, "wall_restitution": 0.8},
        {"restitution": 0.5, "wall_restitution": 0.5},
    ):
        assert not result.region.contains(corner), corner
    saved = json.loads((out / "calibration" / "calibration.json").read_text())
    assert saved["verdict"] == "unique"
    assert (out / "calibration" / "calibration.png").stat().st_size > 10_000


def test_the_cli_resumes_and_reanalyses_the_ledger_without_running(calibrated):
    calibration, workflow, out = calibrated
    with Ledger.of(out, create=False) as ledger:
        before = {row["id"]: (row["status"], row["attempts"]) for row in ledger.rows()}
    again = cli("calibrate", str(workflow), "--out", str(out))
    analysed = cli("analyse", str(out))
    with Ledger.of(out, create=False) as ledger:
        after = {row["id"]: (row["status"], row["attempts"]) for row in ledger.rows()}
    assert after == before  # no run added, none run again
    for shown in (again, analysed):
        assert shown["verdict"] == "unique"
        assert shown["runs"] == 16
        assert shown["parameters"] == pytest.approx(calibration.result.parameters)
        extents = calibration.result.analysis.extents
        assert shown["feasible_extent"] == {k: pytest.approx(list(v)) for k, v in extents.items()}


def test_gsmc_on_the_engine_finds_the_wall_restitution_that_made_the_target(tmp_path):
    truth = {"wall_restitution": 0.63}
    measured = lab({"restitution": 0.5, **truth}, tmp_path / "truth")
    data = workflow_with({"particle_wall": measured["particle_wall"]})
    data["experiments"] = [e for e in data["experiments"] if e["name"] == "particle_wall"]
    data["parameters"] = {"wall_restitution": {"low": 0.1, "high": 0.95}}
    data["calibration"] = {"method": "gsmc", "budget": 8, "batch": 2, "initial": 4}
    calibration = calibrate(data, out=tmp_path / "gsmc")
    result = calibration.result
    assert result.runs <= 8
    with Ledger.of(tmp_path / "gsmc", create=False) as ledger:
        assert {row["seed"] for row in ledger.rows()} == {1}
    assert result.verdict == "unique"
    assert result.region.contains(truth), (result.region.extents, result.region.probability(truth))
    assert not result.region.contains({"wall_restitution": 0.5})
    assert result.parameters["wall_restitution"] == pytest.approx(0.63, abs=0.03)
    assert (tmp_path / "gsmc" / "calibration" / "convergence.png").exists()
