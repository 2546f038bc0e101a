"""What the commands print, on constructed results: the text users and scripts read."""

import json
from pathlib import Path

import numpy as np

from orchestrator.calibrate.analysis import Analysis
from orchestrator.calibrate.base import Calibrator, Result
from orchestrator.calibrate.loop import Calibration
from orchestrator.calibrate.region import Region
from orchestrator.calibrate.space import Space
from orchestrator.cli import formatting
from orchestrator.run.pipeline import RunResult
from orchestrator.stages import StagedCalibration, StageResult
from orchestrator.workflow.targets import Target


def run_result(**changes) -> RunResult:
    fields = {
        "run_id": "a" * 64,
        "experiment": "lifting_cylinder",
        "label": "cyl",
        "parameters": {"rolling_friction": 0.2},
        "seed": 1,
        "status": "complete",
        "measures": {"aor_deg": 31.23456, "heap_formed": True},
        "wall_time_s": 12.34,
        "run_dir": "/out/runs/aaaa",
    }
    return RunResult(**(fields | changes))


def comparison(value, target, error):
    normalised = (value - target) / error
    return {
        "target": target,
        "error": error,
        "normalised": normalised,
        "within": abs(normalised) <= 1,
    }


def test_a_failed_run_shows_its_kind_and_reason():
    failed = run_result(status="failed", failure_kind="unstable", failure_reason="atoms lost")
    assert formatting.runs([failed], "table") == "cyl: FAILED (unstable) atoms lost\n"


def test_a_complete_run_lists_its_measures_with_their_units():
    lines = formatting.runs([run_result()], "table").splitlines()
    assert lines[0] == "cyl: complete in 12.3 s (/out/runs/aaaa)"
    assert lines[1].split() == ["aor_deg", "31.23", "deg"]
    assert lines[2].split() == ["heap_formed", "True"]  # a bool has no unit shown


def test_a_complete_run_without_a_recorded_wall_time_still_prints():
    lines = formatting.runs([run_result(wall_time_s=None)], "table").splitlines()
    assert lines[0] == "cyl: complete (/out/runs/aaaa)"


def test_a_measure_with_a_target_says_inside_or_outside_and_by_how_many_errors():
    inside = run_result(targets={"aor_deg": comparison(31.23456, 31.0, 0.5)})
    outside = run_result(targets={"aor_deg": comparison(31.23456, 33.0, 0.5)})
    assert (
        formatting.runs([inside], "table")
        .splitlines()[1]
        .endswith("target 31 +- 0.5: inside (+0.5 errors)")
    )
    assert (
        formatting.runs([outside], "table")
        .splitlines()[1]
        .endswith("target 33 +- 0.5: outside (-3.5 errors)")
    )


def test_runs_as_json_are_the_summaries_with_failures_explained():
    failed = run_result(status="failed", failure_kind="timeout", failure_reason="slow", measures={})
    data = json.loads(formatting.runs([run_result(), failed], "json"))
    assert [d["status"] for d in data] == ["complete", "failed"]
    assert "failure_kind" not in data[0]
    assert (data[1]["failure_kind"], data[1]["failure_reason"]) == ("timeout", "slow")


def sweep_data(**changes):
    data = {
        "out_dir": "/out",
        "counts": {"pending": 0, "complete": 3, "failed": 1, "interrupted": 0},
        "failures": [
            {
                "id": "0123456789abcdef" * 4,
                "label": "cyl",
                "parameters": {"rolling_friction": 0.123456, "sliding_friction": 0.5},
                "seed": 2,
                "failure_kind": "engine_error",
                "failure_reason": "ERROR: Unknown command",
            }
        ],
    }
    return data | changes


def test_status_counts_only_the_statuses_present_and_names_each_failure():
    assert formatting.sweep_status(sweep_data(), "table") == (
        "/out: 3 complete, 1 failed\n"
        "  failed 0123456789ab cyl [rolling_friction=0.1235, sliding_friction=0.5] seed=2: "
        "engine_error: ERROR: Unknown command\n"
    )


def test_a_sweep_says_how_many_it_ran_and_how_many_were_cached():
    text = formatting.sweep_status(sweep_data(ran=1, cached=3, failures=[]), "table")
    assert text == "/out: 3 complete, 1 failed (1 run now, 3 cached)\n"


def test_an_empty_ledger_says_no_runs():
    empty = sweep_data(counts={"complete": 0, "failed": 0}, failures=[])
    assert formatting.sweep_status(empty, "table") == "/out: no runs\n"
    assert json.loads(formatting.sweep_status(empty, "json")) == empty


def test_results_text_ends_in_one_newline_and_a_written_file_is_named():
    assert formatting.exported("a,b\n1,2\n") == "a,b\n1,2\n"
    assert formatting.exported("(no runs)") == "(no runs)\n"
    assert formatting.exported(Path("/out/r.parquet")) == "/out/r.parquet\n"


def test_a_photo_without_a_heap_height_shows_a_dash():
    measures = {"aor_deg": 33.333333, "heap_height_m": None}
    assert formatting.photo_measures(measures, "table").splitlines() == [
        f"{'aor_deg':<16} 33.33",
        f"{'heap_height_m':<16} -",
    ]
    assert json.loads(formatting.photo_measures(measures, "json")) == measures


def test_paths_are_one_a_line_and_none_print_nothing():
    assert formatting.paths([Path("/a/deck.in"), Path("/b/deck.in")]) == "/a/deck.in\n/b/deck.in\n"
    assert formatting.paths([]) == ""


def test_json_turns_numpy_numbers_into_floats():
    assert json.loads(formatting.to_json({"x": np.float32(0.5)})) == {"x": 0.5}


def calibration(tmp_path) -> Calibration:
    targets = {
        "aor_deg": Target(value=31.0, error=0.5),
        "heap_height_m": Target(value=0.05, error=0.01),
    }
    analysis = Analysis(
        verdict="unique",
        best={"rolling_friction": 0.2512, "sliding_friction": 0.5},
        predicted={"aor_deg": 31.2, "heap_height_m": 0.07},
        cumulative_error=1.2,
        feasible_fraction=0.1,
        extents={"rolling_friction": (0.22, 0.28)},
        advice="measure another angle",
        probability=0.934,
    )
    result = Result("gsmc", analysis, runs=16, failed=2, stop_reason="budget spent")
    calibrator = Calibrator(
        {"rolling_friction": (0.0, 0.5), "sliding_friction": (0.1, 0.9)}, targets
    )
    return Calibration(result, calibrator, tmp_path, files=[], wall_time_s=3.0)


def test_a_calibration_shows_its_verdict_extents_and_each_prediction_against_its_target(tmp_path):
    assert formatting.calibration(calibration(tmp_path), "table").splitlines() == [
        "verdict: unique  (16 runs, 2 failed; budget spent)",
        "parameters:",
        f"  {'rolling_friction':<22} 0.2512   feasible 0.22 .. 0.28",
        f"  {'sliding_friction':<22} 0.5",
        "predicted:",
        f"  {'aor_deg':<22} 31.2   target 31 +- 0.5: inside",
        f"  {'heap_height_m':<22} 0.07   target 0.05 +- 0.01: outside",
        "probability that the answer's noise-free measures are in every band: 0.93",
        "advice: measure another angle",
        f"report: {tmp_path / 'calibration'}",
    ]


def test_a_calibration_shows_what_its_runs_cannot_exclude_beside_a_narrower_region(tmp_path):
    shown = calibration(tmp_path)
    space = Space.of({"rolling_friction": (0.0, 0.5), "sliding_friction": (0.1, 0.9)})
    wide = {"rolling_friction": (0.1, 0.4), "sliding_friction": (0.2, 0.8)}
    shown.result.analysis.not_excluded = Region(space, 0.5, wide, 0.4, 0.9)
    lines = formatting.calibration(shown, "table").splitlines()
    assert lines[2] == (
        f"  {'rolling_friction':<22} 0.2512   feasible 0.22 .. 0.28   not excluded 0.1 .. 0.4"
    )
    assert lines[3] == f"  {'sliding_friction':<22} 0.5   not excluded 0.2 .. 0.8"
    same = calibration(tmp_path)
    narrow = {"rolling_friction": (0.22, 0.28)}
    same.result.analysis.not_excluded = Region(space, 0.5, narrow, 0.1, 0.9)
    assert "not excluded" not in formatting.calibration(same, "table")


def test_a_calibration_as_json_carries_the_result_and_where_it_was_written(tmp_path):
    data = json.loads(formatting.calibration(calibration(tmp_path), "json"))
    assert (data["verdict"], data["runs"], data["failed_runs"]) == ("unique", 16, 2)
    assert data["out_dir"] == str(tmp_path)


def test_staged_calibration_lists_each_stage_then_the_final_values_and_why_it_stopped():
    staged = StagedCalibration(
        out_dir=Path("/out"),
        stages=[
            StageResult("density", "density", "converged", {"density": 2612.3}, {}),
            StageResult("check", "validate", "no_overlap", {}, {"density": 2612.3}),
        ],
        final={"density": 2612.3},
        stopped_at="check",
        message="check: no_overlap",
    )
    assert formatting.staged(staged, "table").splitlines() == [
        f"stage {'density':<14} {'density':<9} {'converged':<13} density=2612",
        f"stage {'check':<14} {'validate':<9} {'no_overlap':<13} -",
        "final: density=2612",
        "stopped: check: no_overlap",
        "report: demcal report /out",
    ]
