import pytest

import orchestrator.stages as stages
from orchestrator.errors import ConfigError
from orchestrator.run.runspec import build_specs
from orchestrator.stages import StageResult, run_stages, stage_workflow
from orchestrator.workflow.load import load_workflow
from tests.conftest import REPO

STAGED = REPO / "workflows" / "staged_smoke.yaml"


def test_values_of_earlier_stages_are_fixed_in_the_next_stages_run_specs():
    workflow = load_workflow(STAGED)
    stage = workflow.stages[3]  # bulk_friction
    fixed = {"density": 2860.0, "wall_restitution": 0.45, "wall_sliding_friction": 0.4}
    sub = stage_workflow(workflow, stage, fixed)
    assert [e.label for e in sub.experiments] == ["lifting_cylinder"]
    assert list(sub.parameters) == ["rolling_friction"]
    assert sub.calibration.method == "factorial" and sub.calibration.levels == 4
    (spec,) = build_specs(sub)
    assert spec.material.density == 2860.0
    assert spec.contact.wall_restitution == 0.45
    assert spec.contact.wall_sliding_friction == 0.4


def fake_runners(monkeypatch, calls, fail_at=None):
    def runner(sub, stage, fixed, stage_dir, options):
        calls.append((stage.name, dict(fixed)))
        if stage.name == fail_at:
            raise RuntimeError("the machine went down")
        values = {p: 0.1 * len(calls) for p in stage.parameters} or dict.fromkeys(stage.assign, 0.5)
        if stage.method == "density":
            values = {"density": 2800.0}
        verdict = {"validate": "pass", "direct": "assigned", "density": "converged"}.get(
            stage.method, "unique"
        )
        return StageResult(stage.name, stage.method, verdict, values, fixed, {}, str(stage_dir))

    monkeypatch.setattr(stages, "RUNNERS", dict.fromkeys(stages.RUNNERS, runner))


def test_stages_run_in_order_and_pass_their_values_on(monkeypatch, tmp_path):
    calls = []
    fake_runners(monkeypatch, calls)
    staged = run_stages(STAGED, out=tmp_path)
    assert [name for name, _ in calls] == [s.name for s in load_workflow(STAGED).stages]
    assert calls[1][1] == {"density": 2800.0}
    assert calls[-1][1]["rolling_friction"] == pytest.approx(0.4)
    assert staged.ok and staged.final["density"] == 2800.0


def test_a_rerun_skips_finished_stages_and_resumes_where_it_crashed(monkeypatch, tmp_path):
    calls = []
    fake_runners(monkeypatch, calls, fail_at="bulk_friction")
    with pytest.raises(RuntimeError):
        run_stages(STAGED, out=tmp_path)
    assert [n for n, _ in calls] == [
        "density",
        "wall_restitution",
        "wall_friction",
        "bulk_friction",
    ]
    calls.clear()
    fake_runners(monkeypatch, calls)
    staged = run_stages(STAGED, out=tmp_path)
    assert [n for n, _ in calls] == ["bulk_friction", "validation"]
    assert staged.ok


def test_a_changed_stage_input_reruns_that_stage(monkeypatch, tmp_path):
    calls = []
    fake_runners(monkeypatch, calls)
    run_stages(STAGED, out=tmp_path)
    calls.clear()
    run_stages(STAGED, ["experiments.4.geometry.particles=800"], out=tmp_path)
    assert [n for n, _ in calls] == ["validation"]


def test_no_overlap_stops_the_procedure_with_a_clear_message(monkeypatch, tmp_path):
    def runner(sub, stage, fixed, stage_dir, options):
        verdict = "no_overlap" if stage.name == "bulk_friction" else "assigned"
        details = {"advice": "aor_deg never reaches 40 +- 1"} if verdict == "no_overlap" else {}
        return StageResult(stage.name, stage.method, verdict, {}, fixed, details, "")

    monkeypatch.setattr(stages, "RUNNERS", dict.fromkeys(stages.RUNNERS, runner))
    staged = run_stages(STAGED, out=tmp_path / "a")
    assert staged.stopped_at == "bulk_friction"
    assert "no_overlap: aor_deg never reaches 40" in staged.message
    assert "--keep-going" in staged.message
    assert [s.name for s in staged.stages][-1] == "bulk_friction"
    going = run_stages(STAGED, out=tmp_path / "b", keep_going=True)
    assert going.ok and going.stages[-1].name == "validation"


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        ({"experiments": ["nope"]}, "no experiment named 'nope'"),
        ({"method": "factorial", "parameters": []}, "needs free parameters"),
        ({"parameters": ["sliding_friction"]}, "'sliding_friction' has no range"),
        ({"repeats": 3}, r"repeats: 3 seeds are for direct and validate stages"),
    ],
)
def test_stage_errors_name_the_stage_and_field(edit, message):
    import yaml

    data = yaml.safe_load(STAGED.read_text())
    data["stages"][3].update(edit)
    with pytest.raises(ConfigError, match=message) as info:
        load_workflow(data)
    assert "stages[3]" in str(info.value)


def test_each_stage_records_its_own_wall_time_and_a_rerun_keeps_it(monkeypatch, tmp_path):
    """Each stage's wall time is its own span of the clock (the second stage took 30 s),
    and a rerun that skips finished stages reports what they took, not zero."""
    ticks = iter([0.0, 1.0, 10.0, 40.0, 50.0, 51.0, 60.0, 61.0, 70.0, 71.0])

    def runner(sub, stage, fixed, stage_dir, options):
        return StageResult(stage.name, stage.method, "assigned", {}, fixed, {}, str(stage_dir))

    monkeypatch.setattr(stages.time, "monotonic", lambda: next(ticks))
    monkeypatch.setattr(stages, "RUNNERS", dict.fromkeys(stages.RUNNERS, runner))
    staged = run_stages(STAGED, out=tmp_path)
    assert [s.wall_s for s in staged.stages] == [1.0, 30.0, 1.0, 1.0, 1.0]
    monkeypatch.setattr(stages.time, "monotonic", lambda: 1e9)
    again = run_stages(STAGED, out=tmp_path)
    assert [s.wall_s for s in again.stages] == [1.0, 30.0, 1.0, 1.0, 1.0]


def test_a_validation_judges_the_seed_mean_and_lists_a_failed_run(monkeypatch, tmp_path):
    """Funnel target 22 +- 3: seeds reading 18.5 and 24.5 average 21.5, inside, though the
    first alone is outside; the third seed's failure is listed with its kind and reason and
    left out of the mean."""
    from orchestrator.sweep.launcher import SweepReport

    workflow = load_workflow(STAGED, ["stages.4.repeats=3"])
    stage = workflow.stages[4]
    sub = stage_workflow(workflow, stage, {})
    asked = {}

    def fake_sweep(sub, *, out, points, repeats, **options):
        asked["repeats"] = repeats
        row = {"label": "funnel", "parameters": {}, "failure_kind": None, "failure_reason": None}
        rows = [
            {**row, "id": "a", "seed": 1, "status": "complete", "measures": {"aor_deg": 18.5}},
            {**row, "id": "b", "seed": 2, "status": "complete", "measures": {"aor_deg": 24.5}},
            {
                **row,
                "id": "c",
                "seed": 3,
                "status": "failed",
                "measures": {},
                "failure_kind": "unstable",
                "failure_reason": "particles left the box",
            },
        ]
        return SweepReport(out, None, {}, rows=rows)

    monkeypatch.setattr(stages, "run_sweep", fake_sweep)
    result = stages.RUNNERS["validate"](sub, stage, {}, tmp_path, {})
    check = result.details["checks"]["funnel"]
    assert asked["repeats"] == 3
    assert result.verdict == "pass"
    assert check["targets"]["aor_deg"]["value"] == pytest.approx(21.5)
    assert check["targets"]["aor_deg"]["seed_std"] == pytest.approx(4.243, abs=1e-3)
    assert check["runs"] == 2
    assert [(f["seed"], f["failure_kind"]) for f in check["failures"]] == [(3, "unstable")]


def test_a_validation_whose_every_run_failed_fails_with_the_reason(monkeypatch, tmp_path):
    from orchestrator.sweep.launcher import SweepReport

    workflow = load_workflow(STAGED)
    stage = workflow.stages[4]
    sub = stage_workflow(workflow, stage, {})
    row = {
        "label": "funnel",
        "id": "a",
        "seed": 1,
        "parameters": {},
        "status": "failed",
        "measures": {},
        "failure_kind": "timeout",
        "failure_reason": "ran past 300 s",
    }
    monkeypatch.setattr(
        stages, "run_sweep", lambda *a, out, **k: SweepReport(out, None, {}, rows=[row])
    )
    result = stages.RUNNERS["validate"](sub, stage, {}, tmp_path, {})
    assert result.verdict == "fail"
    assert result.details["checks"]["funnel"]["failure"] == "ran past 300 s"
