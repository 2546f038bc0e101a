import json
import re

import pytest

import orchestrator.stages as stages
from orchestrator.cli.commands import main
from orchestrator.report.html import write_report
from orchestrator.stages import StageResult, run_stages
from tests.conftest import REPO

STAGED = REPO / "workflows" / "staged_smoke.yaml"


def test_the_report_is_one_file_naming_every_stage_and_its_verdict(staged_out):
    html_path, md_path, json_path = write_report(staged_out)
    html = html_path.read_text()
    for name in ("density", "wall_restitution", "wall_friction", "bulk_friction", "validation"):
        assert f'id="{name}"' in html
    assert re.search(r'class="verdict ambiguous">ambiguous', html)
    assert re.search(r'class="verdict fail">fail', html)
    assert "0.2 .. 0.35" in html
    assert "27.5 <small>(mean of 3 seeds, sd 1.2)</small>" in html
    assert not re.search(r'<(img|script|link)[^>]+(src|href)="(?!data:|#)', html)
    summary = json.loads(json_path.read_text())
    assert [s["verdict"] for s in summary["stages"]][-1] == "fail"
    assert "| bulk_friction | factorial | ambiguous |" in md_path.read_text()


def test_report_command_and_a_directory_without_a_calibration(staged_out, tmp_path, capsys):
    assert main(["report", str(staged_out)]) == 0
    assert "report.html" in capsys.readouterr().out
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["report", str(empty)]) != 0
    assert "nothing to report" in capsys.readouterr().err


def test_the_report_lists_each_replicate_target_with_its_band(tmp_path, monkeypatch):
    """A target from replicates survives the staged run (stage sub-workflows re-validate
    the dumped targets) and the report shows n, mean, s, half-width and confidence."""
    import yaml

    from orchestrator.workflow.replicates import band

    data = yaml.safe_load(STAGED.read_text())
    replicates = [26.4, 25.1, 27.0, 25.9, 26.6]
    data["experiments"][3]["targets"] = {
        "aor_deg": {"replicates": replicates, "confidence": 0.9, "error_floor": 0.2}
    }
    seen = {}

    def runner(sub, stage, fixed, stage_dir, options):
        for e in sub.experiments:
            seen.update({(e.label, m): t for m, t in e.targets.items()})
        stage_dir.mkdir(parents=True, exist_ok=True)
        return StageResult(stage.name, stage.method, "unique", {}, fixed, {}, str(stage_dir))

    monkeypatch.setattr(stages, "RUNNERS", dict.fromkeys(stages.RUNNERS, runner))
    run_stages(data, out=tmp_path)
    expected = band(replicates, 0.9, 0.2)
    target = seen[("lifting_cylinder", "aor_deg")]
    assert (target.value, target.error) == (pytest.approx(expected.mean), expected.half_width)
    html = write_report(tmp_path)[0].read_text()
    rows = re.findall(r'<tr class="replicates">(.*?)</tr>', html, re.S)
    assert len(rows) == 1
    cells = re.findall(r"<td>(.*?)</td>", rows[0], re.S)
    assert cells[:9] == [
        "lifting_cylinder",
        "aor_deg",
        "5",
        f"{expected.mean:.4g}",
        f"{expected.std:.4g}",
        f"{expected.t:.4g}",
        f"{expected.half_width:.4g}",
        "90 %",
        "0.2",
    ]
    assert "26.4, 25.1, 27, 25.9, 26.6" in cells[10]


def _ledger_with_warnings(folder, runs):
    """A ledger in ``folder`` whose runs (``(status, [warning, ...])``) left a result.json
    with those warnings, as the run pipeline writes them."""
    from orchestrator.layout import RUN_RESULT_NAME, run_dir
    from orchestrator.sweep.ledger import Finished, Ledger, NewRun

    with Ledger.of(folder) as ledger:
        for k, (status, warnings) in enumerate(runs):
            run_id = f"run{k:02d}"
            directory = run_dir(folder, run_id)
            directory.mkdir(parents=True)
            ledger.add([NewRun(run_id, "lifting_cylinder", "lc", {}, 10007, str(directory))])
            ledger.start(run_id)
            if status == "pending":
                continue
            ledger.finish(run_id, Finished(status, {}, None if status == "complete" else "x"))
            result = {"run_id": run_id, "status": status, "warnings": warnings}
            (directory / RUN_RESULT_NAME).write_text(json.dumps(result))


def test_each_stage_lists_its_runs_warnings_counted_by_kind(staged_out):
    """Warnings made by their real producers, in known numbers per run, are counted by
    kind per stage: runs raising the kind and the sentences over all runs."""
    from orchestrator.experiments.base import particles_across_warning
    from orchestrator.experiments.rotating_drum import froude_warning
    from orchestrator.measures.overlap import overlap_warning

    overlap = overlap_warning(0.09)
    across = particles_across_warning("diameter", 0.03, 0.005)
    height = particles_across_warning("height", 0.02, 0.005)
    settled = "not settled within fidelity.settle_max_time_s: heap"
    froude = froude_warning(0.8)
    _ledger_with_warnings(
        staged_out / "stages" / "bulk_friction",
        [
            ("complete", [across, height, overlap]),
            ("complete", [across, settled]),
            ("failed", [across]),
            ("complete", []),
            ("pending", [overlap]),  # not finished: its warnings do not count
        ],
    )
    _ledger_with_warnings(staged_out / "stages" / "validation", [("complete", [froude])])
    html = write_report(staged_out)[0].read_text()
    sections = dict(re.findall(r'<section id="(\w+)">(.*?)</section>', html, re.S))
    rows = {
        name: [
            re.findall(r"<td>(.*?)</td>", row, re.S)[:3]
            for row in re.findall(r'<tr class="warning">(.*?)</tr>', body, re.S)
        ]
        for name, body in sections.items()
    }
    assert rows["bulk_friction"] == [
        ["particles_across", "3", "4"],
        ["not_settled", "1", "1"],
        ["overlap_too_large", "1", "1"],
    ]
    assert rows["validation"] == [["froude_regime", "1", "1"]]
    assert rows["density"] == []
    assert "raised no warnings" in sections["density"]
    summary = json.loads((staged_out / "summary.json").read_text())
    by_stage = {s["name"]: s["warnings"] for s in summary["stages"]}
    assert by_stage["bulk_friction"] == {
        "particles_across": 3,
        "not_settled": 1,
        "overlap_too_large": 1,
    }


def test_every_warning_the_code_raises_has_a_kind():
    """The sentences of the warning producers are recognised, none falls to ``other``."""
    from orchestrator.experiments.base import particles_across_warning
    from orchestrator.experiments.rotating_drum import froude_warning
    from orchestrator.measures.overlap import overlap_warning
    from orchestrator.sweep.run_warnings import warning_kind

    assert warning_kind(overlap_warning(0.2)) == "overlap_too_large"
    assert warning_kind(particles_across_warning("width", 0.01, 0.004)) == "particles_across"
    assert warning_kind(froude_warning(0.9)) == "froude_regime"
    assert warning_kind("not settled within fidelity.settle_max_time_s: fill") == "not_settled"
    assert warning_kind("no final.vtp for ParaView: no dump") == "no_paraview_output"
    assert warning_kind("something new") == "other"


def test_a_calibration_report_counts_the_warnings_its_runs_recorded(tmp_path):
    """End to end through the run pipeline (fake engine): every run of a 150-particle
    lifting cylinder is below 10 diameters across, and the report says so once, with
    the number of runs, in the calibration's section."""
    from orchestrator import api
    from tests.fake_engine import calls, fake_engine
    from tests.sweep_workflow import calibration_workflow

    engine = fake_engine(tmp_path / "engine")
    factorial = {"method": "factorial", "levels": 3}
    workflow = calibration_workflow(tmp_path, engine, factorial, {"value": 27.0, "error": 1.0})
    out = tmp_path / "out"
    api.calibrate(workflow, out=out, workers=2)
    runs = len(calls(engine))
    assert runs == 3
    html = api.report(out)[0].read_text()
    section = re.search(r'<section id="calibration">(.*?)</section>', html, re.S).group(1)
    rows = [
        re.findall(r"<td>(.*?)</td>", row, re.S)
        for row in re.findall(r'<tr class="warning">(.*?)</tr>', section, re.S)
    ]
    assert [r[:3] for r in rows] == [["particles_across", str(runs), str(runs)]]
    assert "geometry.diameter" in rows[0][4]
