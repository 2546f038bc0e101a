from orchestrator.cli.commands import main


def test_check_accepts_the_smoke_workflow(smoke_workflow, capsys):
    assert main(["check", str(smoke_workflow)]) == 0
    assert "ok: lifting-cylinder-smoke" in capsys.readouterr().out


def test_check_rejects_reversed_bounds_naming_the_field(smoke_workflow, tmp_path, capsys):
    text = smoke_workflow.read_text().replace("{low: 0.0, high: 0.5}", "{low: 0.6, high: 0.2}")
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    assert main(["check", str(bad)]) != 0
    err = capsys.readouterr().err
    assert err.startswith("error: ")
    assert "parameters.rolling_friction" in err and "low=0.6, high=0.2" in err


def test_check_rejects_an_unknown_key(smoke_workflow, tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text(smoke_workflow.read_text().replace("poisson_ratio:", "poisson:"))
    assert main(["check", str(bad)]) != 0
    assert "material.poisson: unknown key" in capsys.readouterr().err


def test_render_writes_the_deck_and_its_mesh(smoke_workflow, tmp_path):
    assert main(["render", str(smoke_workflow), "--out", str(tmp_path)]) == 0
    run = tmp_path / "lifting_cylinder"
    assert "fix lift all move/mesh mesh cylinder" in (run / "deck.in").read_text()
    assert (run / "cylinder.stl").read_text().startswith("solid cylinder")


def test_debug_shows_the_traceback(smoke_workflow, tmp_path):
    import pytest

    from orchestrator.errors import ConfigError

    with pytest.raises(ConfigError):
        main(["--debug", "check", str(smoke_workflow), "--set", "restitution=2"])
