"""Qualification (``demcal qualify``) without the engine: synthetic seeds with known
spread, deviation and change give a known verdict; a stand-in task through the sweep
checks the runs, the cache and the report files."""

import contextlib
import io
import json
import math
import threading
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from orchestrator.cli.commands import main
from orchestrator.errors import ConfigError
from orchestrator.fidelity.judge import SeedValues
from orchestrator.fidelity.ladder import Rung
from orchestrator.fidelity.qualify import (
    AS_GIVEN,
    LAB_BANDS,
    Band,
    DeviationCheck,
    choose_knobs,
    judge_measure,
    next_rungs,
    parameter_sets,
)
from orchestrator.fidelity.qualify_run import run_qualification
from orchestrator.run.pipeline import RunResult, write_result
from orchestrator.run.worker import Outcome
from orchestrator.sweep import launcher as sweep_module
from orchestrator.workflow.load import load_workflow
from tests.sweep_workflow import workflow_data

NOISE = np.array([-2.0, -1.0, 0.0, 1.0, 2.0])  # sample std sqrt(2.5) = 1.5811 per unit
STIFFER = Rung("youngs_modulus=2e+07", "youngs_modulus", {}, 2e7, True)


def values(series: dict[tuple[str, str], list[float]], measure="aor_deg") -> dict:
    """(set, deck) -> SeedValues holding one measure."""
    return {
        key: SeedValues(len(v), {}, [], [], [], {measure: list(v)}) for key, v in series.items()
    }


def seeds(mean: float, scale: float) -> list[float]:
    return list(mean + scale * NOISE)


def test_known_seeds_give_the_known_spread_deviation_change_and_a_pass():
    found = values(
        {
            ("low", AS_GIVEN): seeds(22.0, 0.1),
            ("high", AS_GIVEN): seeds(30.0, 0.1),
            ("low", STIFFER.name): seeds(22.1, 0.05),
            ("high", STIFFER.name): seeds(29.9, 0.05),
        }
    )
    v = judge_measure("aor_deg", Band(1.0), found, [STIFFER], ["low", "high"], 5)
    assert v.spread["low"].std == pytest.approx(0.1 * math.sqrt(2.5))
    low, high = (c for c in v.checks)
    assert low.deviation == pytest.approx(-0.1)  # the deck as given minus the stiffer deck
    assert low.se == pytest.approx(math.sqrt((0.1**2 + 0.05**2) * 2.5 / 5))
    assert high.deviation == pytest.approx(0.1)
    assert low.status == high.status == "pass"  # |dev| + 2 se = 0.26 <= 0.5
    assert v.change == pytest.approx(8.0)
    assert v.change_bands == pytest.approx(8.0)
    assert v.verdict == "qualifies" and v.reasons == []


def test_each_failed_criterion_is_named_with_how_much_it_misses():
    found = values(
        {
            ("low", AS_GIVEN): seeds(22.0, 0.6),  # std 0.95 > 0.5
            ("high", AS_GIVEN): seeds(23.5, 0.1),  # change 1.5 bands < 4
            ("low", STIFFER.name): seeds(24.0, 0.1),  # -2 +- 0.43: resolved, over by 1.5
            ("high", STIFFER.name): seeds(23.5, 0.1),
        }
    )
    v = judge_measure("aor_deg", Band(1.0), found, [STIFFER], ["low", "high"], 5)
    assert v.verdict == "does not qualify"
    text = "\n".join(v.reasons)
    assert "seed std at low 0.949 > 0.5 (x1.9)" in text
    assert "deviation youngs_modulus=2e+07 at low -2 +- 0.43 > 0.5 (by 1.5)" in text
    assert "sensitivity 1.5 bands < 4" in text
    assert "at high" not in text  # the high set passes scatter and deviation


def test_a_deviation_the_seeds_cannot_resolve_is_unresolved_not_a_pass():
    small_but_noisy = DeviationCheck("particles", "particles=1000", "low", 0.3, 0.4, 0.5, 5)
    assert small_but_noisy.status == "unresolved"  # 0.3 < 2 x 0.4, and 0.3 + 0.8 > 0.5
    # 2 se must fall to |dev| = 0.3 (before 0.5 - 0.3 = 0.2): se 0.15, from 0.4 at 5
    # seeds: 5 x (0.4 / 0.15)^2 = 35.6
    assert small_but_noisy.seeds_to_resolve == 36
    bounded = DeviationCheck("particles", "p", "low", 0.05, 0.1, 0.5, 5)
    assert bounded.status == "pass"  # |dev| + 2 se = 0.25 fits: the seeds bound it inside
    resolved_inside = DeviationCheck("particles", "p", "low", 0.45, 0.2, 0.5, 5)
    assert resolved_inside.status == "pass"
    resolved_outside = DeviationCheck("particles", "p", "low", -0.9, 0.2, 0.5, 5)
    assert resolved_outside.status == "fail"
    assert DeviationCheck("particles", "p", "low", math.nan, math.nan, 0.5, 0).status == "missing"


def test_an_unresolved_deviation_fails_the_verdict_and_says_how_many_seeds_would_do():
    found = values(
        {
            ("low", AS_GIVEN): seeds(22.0, 0.3),
            ("high", AS_GIVEN): seeds(30.0, 0.3),
            ("low", STIFFER.name): seeds(22.4, 0.3),
            ("high", STIFFER.name): seeds(30.0, 0.3),
        }
    )
    v = judge_measure("aor_deg", Band(1.0), found, [STIFFER], ["low", "high"], 5)
    assert v.verdict == "does not qualify"
    assert any("at low -0.4 +- 0.3 unresolved" in r for r in v.reasons)


def test_a_relative_band_is_taken_at_the_measured_value():
    band = LAB_BANDS["mass_flow_rate_kg_s"]
    assert band.relative and band.value == 0.03
    found = values(
        {
            ("low", AS_GIVEN): seeds(2.0, 0.002),
            ("high", AS_GIVEN): seeds(1.0, 0.002),
            ("low", STIFFER.name): seeds(2.0, 0.002),
            ("high", STIFFER.name): seeds(1.0, 0.002),
        },
        "mass_flow_rate_kg_s",
    )
    v = judge_measure("mass_flow_rate_kg_s", band, found, [STIFFER], ["low", "high"], 5)
    assert v.band_at == pytest.approx({"low": 0.06, "high": 0.03})
    assert [c.limit for c in v.checks] == pytest.approx([0.03, 0.015])
    assert v.change_bands == pytest.approx(1.0 / 0.045)  # band at the mean of the sets
    assert v.verdict == "qualifies"


def test_missing_seeds_make_the_verdict_incomplete_not_a_pass():
    found = values(
        {
            ("low", AS_GIVEN): seeds(22.0, 0.1),
            ("high", AS_GIVEN): seeds(30.0, 0.1)[:3],
            ("low", STIFFER.name): [],
            ("high", STIFFER.name): [],
        }
    )
    v = judge_measure("aor_deg", Band(1.0), found, [STIFFER], ["low", "high"], 5)
    assert v.verdict == "incomplete"
    assert "missing: high: 3/5 seeds of the deck as given" in v.reasons
    assert "missing: youngs_modulus=2e+07 at low: 0/5 seeds" in v.reasons


def test_one_rung_per_knob_one_step_more_faithful():
    wf = load_workflow(data())
    rungs = {r.knob: r for r in next_rungs(wf, "lifting_cylinder", choose_knobs(None))}
    assert set(rungs) == {"particles", "youngs_modulus", "timestep_fraction"}  # no depth
    assert rungs["particles"].overrides == {"experiment.geometry.particles": 300}
    assert rungs["youngs_modulus"].overrides == {"material.youngs_modulus": 2e7}
    assert rungs["timestep_fraction"].overrides == {
        "experiment.fidelity.timestep_fraction": pytest.approx(0.1)
    }
    speed = next_rungs(wf, "lifting_cylinder", ["speed"])
    assert speed[0].overrides == {"experiment.geometry.lift_speed": pytest.approx(0.0125)}


def test_youngs_modulus_is_no_knob_when_the_workflow_calibrates_it():
    """A confined compression's stiffness answers to E: a stiffer rung is its response."""
    calibrated = data()
    calibrated["parameters"] = {"youngs_modulus": {"low": 5.0e6, "high": 5.0e7}}
    rungs = next_rungs(load_workflow(calibrated), "lifting_cylinder", choose_knobs(None))
    knobs = {r.knob for r in rungs}
    assert knobs == {"particles", "timestep_fraction"}


def test_a_plane_test_gets_a_periodic_rung_and_a_periodic_one_a_deeper_one():
    walled = data(experiment={"kind": "draw_down", "geometry": {"depth": 0.04}})
    rungs = next_rungs(load_workflow(walled), "draw_down", ["particles", "depth"])
    assert [(r.name, r.overrides) for r in rungs] == [
        ("periodic_depth", {"experiment.fidelity.periodic_depth": True})
    ]
    periodic = data(experiment={"kind": "draw_down", "geometry": {"depth": 0.04}})
    periodic["fidelity"]["periodic_depth"] = True
    (deeper,) = next_rungs(load_workflow(periodic), "draw_down", ["depth"])
    assert deeper.overrides == {"experiment.geometry.depth": pytest.approx(0.08)}


def test_the_sets_are_the_friction_corners_of_the_box():
    wf = data()
    wf["parameters"]["density"] = {"low": 1800.0, "high": 3500.0}
    sets = parameter_sets(load_workflow(wf), ["low", "high", "given"])
    assert sets == {
        "low": {"sliding_friction": 0.3, "rolling_friction": 0.1},
        "high": {"sliding_friction": 0.6, "rolling_friction": 0.4},
        "given": {},
    }


def test_bad_sets_knobs_and_seeds_are_refused_naming_the_field_and_what_is_allowed():
    wf = load_workflow(data())
    with pytest.raises(ConfigError, match=r"--sets: middle is not a set; allowed: low, high"):
        parameter_sets(wf, ["low", "middle"])
    no_box = data()
    no_box.pop("parameters")
    with pytest.raises(ConfigError, match="parameters box, and this workflow has none"):
        parameter_sets(load_workflow(no_box), ["low"])
    with pytest.raises(ConfigError, match=r"--knobs: 'stiffness' is not a knob; allowed: "):
        choose_knobs(["stiffness"])
    with pytest.raises(ConfigError, match="--seeds: 3 is too few to qualify a deck; give at"):
        run_qualification(data(), seeds=3, run=False)


# --- through the sweep, with a stand-in for the engine -----------------------------------


def data(experiment=None):
    wf = workflow_data(design=None)
    wf["experiments"] = [experiment or {"kind": "lifting_cylinder", "geometry": {"particles": 150}}]
    return wf


def true_angle(spec) -> float:
    """20 + 40 x rolling friction, 200 / N low (1.33 deg at 150, 0.67 at 300); stiffness
    and time step change nothing."""
    return 20.0 + 40.0 * spec.contact.rolling_friction - 200.0 / spec.geometry.particles


class Task:
    """The stand-in run: aor = true_angle + 0.1 x (seed - 3), particle-steps ~ N / dt."""

    def __init__(self):
        self.calls = []
        self.lock = threading.Lock()

    def __call__(self, spec, run_dir, keep_dumps, stop):
        with self.lock:
            self.calls.append(spec.run_id)
        measures = {
            "aor_deg": true_angle(spec) + 0.1 * (spec.seed - 3),
            "heap_formed": True,
            "max_overlap_ratio": 0.01,
        }
        result = RunResult(
            run_id=spec.run_id,
            experiment=spec.experiment,
            label=spec.label,
            parameters={},
            seed=spec.seed,
            status="complete",
            measures=measures,
            warnings=[
                "not settled within fidelity.settle_max_time_s: heap",
                "geometry.diameter: 0.0487 m is only 9.7 particle diameters across; at least",
            ],
            run_dir=run_dir,
        )
        write_result(Path(run_dir), result)
        steps = round(1000 * 0.2 / spec.fidelity.timestep_fraction)
        atoms = spec.geometry.particles
        log = Path(run_dir) / "log.liggghts"
        log.write_text(f"Loop time of 1.0 on 1 procs for {steps} steps with {atoms} atoms\n")
        return Outcome(result, "testhost", 1.0)


@pytest.fixture
def task(monkeypatch):
    fake = Task()
    monkeypatch.setattr(sweep_module, "run_task", fake)
    return fake


def test_the_qualification_measures_the_known_answer_and_a_rerun_runs_nothing(task, tmp_path):
    out = tmp_path / "out"
    q = run_qualification(data(), out=out)
    assert len(task.calls) == 4 * 2 * 5  # as given + 3 rungs, 2 sets, 5 seeds
    v = q.verdicts["aor_deg"]
    assert list(q.verdicts) == ["aor_deg"]  # the only lifting-cylinder measure with a band
    assert v.spread["low"].mean == pytest.approx(20 + 4 - 200 / 150)
    assert v.spread["low"].std == pytest.approx(0.1 * math.sqrt(2.5))
    particles = {c.set: c for c in v.checks if c.knob == "particles"}
    assert particles["low"].deviation == pytest.approx(-200 / 150 + 200 / 300)
    assert particles["low"].status == "fail"
    stiffer = {c.set: c for c in v.checks if c.knob == "youngs_modulus"}
    assert stiffer["high"].deviation == 0.0 and stiffer["high"].status == "pass"
    assert v.change == pytest.approx(12.0) and v.change_bands == pytest.approx(12.0)
    assert v.verdict == "does not qualify"
    assert v.reasons == [
        "deviation particles=300 at low -0.667 +- 0.1 > 0.5 (by 0.167)",
        "deviation particles=300 at high -0.667 +- 0.1 > 0.5 (by 0.167)",
    ]
    steps, _ = q.cost("particles=300")
    assert steps == pytest.approx(2 * q.cost(AS_GIVEN)[0])
    assert q.cost("timestep_fraction=0.1")[0] == pytest.approx(2 * q.cost(AS_GIVEN)[0])
    given = next(c for c in q.costs if c.rung == AS_GIVEN and c.set == "low")
    assert given.warnings == {"not_settled": 5, "particles_across": 5}

    folder = out / "qualify" / "lifting_cylinder"
    assert sorted(p.name for p in folder.iterdir()) == [
        "qualify.csv",
        "qualify.json",
        "qualify.md",
        "qualify.png",
    ]
    table = pd.read_csv(folder / "qualify.csv")
    assert len(table) == 2 * 4  # per set: the deck as given and three rungs
    row = table[(table.deck == "particles=300") & (table.set == "high")].iloc[0]
    assert row.deviation == pytest.approx(-2 / 3) and row.status == "fail"
    summary = json.loads((folder / "qualify.json").read_text())
    assert summary["verdicts"]["aor_deg"]["verdict"] == "does not qualify"
    assert summary["qualifies"] is False
    md = (folder / "qualify.md").read_text()
    assert "| aor_deg | +-1 | 0.158 / 0.158 | -0.667 +- 0.1 (x) / -0.667 +- 0.1 (x) |" in md

    calls = len(task.calls)
    again = run_qualification(data(), out=out)
    assert len(task.calls) == calls
    assert again.verdicts["aor_deg"].reasons == v.reasons


def test_a_qualification_can_run_in_parts_and_report_what_it_has(task, tmp_path):
    out = tmp_path / "out"
    first = run_qualification(data(), out=out, knobs=["particles"], write=False)
    assert len(task.calls) == 2 * 2 * 5
    assert [r.knob for r in first.rungs] == ["particles"]
    read = run_qualification(data(), out=out, run=False, write=False)
    assert len(task.calls) == 2 * 2 * 5  # reading runs nothing
    v = read.verdicts["aor_deg"]
    assert v.verdict == "does not qualify"  # the particles rung already fails
    assert any(r.startswith("missing: youngs_modulus=2e+07 at low: 0/5") for r in v.reasons)
    run_qualification(data(), out=out, write=False)
    assert len(task.calls) == 4 * 2 * 5  # only the two missing rungs ran


def test_a_qualifying_deck_exits_0_and_one_that_does_not_exits_1(task, tmp_path):
    path = tmp_path / "wf.yaml"
    import yaml

    path.write_text(yaml.safe_dump(data()))
    args = ["qualify", str(path), "--out", str(tmp_path / "out"), "--knobs"]
    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout):
        assert main([*args, "youngs_modulus,timestep_fraction"]) == 0
        assert main([*args, "particles"]) == 1
    text = stdout.getvalue()
    assert "| aor_deg | +-1 |" in text and "qualifies" in text and "does not qualify" in text
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr):
        assert main([*args, "speeds"]) == 2
    assert "error: --knobs: 'speeds' is not a knob; allowed:" in stderr.getvalue()


def test_failed_runs_and_runs_without_a_number_fail_the_verdict_not_wait_for_more():
    found = values(
        {
            ("low", AS_GIVEN): seeds(22.0, 0.1),
            ("high", AS_GIVEN): seeds(30.0, 0.1)[:3],
            ("low", STIFFER.name): seeds(22.0, 0.1),
            ("high", STIFFER.name): seeds(30.0, 0.1),
        }
    )
    arched = found[("high", AS_GIVEN)]
    found[("high", AS_GIVEN)] = SeedValues(3, {"engine_error": 2}, [], [], [], arched.measures)
    no_heap = found[("low", STIFFER.name)]
    found[("low", STIFFER.name)] = SeedValues(
        5, {}, [], [], [], {"aor_deg": [*no_heap.measures["aor_deg"][:4], math.nan]}
    )
    v = judge_measure("aor_deg", Band(1.0), found, [STIFFER], ["low", "high"], 5)
    assert v.verdict == "does not qualify"
    assert "as given at high: runs failed (engine_error x2)" in v.reasons
    assert "youngs_modulus=2e+07 at low: 1 of 5 complete runs gave no number" in v.reasons
    assert not any(r.startswith("missing") for r in v.reasons)


def test_runs_not_yet_made_are_missing_and_the_seeds_that_gave_a_number_are_judged():
    found = values(
        {
            ("low", AS_GIVEN): seeds(22.0, 0.1),
            ("high", AS_GIVEN): [30.0, 33.0, math.nan, math.nan, 36.0],
            ("low", STIFFER.name): [],
            ("high", STIFFER.name): [],
        }
    )
    found[("low", STIFFER.name)] = SeedValues(0, {"pending": 5}, [], [], [], {"aor_deg": []})
    found[("high", STIFFER.name)] = SeedValues(0, {"interrupted": 5}, [], [], [], {"aor_deg": []})
    v = judge_measure("aor_deg", Band(1.0), found, [STIFFER], ["low", "high"], 5)
    assert "as given at high: 2 of 5 complete runs gave no number" in v.reasons
    assert "seed std at high 3 > 0.5 (x6)" in v.reasons  # over the three numbers
    assert "missing: youngs_modulus=2e+07 at low: 0/5 seeds" in v.reasons
    assert "missing: youngs_modulus=2e+07 at high: 0/5 seeds" in v.reasons
    assert not any("runs failed" in r for r in v.reasons)
