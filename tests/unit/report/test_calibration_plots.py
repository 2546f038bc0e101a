from orchestrator.calibrate.factorial import Factorial
from orchestrator.report.calibration_plots import plot_calibration
from orchestrator.workflow.targets import Target
from tests.unit.analytic import SPACE, TRUTH, angle, drive, mass


def test_writes_png_and_svg_for_two_parameters(tmp_path):
    targets = {
        "aor_deg": Target(value=angle(TRUTH), error=0.7),
        "mass_kg": Target(value=mass(TRUTH), error=0.15),
    }
    cal = Factorial(SPACE, targets, levels=5)
    result = drive(cal, fails=lambda p: p["sliding_friction"] > 0.85)
    paths = plot_calibration(cal, result, tmp_path, units={"aor_deg": "deg"})
    assert sorted(p.name for p in paths) == ["calibration.png", "calibration.svg"]
    assert (tmp_path / "calibration.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    svg = (tmp_path / "calibration.svg").read_text()
    assert "aor_deg: target" in svg and "overlay: unique" in svg


def test_three_parameters_give_one_figure_per_pair(tmp_path):
    space = {**SPACE, "restitution": (0.3, 0.8)}
    targets = {"aor_deg": Target(value=angle(TRUTH), error=1.0)}
    cal = Factorial(space, targets, levels=3)
    result = drive(cal)
    names = {p.name for p in plot_calibration(cal, result, tmp_path)}
    assert "calibration_sliding_friction_restitution.png" in names
    assert len(names) == 6
