"""The fidelity ladder without the engine: a stand-in task whose cost and answer follow
known functions of the rung, so the recommendation has a known right answer."""

import contextlib
import io
import json
import math
import threading
from pathlib import Path

import pandas as pd
import pytest
import yaml

from orchestrator.cli.commands import main
from orchestrator.errors import ConfigError
from orchestrator.fidelity.ladder import (
    Rung,
    default_rungs,
    ladder_rungs,
    reference_rung,
    rung_workflow,
)
from orchestrator.fidelity.report import apply_recommendation, summarise
from orchestrator.fidelity.run import run_ladder
from orchestrator.run.pipeline import RunResult, write_result
from orchestrator.run.worker import Outcome
from orchestrator.sweep import launcher as sweep_module
from orchestrator.workflow.configs import FidelityLadderConfig
from orchestrator.workflow.load import load_workflow
from tests.sweep_workflow import workflow_data

PARTICLES = 400


def data(**ladder):
    wf = workflow_data(design=None)
    wf["experiments"] = [
        {
            "kind": "lifting_cylinder",
            "geometry": {"particles": PARTICLES, "lift_speed": 0.025},
            "targets": {"aor_deg": {"value": 30.0, "error": 1.0}},
        }
    ]
    if ladder:
        wf["fidelity_ladder"] = ladder
    return wf


def true_angle(spec) -> float:
    """Converges with particle count: 32 - 400 / N (1 deg off at 400, 0.5 at 800)."""
    return 32.0 - 400.0 / spec.geometry.particles


class CostTask:
    """Wall time ~ particles x steps; answer = true_angle + seed noise of known size."""

    def __init__(self, noise=0.1):
        self.calls = []
        self.noise = noise
        self.lock = threading.Lock()

    def __call__(self, spec, run_dir, keep_dumps, stop):
        with self.lock:
            self.calls.append(spec.run_id)
        f = spec.fidelity
        cost = spec.geometry.particles / 100.0 * (0.2 / f.timestep_fraction)
        cost *= math.sqrt(spec.material.youngs_modulus / 5e6)
        noise = self.noise * (spec.seed - 2)  # seeds 1, 2, 3 -> -n, 0, +n
        measures = {
            "aor_deg": true_angle(spec) + noise,
            "heap_formed": True,
            "particles": spec.geometry.particles,
            "max_overlap_ratio": 0.004 * (5e6 / spec.material.youngs_modulus) ** 0.4,
        }
        result = RunResult(
            run_id=spec.run_id,
            experiment=spec.experiment,
            label=spec.label,
            parameters={},
            seed=spec.seed,
            status="complete",
            measures=measures,
            loop_time_s=0.9 * cost,
            run_dir=run_dir,
        )
        write_result(Path(run_dir), result)  # as the worker does: the run folder holds it
        return Outcome(result, "testhost", cost)


@pytest.fixture
def task(monkeypatch):
    fake = CostTask()
    monkeypatch.setattr(sweep_module, "run_task", fake)
    return fake


PARTICLE_RUNGS = {
    "rungs": [
        {"name": f"p{n}", "knob": "particles", "overrides": {"experiment.geometry.particles": n}}
        for n in (200, 400, 800, 1600)
    ]
}


def test_default_ladders_scale_the_workflows_own_values():
    wf = load_workflow(data())
    rungs = default_rungs(wf, "lifting_cylinder")
    by_knob = {}
    for r in rungs:
        by_knob.setdefault(r.knob, []).append(r)
    assert list(by_knob) == [
        "particles",
        "youngs_modulus",
        "timestep_fraction",
        "settle_velocity",
        "coarse_graining",
    ]
    assert [r.value for r in by_knob["particles"]] == [200, 400, 800]
    assert [r.value for r in by_knob["coarse_graining"]] == [1.0, 1.3, 1.6]
    assert [r.value for r in by_knob["youngs_modulus"]] == [5e6, 2e7, 1e8]
    faithful = {k: next(r.value for r in v if r.reference) for k, v in by_knob.items()}
    assert faithful == {
        "particles": 800,
        "youngs_modulus": 1e8,
        "timestep_fraction": 0.1,
        "settle_velocity": 0.002,
        "coarse_graining": 1.0,
    }


def test_a_rig_speed_is_a_test_condition_laddered_only_when_asked():
    wf = load_workflow(data())
    speed = default_rungs(wf, "lifting_cylinder", ["speed"])
    assert [r.value for r in speed] == pytest.approx([0.0125, 0.025, 0.05])
    assert next(r.value for r in speed if r.reference) == pytest.approx(0.0125)


def test_coarse_graining_rungs_keep_the_rig_and_its_first_rung_is_the_workflow_as_given():
    from orchestrator.run.runspec import build_specs

    base = load_workflow(data())
    rungs = [r for r in default_rungs(base, "lifting_cylinder") if r.knob == "coarse_graining"]
    specs = {r.value: build_specs(rung_workflow(base, r, "lifting_cylinder"), {})[0] for r in rungs}
    (as_given,) = build_specs(rung_workflow(base, None, "lifting_cylinder"), {})
    assert specs[1.0].run_id == as_given.run_id
    scale = specs[1.6].fidelity.particle_scale
    assert (scale.method, scale.factor) == ("coarse_graining", 1.6)


def test_knobs_that_do_not_apply_are_left_out_or_refused_when_asked_for():
    wf = load_workflow(
        {**data(), "experiments": [{"kind": "bulk_density", "geometry": {"width_diameters": 10}}]}
    )
    knobs = {r.knob for r in default_rungs(wf, "bulk_density")}
    assert "particles" not in knobs and "youngs_modulus" in knobs
    with pytest.raises(ConfigError, match="particles") as err:
        default_rungs(wf, "bulk_density", ["particles"])
    assert err.value.field == "fidelity_ladder.knobs"


def test_a_rung_changes_only_what_it_overrides_and_keeps_one_experiment():
    base = load_workflow(data())
    rung = Rung("soft", "ladder", {"experiment.fidelity.timestep_fraction": 0.3})
    wf = rung_workflow(base, rung, "lifting_cylinder")
    assert len(wf.experiments) == 1 and wf.design is None
    assert wf.fidelity_for(wf.experiments[0]).timestep_fraction == 0.3
    assert wf.material == base.material and wf.contact == base.contact


def test_without_a_flag_the_most_faithful_rung_is_the_one_that_dominates():
    base = load_workflow(data(**PARTICLE_RUNGS))
    rungs = ladder_rungs(base, "lifting_cylinder")
    workflows = {r.name: rung_workflow(base, r, "lifting_cylinder") for r in rungs}
    assert reference_rung(rungs, workflows).name == "p1600"
    mixed = [
        Rung("many_soft", "mixed", {"experiment.geometry.particles": 800}),
        Rung("few_stiff", "mixed", {"material.youngs_modulus": 2e7}),
    ]
    workflows = {r.name: rung_workflow(base, r, "lifting_cylinder") for r in mixed}
    with pytest.raises(ConfigError, match="reference: true"):
        reference_rung(mixed, workflows)


def test_the_ladder_recommends_the_cheapest_rung_within_the_targets_error(task, tmp_path):
    report = run_ladder(data(**PARTICLE_RUNGS), out=tmp_path / "out", seeds=3, write=False)
    knob = report.knobs["particles"]
    # 32 - 400/N against N = 1600 (31.75): p200 is 1.75 off, p400 0.75 -> within 1.0
    assert knob["reference"] == "p1600"
    assert knob["recommended"] == "p400"
    assert knob["speedup"] == pytest.approx(4.0)
    table = report.table.set_index("rung")
    assert table.loc["p400", "aor_deg_deviation"] == pytest.approx(-0.75)
    assert table.loc["p400", "aor_deg_std"] == pytest.approx(0.1)
    assert not table.loc["p200", "aor_deg_within"]
    assert table.loc["p400", "wall_time_s_mean"] == pytest.approx(4.0)
    assert report.judged["aor_deg"] == {
        "tolerance": 1.0,
        "relative": None,
        "source": "target error",
    }
    assert "particles" not in report.judged  # a count is reported, not judged
    assert report.judged["heap_formed"]["tolerance"] == 0.0
    assert report.recommended_overrides == {"experiments.0.geometry.particles": 400}
    assert report.combined["estimated_speedup"] == pytest.approx(1.0)  # 400 is as given
    # 4 rungs x 3 seeds, each run once
    assert len(task.calls) == 12


def test_the_report_files_are_written_and_a_rerun_runs_nothing(task, tmp_path):
    out = tmp_path / "out"
    report = run_ladder(data(**PARTICLE_RUNGS), out=out, seeds=3)
    names = {p.name for p in report.files}
    assert {"fidelity.csv", "fidelity.json", "runtime_vs_deviation_particles.png"} <= names
    assert "measures_vs_particles.png" in names
    for path in report.files:
        assert path.stat().st_size > 0
    table = pd.read_csv(report.report_dir / "fidelity.csv")
    assert list(table["rung"]) == ["p200", "p400", "p800", "p1600"]
    summary = json.loads((report.report_dir / "fidelity.json").read_text())
    assert summary["knobs"]["particles"]["recommended"] == "p400"
    calls = len(task.calls)
    run_ladder(data(**PARTICLE_RUNGS), out=out, seeds=3)
    assert len(task.calls) == calls


def test_a_rung_with_failed_or_too_soft_runs_is_never_recommended(monkeypatch, tmp_path):
    class Failing(CostTask):
        def __call__(self, spec, run_dir, keep_dumps, stop):
            outcome = super().__call__(spec, run_dir, keep_dumps, stop)
            if spec.geometry.particles == 400 and spec.seed == 2:
                outcome.result.status = "failed"
                outcome.result.failure_kind = "lost_atoms"
                outcome.result.measures = {}
            if spec.geometry.particles == 800:
                outcome.result.measures["max_overlap_ratio"] = 0.08
            return outcome

    monkeypatch.setattr(sweep_module, "run_task", Failing())
    report = run_ladder(data(**PARTICLE_RUNGS), out=tmp_path / "out", seeds=3, write=False)
    table = report.table.set_index("rung")
    assert table.loc["p400", "complete"] == 2
    assert "lost_atoms x1" in table.loc["p400", "failures"]
    assert table.loc["p800", "overlap_too_large"]
    assert report.knobs["particles"]["recommended"] == "p1600"
    assert "measured" not in report.combined  # one knob: nothing to combine
    notes = " ".join(report.knobs["particles"]["notes"])
    assert "p400: 2/3 complete" in notes and "p800: overlap_too_large" in notes


def test_noise_larger_than_the_tolerance_is_said(monkeypatch, tmp_path):
    monkeypatch.setattr(sweep_module, "run_task", CostTask(noise=2.0))
    report = run_ladder(data(**PARTICLE_RUNGS), out=tmp_path / "out", seeds=3, write=False)
    notes = " ".join(report.knobs["particles"]["notes"])
    assert "more seeds are needed" in notes
    # seed noise 2 deg: no cheaper rung's deviation is resolved to 1 deg, however close
    # its mean happens to come
    assert report.knobs["particles"]["recommended"] == "p1600"


def test_without_targets_every_float_measure_is_judged_at_the_relative_tolerance():
    rows = {
        name: [
            {
                "status": "complete",
                "wall_time_s": t,
                "loop_time_s": t,
                "measures": {"packing_fraction": p, "mass_kg": m, "particles": 10},
            }
            for _ in range(2)
        ]
        for name, t, p, m in (("coarse", 1.0, 0.58, 1.0), ("fine", 5.0, 0.60, 1.2))
    }
    rungs = [Rung("coarse", "k", {"a": 1}), Rung("fine", "k", {"a": 2}, reference=True)]
    report = summarise(
        rungs,
        rows,
        None,
        measures={"packing_fraction": "1", "mass_kg": "kg", "particles": "1"},
        targets={},
        ladder=FidelityLadderConfig(relative_tolerance=0.05),
        seeds=2,
    )
    assert set(report.judged) == {"packing_fraction", "mass_kg"}
    table = report.table.set_index("rung")
    assert table.loc["coarse", "packing_fraction_tolerance"] == pytest.approx(0.03)
    assert table.loc["coarse", "packing_fraction_within"]  # 0.02 off
    assert not table.loc["coarse", "mass_kg_within"]  # 0.2 off, tolerance 0.06
    assert report.knobs["k"]["recommended"] == "fine"


def test_apply_writes_a_valid_copy_with_the_recommended_overrides(task, tmp_path):
    source = tmp_path / "wf.yaml"
    source.write_text(yaml.safe_dump(data(**PARTICLE_RUNGS)))
    report = run_ladder(source, out=tmp_path / "out", seeds=3)
    written = apply_recommendation(source, report, tmp_path / "applied.yaml")
    applied = load_workflow(written)
    assert applied.experiments[0].geometry["particles"] == 400
    assert applied.fidelity_ladder is not None
    assert written.read_text().startswith("#")


def test_the_command_prints_the_recommendation_and_applies_it(task, tmp_path):
    source = tmp_path / "wf.yaml"
    source.write_text(yaml.safe_dump(data(**PARTICLE_RUNGS)))
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(
            [
                "fidelity",
                str(source),
                "--experiment",
                "lifting_cylinder",
                "--seeds",
                "3",
                "--out",
                str(tmp_path / "out"),
                "--apply",
                str(tmp_path / "applied.yaml"),
            ]
        )
    assert code == 0, err.getvalue()
    text = out.getvalue()
    assert "recommended p400" in text
    assert "experiments.0.geometry.particles=400" in text
    assert load_workflow(tmp_path / "applied.yaml").experiments[0].geometry["particles"] == 400


def test_ladder_schema_errors_name_the_field_and_what_is_allowed():
    bad_path = {
        "rungs": [
            {"name": "a", "overrides": {"experiment.geometry.partcles": 100}},
            {"name": "b", "overrides": {"experiment.geometry.particles": 200}},
        ]
    }
    with pytest.raises(ConfigError, match=r"rungs\[0\].overrides.*did you mean 'particles'"):
        load_workflow(data(**bad_path))
    with pytest.raises(ConfigError, match=r"tolerance.aor_dg.*did you mean 'aor_deg'"):
        load_workflow(data(**PARTICLE_RUNGS, tolerance={"aor_dg": 1.0}))
    with pytest.raises(ConfigError, match="knobs"):
        load_workflow(data(**PARTICLE_RUNGS, knobs=["particles"]))
    with pytest.raises(ConfigError, match="'particles', 'youngs_modulus'"):
        load_workflow(data(knobs=["partcles"]))
    twice = {"rungs": [{"name": "a", "overrides": ["material.youngs_modulus=2e7"]}] * 2}
    with pytest.raises(ConfigError, match="'a' is used twice"):
        load_workflow(data(**twice))
    with pytest.raises(ConfigError, match="experiment"):
        load_workflow(data(experiment="drum"))


def angle_knob(rungs, rows, knob, **ladder):
    """The knob summary of rungs judged on aor_deg against a 1-degree target error."""
    report = summarise(
        rungs,
        rows,
        None,
        measures={"aor_deg": "deg"},
        targets={"aor_deg": 1.0},
        ladder=FidelityLadderConfig(**ladder),
        seeds=3,
        as_given={"given"},
    )
    return report.knobs[knob]


def rung_rows(wall, steps, aor, seeds=3):
    return [
        {
            "status": "complete",
            "wall_time_s": wall,
            "loop_time_s": wall,
            "particle_steps": steps,
            "measures": {"aor_deg": aor + 0.1 * (k - 1)},
        }
        for k in range(seeds)
    ]


def test_cost_is_engine_work_and_equal_work_goes_to_the_most_faithful_rung():
    """Wall times on a shared machine scatter; particle-steps do not."""
    rungs = [
        Rung("loose", "settle", {"a": 1}),
        Rung("given", "settle", {"a": 2}),
        Rung("tight", "settle", {"a": 3}, reference=True),
        Rung("fewer_steps", "settle", {"a": 4}),
    ]
    rows = {
        "loose": rung_rows(8.0, 1000, 30.0),
        "given": rung_rows(11.0, 1000, 30.0),
        "tight": rung_rows(12.0, 1000, 30.0),
        "fewer_steps": rung_rows(13.0, 800, 33.0),  # cheaper work, but 3 deg off
    }

    def knob():
        return angle_knob(rungs, rows, "settle")

    assert knob()["recommended"] == "tight"
    assert knob()["ranked_by"] == "particle_steps"
    rows["fewer_steps"] = rung_rows(13.0, 800, 30.5)
    assert knob()["recommended"] == "fewer_steps"
    assert knob()["work_ratio"] == pytest.approx(1000 / 800)


def test_the_runtime_overview_sets_every_experiment_on_one_axis(tmp_path):
    from orchestrator.fidelity.plots import plot_runtime_overview

    entries = [
        {"label": "lifting_cylinder", "status": "complete", "wall_time_s": 8.0, "particles": 500},
        {"label": "drop_test", "status": "complete", "wall_time_s": 0.6, "particles": 1},
        {"label": "funnel", "status": "failed", "wall_time_s": 3.0, "note": "underfilled"},
        {"label": "cone", "status": "no smoke workflow"},
    ]
    path = plot_runtime_overview(entries, tmp_path / "overview.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_example_ladder_workflow_validates_with_a_reference_per_knob(repo):
    wf = load_workflow(repo / "workflows" / "lifting_cylinder_fidelity.yaml")
    rungs = ladder_rungs(wf, "lifting_cylinder")
    workflows = {r.name: rung_workflow(wf, r, "lifting_cylinder") for r in rungs}
    references = {
        knob: reference_rung([r for r in rungs if r.knob == knob], workflows).name
        for knob in ("particles", "lift_speed")
    }
    assert references == {"particles": "particles=1000", "lift_speed": "lift=0.0125"}


def test_with_confidence_a_rung_must_be_within_tolerance_by_its_standard_errors():
    rungs = [Rung("coarse", "k", {"a": 1}), Rung("fine", "k", {"a": 2}, reference=True)]
    rows = {"coarse": rung_rows(1.0, 100, 30.6), "fine": rung_rows(5.0, 500, 30.0)}

    def recommended(confidence):
        return angle_knob(rungs, rows, "k", confidence=confidence)["recommended"]

    # deviation 0.6, standard error sqrt(2 x 0.01 / 3) = 0.08
    assert recommended(0.0) == "coarse"
    assert recommended(2.0) == "coarse"
    rows["coarse"] = rung_rows(1.0, 100, 30.95)
    assert recommended(0.0) == "coarse"
    assert recommended(2.0) == "fine"


class InteractingTask(CostTask):
    """Angle 32 - 200 / N; the 0.3 time step lowers it by 0.1, but by 0.6 below 400
    particles: each knob alone is within 1 degree, the two together are not. The seed
    scatter grows a little with the time step, so no two rungs give identical runs."""

    def __call__(self, spec, run_dir, keep_dumps, stop):
        outcome = super().__call__(spec, run_dir, keep_dumps, stop)
        scatter = self.noise * (1.0 + spec.fidelity.timestep_fraction) * (spec.seed - 2)
        angle = 32.0 - 200.0 / spec.geometry.particles + scatter
        if spec.fidelity.timestep_fraction > 0.25:
            angle -= 0.6 if spec.geometry.particles < 400 else 0.1
        outcome.result.measures["aor_deg"] = angle
        return outcome


PARTICLE_AND_TIMESTEP_RUNGS = {
    "rungs": [
        *(
            {
                "name": f"p{n}",
                "knob": "particles",
                "overrides": {"experiment.geometry.particles": n},
            }
            for n in (200, 400, 800)
        ),
        *(
            {
                "name": f"dt{f}",
                "knob": "timestep",
                "overrides": {"experiment.fidelity.timestep_fraction": f},
            }
            for f in (0.1, 0.2, 0.3)
        ),
    ]
}


def test_the_combined_recommendation_is_run_and_judged_so_an_interaction_shows(
    monkeypatch, tmp_path
):
    fake = InteractingTask()
    monkeypatch.setattr(sweep_module, "run_task", fake)
    report = run_ladder(
        data(**PARTICLE_AND_TIMESTEP_RUNGS), out=tmp_path / "out", seeds=3, write=False
    )
    assert report.knobs["particles"]["recommended"] == "p200"
    assert report.knobs["timestep"]["recommended"] == "dt0.3"
    assert report.combined["estimated_deviation"]["aor_deg"] == pytest.approx(-0.85)
    measured = report.combined["measured"]
    # 200 particles at 0.3: 31 - 0.6 = 30.4 against the as-given 31.5 (400 at 0.2), and
    # the as-given rung's own deviations: -0.25 (particles vs 800) and 0 (time step)
    aor = measured["measures"]["aor_deg"]
    assert aor["offset_from_as_given"] == pytest.approx(-1.1)
    assert aor["deviation"] == pytest.approx(-1.35)
    assert aor["within"] is False and measured["acceptable"] is False
    # cost ~ N / dt: 400 / 0.2 against 200 / 0.3
    assert measured["speedup"] == pytest.approx(3.0)
    assert measured["complete"] == 3
    assert "NOT within tolerance" in report.describe()
    # 6 rungs + the combination, 3 seeds each; the as-given rung is p400 = dt0.2, cached
    assert len(fake.calls) == 3 * (6 - 1 + 1)


def test_when_no_knob_can_be_reduced_the_combination_is_the_most_faithful_scene(
    monkeypatch, tmp_path
):
    monkeypatch.setattr(sweep_module, "run_task", InteractingTask(noise=2.0))
    report = run_ladder(
        data(**PARTICLE_AND_TIMESTEP_RUNGS), out=tmp_path / "out", seeds=3, write=False
    )
    assert report.knobs["particles"]["recommended"] == "p800"
    assert report.knobs["timestep"]["recommended"] == "dt0.1"
    # 800 particles at 0.1 (31.75) against the workflow as given, 400 at 0.2 (31.5)
    measured = report.combined["measured"]
    assert measured["most_faithful"] and measured["acceptable"]
    aor = measured["measures"]["aor_deg"]
    assert aor["deviation"] == 0.0
    assert aor["offset_from_as_given"] == pytest.approx(0.25)
    assert aor["knobs_added"] == pytest.approx(-0.25)
    text = report.describe()
    assert "the workflow as given differs by -0.25" in text
    assert "the knobs one by one add up to -0.25" in text
