import pytest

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


def _drawn_figures(monkeypatch):
    """Every figure the plotting functions save, with its file stem, kept open to inspect."""
    from orchestrator.report import calibration_plots

    figures = {}

    def keep(fig, out_dir, stem):
        figures[stem] = fig
        return []

    monkeypatch.setattr(calibration_plots, "save_figure", keep)
    return figures


def _empty_panels(fig) -> list[str]:
    """Titles of the visible axes that draw nothing (no line, patch, collection or image)."""
    return [
        ax.get_title() or "untitled"
        for ax in fig.axes
        if ax.get_visible() and not (ax.lines or ax.collections or ax.patches or ax.images)
    ]


@pytest.mark.parametrize("free", [["sliding_friction", "rolling_friction"], ["rolling_friction"]])
def test_a_factorial_calibration_draws_no_empty_panel(tmp_path, monkeypatch, free):
    """A factorial asks once: its convergence figure has no "surrogate after each round"
    panel (it would be empty), and no figure has a visible axes without content, with
    two free parameters or one."""
    from orchestrator.report.calibration_plots import calibration_figures

    targets = {"aor_deg": Target(value=angle(TRUTH), error=0.7)}
    space = {name: SPACE[name] for name in free}
    cal = Factorial(space, targets, levels=4)
    result = drive(
        cal,
        measures={"aor_deg": lambda p: angle({**TRUTH, **p})},
        fails=lambda p: p.get("sliding_friction", 0.5) > 0.85,
    )
    figures = _drawn_figures(monkeypatch)
    calibration_figures(cal, result, tmp_path, units={})
    assert sorted(figures) == ["calibration", "convergence"]
    convergence = figures["convergence"]
    assert [ax.get_title() for ax in convergence.axes] == ["convergence (dotted: failed runs)"]
    for stem, fig in figures.items():
        assert _empty_panels(fig) == [], stem


def test_a_gsmc_calibration_keeps_its_rounds_panel(tmp_path, monkeypatch):
    from orchestrator.calibrate.gsmc import GSMC
    from orchestrator.report.calibration_plots import plot_convergence

    targets = {"aor_deg": Target(value=angle(TRUTH), error=0.7)}
    cal = GSMC(SPACE, targets, budget=10, batch=2, initial=8)
    drive(cal)
    assert cal.history
    figures = _drawn_figures(monkeypatch)
    plot_convergence(cal, tmp_path)
    titles = [ax.get_title() for ax in figures["convergence"].axes]
    assert "surrogate after each round" in titles
    assert _empty_panels(figures["convergence"]) == []


def test_a_multi_fidelity_calibration_draws_its_rungs_side_by_side(tmp_path, monkeypatch):
    """The cheap deck here reads 0.2 aor + 1 + 2 sliding below the faithful one: the
    difference panel must show the faithful rung above the cheap one over the whole
    slice, and the figure names both rungs, the learned rho and the cost per rung."""
    import numpy as np

    from orchestrator.calibrate.gsmc_mf import MultiFidelityGSMC
    from orchestrator.report.calibration_plots import calibration_figures

    targets = {
        "aor_deg": Target(value=angle(TRUTH), error=0.7),
        "mass_kg": Target(value=mass(TRUTH), error=0.15),
    }
    cal = MultiFidelityGSMC(
        SPACE,
        targets,
        levels=["smoke", "faithful"],
        costs=[1.0, 10.0],
        budget_cost=8,
        batch=2,
        restarts=0,
    )
    rng = np.random.default_rng(0)
    while not cal.done and (asked := cal.ask()):
        for params, level in zip(asked, cal.asked_levels, strict=True):
            a, m = angle(params), mass(params)
            if level == "smoke":
                a, m = 0.8 * a - 1.0 - 2.0 * params["sliding_friction"], m - 0.2
            noisy = {"aor_deg": a + 0.02 * rng.normal(), "mass_kg": m + 0.02 * rng.normal()}
            cal.tell(params, noisy, level=level)
    result = cal.result()
    figures = _drawn_figures(monkeypatch)
    calibration_figures(cal, result, tmp_path, units={"aor_deg": "deg"})
    assert sorted(figures) == ["calibration", "convergence", "fidelity_levels"]
    fig = figures["fidelity_levels"]
    assert _empty_panels(fig) == []
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    rho = result.extra["rho"]["aor_deg"][-1]
    assert f"faithful - smoke; rho = {rho:.2f} [deg]" in titles
    assert "aor_deg: smoke (cheapest rung) [deg]" in titles
    difference = next(ax for ax in fig.axes if ax.get_title().startswith("faithful - smoke"))
    filled = difference.collections[0]
    assert min(filled.levels) > -0.5  # the faithful deck above the cheap one throughout
    bars = next(ax for ax in fig.axes if ax.get_title().startswith("runs and cost per rung"))
    heights = [p.get_height() for p in bars.patches]
    runs = result.extra["runs_per_level"]
    assert heights[:2] == [runs["smoke"], runs["faithful"]]
