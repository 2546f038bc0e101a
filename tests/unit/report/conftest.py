"""The report tests' staged calibration, made by stand-in stage runners (no engine)."""

import pytest

import orchestrator.stages as stages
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
                                "runs": 3,
                                "seed_std": 1.2,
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
