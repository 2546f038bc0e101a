import json
import re

import pytest

import orchestrator.stages as stages
from orchestrator.cli.commands import main
from orchestrator.report.html import write_report
from orchestrator.stages import StageResult, run_stages
from tests.conftest import REPO

STAGED = REPO / "workflows" / "staged_smoke.yaml"


@pytest.fixture
def staged_out(tmp_path, monkeypatch):
    """A staged calibration with stand-in stage runners (no engine): a ledger-free tree."""

    def runner(sub, stage, fixed, stage_dir, options):
        stage_dir.mkdir(parents=True, exist_ok=True)
        verdict = {"validate": "fail", "direct": "assigned", "density": "converged"}.get(
            stage.method, "ambiguous"
        )
        details = {"feasible_extent": {"rolling_friction": [0.2, 0.35]}} if stage.parameters else {}
        if stage.method == "validate":
            details = {
                "checks": {
                    "funnel": {
                        "status": "complete",
                        "targets": {
                            "aor_deg": {
                                "value": 27.5,
                                "target": 22.0,
                                "error": 3.0,
                                "normalised": 1.8,
                                "within": False,
                            }
                        },
                    }
                }
            }
        values = {p: 0.3 for p in stage.parameters}
        return StageResult(
            stage.name, stage.method, verdict, values, fixed, details, str(stage_dir)
        )

    monkeypatch.setattr(stages, "RUNNERS", dict.fromkeys(stages.RUNNERS, runner))
    run_stages(STAGED, out=tmp_path)
    return tmp_path


def test_the_report_is_one_file_naming_every_stage_and_its_verdict(staged_out):
    html_path, md_path, json_path = write_report(staged_out)
    html = html_path.read_text()
    for name in ("density", "wall_restitution", "wall_friction", "bulk_friction", "validation"):
        assert f'id="{name}"' in html
    assert re.search(r'class="verdict ambiguous">ambiguous', html)
    assert re.search(r'class="verdict fail">fail', html)
    assert "0.2 .. 0.35" in html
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
