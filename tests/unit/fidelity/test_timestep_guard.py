"""Time steps above the guard are refused before a deck exists (issue 8, stability).

What LIGGGHTS does past the guard is measured in bench/timestep.py (bench/README.md)."""

import pytest

from orchestrator.errors import ConfigError
from orchestrator.fidelity.run import run_ladder
from orchestrator.inputs.derived import rayleigh_time
from orchestrator.layout import DECK_NAME
from orchestrator.run.deck import render
from orchestrator.run.runspec import build_specs
from orchestrator.sweep import launcher as sweep_module
from orchestrator.workflow.load import load_workflow
from tests.unit.fidelity.test_fidelity import CostTask, data

FRACTIONS = [(0.1, False), (0.2, False), (0.35, False), (0.5, True), (1.0, True), (2.0, True)]


def spec_at(fraction: float, guard: float | None = None):
    overrides = [f"experiments.0.fidelity.timestep_fraction={fraction}"]
    if guard is not None:
        overrides.append(f"experiments.0.fidelity.max_timestep_fraction={guard}")
    (spec,) = build_specs(load_workflow(data(), overrides))
    return spec


@pytest.mark.parametrize(("fraction", "refused"), FRACTIONS)
def test_fractions_of_the_rayleigh_time_above_035_are_refused(fraction, refused, tmp_path):
    spec = spec_at(fraction)
    if refused:
        with pytest.raises(ConfigError, match=r"exceeds the safe maximum 0\.35") as err:
            render(spec, tmp_path)
        assert err.value.field == "fidelity.timestep_fraction"
        assert not (tmp_path / DECK_NAME).exists()
        return
    rendered = render(spec, tmp_path)
    m = spec.material
    t_r = rayleigh_time(m.min_radius, m.density, m.youngs_modulus, m.poisson_ratio)
    assert rendered.timestep == pytest.approx(fraction * t_r)
    deck = (tmp_path / DECK_NAME).read_text()
    assert "check/timestep/gran" in deck and "0.35 0.35 error yes" in deck


def test_raising_the_guard_lets_the_deck_through_with_the_engine_check_raised_too(tmp_path):
    rendered = render(spec_at(2.0, guard=2.5), tmp_path)
    assert "2.5 2.5 error yes" in rendered.deck.read_text()


def test_a_refused_rung_is_a_failed_rung_that_is_never_recommended(monkeypatch, tmp_path):
    task = CostTask()
    monkeypatch.setattr(sweep_module, "run_task", task)
    ladder = {
        "rungs": [
            {
                "name": f"dt={f}",
                "knob": "timestep_fraction",
                "reference": f == 0.1,
                "overrides": {"experiment.fidelity.timestep_fraction": f},
            }
            for f in (0.1, 0.2, 0.5)
        ]
    }
    report = run_ladder(data(**ladder), out=tmp_path / "out", seeds=2, write=False)
    table = report.table.set_index("rung")
    assert table.loc["dt=0.5", "complete"] == 0
    assert table.loc["dt=0.5", "failures"] == "config_error x2"
    assert len(task.calls) == 4  # the refused rung never reached a worker
    assert report.knobs["timestep_fraction"]["recommended"] == "dt=0.2"
