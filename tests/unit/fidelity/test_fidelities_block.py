"""``demcal fidelity --fidelities OUT.yaml``: the ladder at the low and high friction sets,
and the multi-fidelity block it writes (issue 17, "Fidelity ladder link").

A stand-in task (as the other ladder tests use) answers with an angle whose response to
friction depends on the rung in a known way; the fake engine (tests/fake_engine.py)
runs the real run path and answers the same whatever the parameters."""

import contextlib
import io
import json
from pathlib import Path

import pytest
import yaml

from orchestrator.cli.commands import main
from orchestrator.errors import ConfigError
from orchestrator.layout import LOG_NAME
from orchestrator.sweep import launcher as sweep_module
from orchestrator.workflow.load import load_workflow
from tests.unit.fidelity.test_fidelity import PARTICLE_AND_TIMESTEP_RUNGS, CostTask, data

#: Friction sum sliding + rolling at the corners of the test workflow's box
#: (sliding 0.3-0.6, rolling 0.1-0.4).
LOW_X, HIGH_X = 0.4, 1.0


def slope(particles: int, timestep_fraction: float) -> float:
    """deg per unit friction: 200 particles barely answer (rho 0.2 against 800); the 0.3
    time step answers at 0.9 of the 0.1 one; 400 particles at 0.2 is close to both."""
    by_particles = {200: 3.0, 400: 14.5, 800: 15.0}[particles]
    return by_particles * (0.9 if timestep_fraction > 0.25 else 1.0)


class FrictionTask(CostTask):
    """Angle 20 + slope x (sliding + rolling friction) + seed noise; the run's engine log
    gives particles x 1000 x (0.2 / time step) particle-steps."""

    def __call__(self, spec, run_dir, keep_dumps, stop):
        outcome = super().__call__(spec, run_dir, keep_dumps, stop)
        particles, fraction = spec.geometry.particles, spec.fidelity.timestep_fraction
        friction = spec.contact.sliding_friction + spec.contact.rolling_friction
        noise = self.noise * (spec.seed - 2)
        outcome.result.measures["aor_deg"] = 20.0 + slope(particles, fraction) * friction + noise
        steps = round(1000 * 0.2 / fraction)
        (Path(run_dir) / LOG_NAME).write_text(
            f"Loop time of 0.1 on 1 procs for {steps} steps with {particles} atoms\n"
        )
        return outcome


RUNGS = PARTICLE_AND_TIMESTEP_RUNGS


def fidelity_command(*args) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["fidelity", *map(str, args)])
    return code, out.getvalue(), err.getvalue()


def test_the_block_names_the_cheapest_rung_that_follows_and_loads(monkeypatch, tmp_path):
    task = FrictionTask()
    monkeypatch.setattr(sweep_module, "run_task", task)
    source = tmp_path / "wf.yaml"
    source.write_text(yaml.safe_dump(data(**RUNGS)))
    written, out = tmp_path / "mf.yaml", tmp_path / "out"
    args = (source, "--seeds", 3, "--out", out, "--fidelities", written)
    code, text, err = fidelity_command(*args)
    assert code == 0, err
    workflow = load_workflow(written)
    calibration = workflow.calibration
    assert calibration.method == "gsmc"
    # p200 is the cheapest rung (200k particle-steps) but does not follow; dt0.3 (267k)
    # does, and the faithful deck is the workflow as given (400 particles at 0.2)
    assert [(f.name, f.overrides) for f in calibration.fidelities] == [
        ("dt0.3", {"experiment.fidelity.timestep_fraction": 0.3}),
        ("dt0.2", {"experiment.fidelity.timestep_fraction": 0.2}),
    ]
    assert workflow.experiments[0].geometry["particles"] == 400  # the deck is unchanged
    assert "cheap dt0.3" in text and str(written) in err
    report = out / "fidelity" / "lifting_cylinder"
    table = (report / "fidelity.md").read_text()
    # p200: Δ 3 x 0.6 = 1.8 against the reference's 15 x 0.6 = 9
    assert "| aor_deg | +1.8 ± 0.082 | +9 ± 0.082 | 0.2 | no (rho out of range) |" in table
    # dt0.3 against dt0.1 (400 particles): 0.9 x 14.5 x 0.6 = 7.83 against 8.7
    assert "| aor_deg | +7.83 ± 0.082 | +8.7 ± 0.082 | 0.9 | yes |" in table
    assert "faithful dt0.2 (the deck as given)" in table
    summary = json.loads((report / "fidelity.json").read_text())
    assert summary["fidelities"]["cheap_rung"] == "dt0.3"
    assert set(summary["sets"]) == {"low", "high"}
    # 5 distinct decks (p400 is dt0.2) x 2 sets x 3 seeds; a rerun runs nothing
    assert len(task.calls) == 5 * 2 * 3
    assert fidelity_command(*args)[0] == 0
    assert len(task.calls) == 5 * 2 * 3


def test_the_deck_as_given_rejected_by_the_ladder_gives_way_to_the_reference(monkeypatch, tmp_path):
    class Offset(FrictionTask):
        def __call__(self, spec, run_dir, keep_dumps, stop):
            outcome = super().__call__(spec, run_dir, keep_dumps, stop)
            if spec.fidelity.timestep_fraction == 0.2:  # the deck as given: 2 deg off
                outcome.result.measures["aor_deg"] += 2.0
            return outcome

    monkeypatch.setattr(sweep_module, "run_task", Offset())
    source = tmp_path / "wf.yaml"
    source.write_text(yaml.safe_dump(data(**RUNGS)))
    from orchestrator import api

    report = api.fidelity(source, seeds=3, out=tmp_path / "out", fidelities_to=tmp_path / "mf.yaml")
    levels = load_workflow(tmp_path / "mf.yaml").calibration.fidelities
    assert [f.name for f in levels] == ["dt0.3", "dt0.1"]
    assert report.fidelities.faithful_is_reference
    assert any("timestep: the deck as given was rejected" in n for n in report.fidelities.notes)


def test_no_block_is_written_when_nothing_follows_and_the_message_says_why(tmp_path):
    """The fake engine answers the same heap at every set: the reference's change is
    zero, so no rung can be said to follow it."""
    from tests.fake_engine import fake_engine

    engine = fake_engine(tmp_path / "engine")
    wf = data(
        rungs=[
            {
                "name": f"p{n}",
                "knob": "particles",
                "overrides": {"experiment.geometry.particles": n},
            }
            for n in (100, 150)
        ]
    )
    wf["engine"] = {"executable": str(engine), "timeout_s": 20}
    wf["experiments"][0]["targets"] = {"aor_deg": {"value": 30.0, "error": 60.0}}
    source = tmp_path / "wf.yaml"
    source.write_text(yaml.safe_dump(wf))
    written = tmp_path / "mf.yaml"
    code, _, err = fidelity_command(
        source, "--seeds", 2, "--out", tmp_path / "out", "--fidelities", written
    )
    assert code == 1
    assert not written.exists()
    assert "no rung is both cheaper and following" in err
    assert "p100: aor_deg: reference unresolved (Δ +0 ± 0 against the reference's +0 ± 0" in err


def test_sets_and_targets_a_block_needs_are_refused_before_anything_runs(monkeypatch, tmp_path):
    task = FrictionTask()
    monkeypatch.setattr(sweep_module, "run_task", task)
    from orchestrator.fidelity.run import run_ladder

    with pytest.raises(ConfigError, match="lacks low and high") as err:
        run_ladder(data(**RUNGS), out=tmp_path, sets=["given"], fidelities=True)
    assert err.value.field == "--sets"
    untargeted = data(**RUNGS)
    untargeted["experiments"][0].pop("targets")
    with pytest.raises(ConfigError, match="targets: none") as err:
        run_ladder(untargeted, out=tmp_path, fidelities=True)
    assert err.value.field == "experiments.lifting_cylinder.targets"
    with pytest.raises(ConfigError, match="--sets: middle is not a set"):
        run_ladder(data(**RUNGS), out=tmp_path, sets=["low", "middle"])
    assert task.calls == []


def test_with_several_experiments_the_block_changes_only_the_laddered_one(monkeypatch, tmp_path):
    monkeypatch.setattr(sweep_module, "run_task", FrictionTask())
    wf = data(**RUNGS)
    wf["experiments"].insert(0, {"kind": "bulk_density", "name": "density"})
    wf["fidelity_ladder"]["experiment"] = "lifting_cylinder"
    source = tmp_path / "wf.yaml"
    source.write_text(yaml.safe_dump(wf))
    from orchestrator import api

    api.fidelity(
        source,
        "lifting_cylinder",
        seeds=3,
        out=tmp_path / "out",
        fidelities_to=tmp_path / "mf.yaml",
    )
    levels = load_workflow(tmp_path / "mf.yaml").calibration.fidelities
    assert [f.overrides for f in levels] == [
        {"experiments.1.fidelity.timestep_fraction": 0.3},
        {"experiments.1.fidelity.timestep_fraction": 0.2},
    ]


def test_an_empty_sets_option_is_refused_not_taken_for_one_set(monkeypatch, tmp_path):
    task = FrictionTask()
    monkeypatch.setattr(sweep_module, "run_task", task)
    source = tmp_path / "wf.yaml"
    source.write_text(yaml.safe_dump(data(**RUNGS)))
    code, _, err = fidelity_command(source, "--out", tmp_path / "out", "--sets", "")
    assert code == 2
    assert "error: --sets: (none) is not a set; allowed: low, high, given" in err
    assert task.calls == []
