"""Hostile workflows (issue 15): every one is refused with one ``error:`` line that names
the field or the file and what is allowed, in well under a second, never a traceback."""

import logging
import os
import time

import pytest
import yaml

from orchestrator import api
from orchestrator.cli.commands import main
from orchestrator.errors import ConfigError
from orchestrator.inputs.paths import inside, output_directory
from orchestrator.workflow.load import load_workflow

INJECTION = "a\nshell touch {marker}"


@pytest.fixture
def raw(smoke_workflow) -> dict:
    return yaml.safe_load(smoke_workflow.read_text())


def refused(data, overrides=None) -> ConfigError:
    with pytest.raises(ConfigError) as info:
        load_workflow(data, overrides)
    return info.value


def check(capsys, *argv) -> tuple[int, list[str]]:
    """``demcal check`` in-process: the exit code and the stderr lines that say error."""
    code = main(["check", *map(str, argv)])
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return code, [line for line in err.splitlines() if line.startswith("error:")]


def write(tmp_path, text: str | bytes, name="wf.yaml"):
    path = tmp_path / name
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    return path


# --- 1. names are tokens: no command from a workflow -----------------------------------


HOSTILE_NAMES = [
    "a\nshell touch /tmp/x",
    "a\rshell touch /tmp/x",
    "a\u2028shell touch /tmp/x",
    "$(touch /tmp/x)",
    "a;shell",
    "../up",
    "/tmp/abs",
    ".hidden",
    "a b",
    "",
]


@pytest.mark.parametrize("name", HOSTILE_NAMES)
def test_an_experiment_name_is_a_token(raw, name):
    raw["experiments"][0]["name"] = name
    err = refused(raw)
    assert "experiments[0].name" in str(err)
    assert repr(name) in str(err)
    assert "letters, digits, '_', '.' and '-' only, not starting with '.'" in str(err)


@pytest.mark.parametrize("name", ["../runs", "/etc/demcal", "a\nshell x", "x y"])
def test_the_workflow_name_is_a_token(raw, name):
    raw["name"] = name
    err = refused(raw)
    assert str(err).startswith("<dict>: name: a name is") and repr(name) in str(err)


def test_stage_names_are_tokens(repo):
    data = yaml.safe_load((repo / "workflows" / "staged_smoke.yaml").read_text())
    data["stages"][0]["name"] = "../../etc"
    err = refused(data)
    assert "stages[0].name" in str(err) and "'../../etc'" in str(err)


def test_rung_names_are_one_line_labels_and_knobs_tokens(repo):
    data = yaml.safe_load((repo / "workflows" / "lifting_cylinder_fidelity.yaml").read_text())
    data["fidelity_ladder"]["rungs"][0]["name"] = "p\nshell touch /tmp/x"
    assert "fidelity_ladder.rungs[0].name: a label is one line" in str(refused(data))
    data["fidelity_ladder"]["rungs"][0]["name"] = "particles=500"
    data["fidelity_ladder"]["rungs"][0]["knob"] = "../particles"
    assert "fidelity_ladder.rungs[0].knob: a name is" in str(refused(data))


def test_a_shell_line_through_set_is_refused_and_the_engine_never_sees_it(
    smoke_workflow, tmp_path, capsys
):
    marker = tmp_path / "PWNED"
    name = INJECTION.format(marker=marker)
    code, errors = check(capsys, smoke_workflow, "--set", f'experiments.0.name="{name}"')
    assert code == 2 and len(errors) == 1
    assert "experiments[0].name" in errors[0]
    out = tmp_path / "out"
    code = main(
        ["render", str(smoke_workflow), "--set", f'experiments.0.name="{name}"', "--out", str(out)]
    )
    assert code == 2 and not (tmp_path / "out").exists() and not marker.exists()


# --- 2. paths ----------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["../up", "/tmp/elsewhere"])
def test_render_writes_nothing_outside_out(smoke_workflow, tmp_path, name):
    with pytest.raises(ConfigError, match="experiments"):
        api.render_decks(smoke_workflow, [f"experiments.0.name={name}"], [], tmp_path / "out")
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_a_render_target_outside_out_is_refused(tmp_path):
    out = tmp_path / "out"
    assert inside(out / "lifting_cylinder", out, "experiments") == (out / "lifting_cylinder")
    with pytest.raises(ConfigError, match="outside the output folder"):
        inside(out / ".." / "up", out, "experiments")
    with pytest.raises(ConfigError, match="outside the output folder"):
        inside(out / "/etc", out, "experiments")


@pytest.mark.parametrize(
    ("folder", "refused_at"),
    [
        ("/", "/"),
        ("/etc/demcal", "/etc"),
        ("/usr/local/runs", "/usr"),
        ("/var/lib/demcal", "/var"),
        ("/proc/1/x", "/proc"),
        ("/run/demcal", "/run"),
        ("/lib/x", None),  # /lib, or /usr where /lib links to /usr/lib
        ("/sys/x", "/sys"),
        ("/dev/shm/x", "/dev"),
        ("/boot/x", "/boot"),
    ],
)
def test_output_into_a_system_folder_is_refused_and_says_why(raw, folder, refused_at):
    raw["output"] = folder
    err = str(refused(raw))
    assert err.startswith("<dict>: output.dir: refusing to write into ")
    if refused_at is not None:
        assert f"into {refused_at} (" in err
    assert repr(folder) in err


def test_a_symlink_into_a_system_folder_is_refused_where_it_resolves(raw, tmp_path):
    (tmp_path / "link").symlink_to("/etc")
    raw["output"] = str(tmp_path / "link" / "demcal")
    err = str(refused(raw))
    assert "refusing to write into /etc" in err and "resolves to /etc/demcal" in err


def test_var_tmp_and_own_folders_are_allowed(raw, tmp_path):
    for folder in ["/var/tmp/demcal-test", str(tmp_path / "runs"), "runs/x"]:
        raw["output"] = folder
        assert load_workflow(raw).output.dir == folder


def test_out_is_checked_and_reported_before_anything_is_written(
    smoke_workflow, tmp_path, caplog, capsys
):
    with pytest.raises(ConfigError, match=r"--out: refusing to write into /etc"):
        api.output_folder(smoke_workflow, [], "/etc/demcal")
    with caplog.at_level(logging.INFO, logger="orchestrator.api"):
        resolved = api.output_folder(smoke_workflow, [], tmp_path / "a" / ".." / "out")
    assert resolved == (tmp_path / "out").resolve()
    assert f"output folder: {resolved}" in caplog.text
    assert main(["run", str(smoke_workflow), "--out", "/usr/demcal"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --out: refusing to write into /usr (installed software)")


def test_the_default_output_under_a_system_cwd_is_refused(raw, monkeypatch):
    raw.pop("output")
    monkeypatch.chdir("/etc")
    with pytest.raises(ConfigError, match=r"output.dir: refusing to write into /etc"):
        api.output_folder(raw)


def test_output_directory_resolves_home_and_dots(tmp_path, monkeypatch):
    monkeypatch.setenv("HOME", str(tmp_path))
    assert output_directory(tmp_path / "x" / ".." / "y") == (tmp_path / "y").resolve()
    assert output_directory("~/demcal-x") == (tmp_path / "demcal-x").resolve()


@pytest.mark.parametrize("value", ["./liggghts", "bin/liggghts", " liggghts", "lig\nghts", ""])
def test_the_engine_is_a_bare_name_or_an_absolute_path(raw, value):
    raw["engine"]["executable"] = value
    err = str(refused(raw))
    assert err.startswith("<dict>: engine.executable: an executable is a bare name")
    assert repr(value) in err


def test_an_engine_file_that_is_not_executable_is_reported_as_such(tmp_path, monkeypatch):
    from orchestrator.errors import SimulationError
    from orchestrator.inputs.engine import EngineConfig
    from orchestrator.run.engine import command

    engine = tmp_path / "lmp"
    engine.write_text("#!/bin/sh\n")
    engine.chmod(0o644)
    for given in [str(engine), "lmp"]:
        monkeypatch.setenv("PATH", f"{tmp_path}{os.pathsep}{os.environ['PATH']}")
        with pytest.raises(SimulationError) as info:
            command(tmp_path / "deck.in", EngineConfig(executable=given))
        assert info.value.kind == "missing_engine"
        assert "is not executable" in info.value.reason
        assert "not on PATH" not in info.value.reason
    with pytest.raises(SimulationError, match="does not exist"):
        command(tmp_path / "deck.in", EngineConfig(executable=str(tmp_path / "none")))


# --- 7. clear errors, not tracebacks -----------------------------------------------------

BOMB = "schema_version: 1\nlol0: &l0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n" + "".join(
    f"lol{k}: &l{k} [{', '.join([f'*l{k - 1}'] * 9)}]\n" for k in range(1, 10)
)


def cases(smoke_text: str) -> dict[str, tuple[str | bytes, list[str], str]]:
    """name -> (file content, --set items, what the one error line must say)."""
    return {
        "binary": (b"\x00\x01\x02ELF\xff", [], "a binary file"),
        "latin-1": ("name: caf\xe9\n".encode("latin-1"), [], "not UTF-8 text (byte 0xe9"),
        "radius inf": (smoke_text, ["material.radius=.inf"], "material.radius: numbers must be"),
        "friction inf": (smoke_text, ["sliding_friction=.inf"], "contact.sliding_friction:"),
        "jinja in --set": (smoke_text, ["restitution={{7*7}}"], "--set restitution: not valid"),
        "unclosed list": (smoke_text, ["restitution=[1"], "--set restitution: not valid YAML"),
        "python tag": (
            smoke_text,
            ["restitution=!!python/object/apply:os.system [ls]"],
            "YAML tags are not allowed",
        ),
        "set into a scalar": (smoke_text, ["name.x=1"], "--set name.x: name is a value"),
        "set under a number": (
            smoke_text,
            ["material.radius.x=1"],
            "material.radius is a value (0.0025)",
        ),
        "alias bomb": (BOMB, [], "aliases expand the document"),
        "self alias": ("a: &a [*a]\n", [], "a[0]: an alias refers to its own block"),
        "deep nesting": ("[" * 5000 + "]" * 5000, [], "not valid YAML"),
        "duplicate contact": (
            smoke_text + "contact:\n  sliding_friction: 0.2\n",
            [],
            "contact: duplicate key on line",
        ),
        "error inf": (
            smoke_text,
            ["experiments.0.targets.aor_deg.error=.inf"],
            "experiments[0].targets.aor_deg.error: numbers must be finite, got inf",
        ),
        "value nan": (
            smoke_text,
            ["experiments.0.targets.aor_deg.value=.nan"],
            "experiments[0].targets.aor_deg.value: numbers must be finite, got nan",
        ),
        "output into /etc": (smoke_text, ["output.dir=/etc/x"], "output.dir: refusing"),
    }


@pytest.mark.parametrize(
    "case",
    [
        "binary",
        "latin-1",
        "radius inf",
        "friction inf",
        "jinja in --set",
        "unclosed list",
        "python tag",
        "set into a scalar",
        "set under a number",
        "alias bomb",
        "self alias",
        "deep nesting",
        "duplicate contact",
        "error inf",
        "value nan",
        "output into /etc",
    ],
)
def test_check_refuses_with_one_error_line_quickly(case, smoke_workflow, tmp_path, capsys):
    text, overrides, said = cases(smoke_workflow.read_text())[case]
    path = write(tmp_path, text)
    argv = [path] + [arg for item in overrides for arg in ("--set", item)]
    start = time.perf_counter()
    code, errors = check(capsys, *argv)
    took = time.perf_counter() - start
    assert code == 2
    assert len(errors) == 1, errors
    assert said in errors[0]
    assert took < 1.0


def test_duplicate_keys_name_the_key_and_both_lines(tmp_path):
    path = write(tmp_path, "schema_version: 1\nmaterial:\n  density: 1\n  density: 2\n")
    with pytest.raises(ConfigError) as info:
        load_workflow(path)
    assert "material.density: duplicate key on line 4 (first on line 3)" in str(info.value)
    assert info.value.field == "material.density"


def test_anchors_and_merge_keys_still_share_blocks(smoke_workflow, tmp_path):
    text = smoke_workflow.read_text()
    given = "  - kind: lifting_cylinder\n    geometry: {particles: 500, fill_aspect: 0.6, "
    assert given in text
    text = text.replace(
        given,
        "  - kind: lifting_cylinder\n    name: a\n    geometry: &g {"
        "particles: 500, fill_aspect: 0.6, ",
    )
    text = text.replace(
        "output: runs/lifting-cylinder-smoke\n",
        "  - kind: lifting_cylinder\n    name: b\n    geometry:\n      <<: *g\n"
        "      particles: 600\noutput: runs/lifting-cylinder-smoke\n",
    )
    a, b = load_workflow(write(tmp_path, text)).experiments
    assert a.geometry == {"particles": 500, "fill_aspect": 0.6, "lift_speed": 0.025}
    assert b.geometry == {"particles": 600, "fill_aspect": 0.6, "lift_speed": 0.025}


def test_set_output_dir_applies_over_the_plain_string_form(smoke_workflow, tmp_path):
    workflow = load_workflow(smoke_workflow, [f"output.dir={tmp_path / 'elsewhere'}"])
    assert workflow.output_dir == tmp_path / "elsewhere"


# --- 8. silently wrong, now refused ------------------------------------------------------


@pytest.mark.parametrize(
    ("path", "value", "field"),
    [
        ("experiments.0.targets.aor_deg.error", ".inf", "experiments[0].targets.aor_deg.error"),
        ("experiments.0.targets.aor_deg.value", ".nan", "experiments[0].targets.aor_deg.value"),
        ("experiments.0.geometry.lift_speed", ".nan", "experiments[0].geometry.lift_speed"),
        ("experiments.0.fidelity.settle_velocity", ".inf", "experiments[0].fidelity"),
        ("engine.timeout_s", ".inf", "engine.timeout_s"),
        ("parameters.rolling_friction.high", ".inf", "parameters.rolling_friction.high"),
        ("material.density", "-.inf", "material.density"),
        ("executor.cluster_kwargs", "{memory: .nan}", "executor.cluster_kwargs.memory"),
    ],
)
def test_non_finite_numbers_are_refused_everywhere(smoke_workflow, path, value, field):
    err = refused(smoke_workflow, [f"{path}={value}"])
    assert str(err).startswith(f"{smoke_workflow}: {field}")
    assert "finite" in str(err)


def test_non_finite_numbers_are_refused_in_the_python_api_too():
    from orchestrator.inputs.contact import Contact
    from orchestrator.inputs.material import Material

    with pytest.raises(ValueError, match="finite"):
        Contact(sliding_friction=float("inf"))
    with pytest.raises(ValueError, match="finite"):
        Material(radius=float("nan"), density=2500, youngs_modulus=5e6, poisson_ratio=0.3)


def test_non_finite_values_in_ladder_overrides_and_design_levels_are_refused(repo):
    data = yaml.safe_load((repo / "workflows" / "lifting_cylinder_fidelity.yaml").read_text())
    data["fidelity_ladder"]["rungs"][0]["overrides"] = {"experiment.geometry.lift_speed": 1e400}
    err = refused(data)
    assert "fidelity_ladder.rungs[0].overrides.experiment.geometry.lift_speed" in str(err)
    data = yaml.safe_load((repo / "workflows" / "lifting_cylinder_sweep.yaml").read_text())
    data["design"] = {"kind": "full_factorial", "levels": {"rolling_friction": [0.1, float("nan")]}}
    assert "design.levels.rolling_friction[1]: numbers must be finite" in str(refused(data))


# --- 9. a failed run says so on stderr; an enormous one warns ----------------------------


def test_a_failed_run_prints_an_error_line_on_stderr(smoke_workflow, tmp_path, capsys):
    engine = tmp_path / "lmp"
    engine.write_text("#!/bin/sh\n")
    engine.chmod(0o644)
    out = tmp_path / "out"
    code = main(
        ["run", str(smoke_workflow), "--set", f"engine.executable={engine}", "--out", str(out)]
    )
    captured = capsys.readouterr()
    assert code == 1
    assert "lifting_cylinder: FAILED (missing_engine)" in captured.out
    errors = [line for line in captured.err.splitlines() if line.startswith("error:")]
    assert errors == [
        f"error: lifting_cylinder failed (missing_engine): the LIGGGHTS executable "
        f"'{engine}' is not executable (chmod +x it, or name the engine's binary)"
    ]
    assert f"output: {out.resolve()}" in captured.err.splitlines()


def test_check_warns_about_an_enormous_workflow(smoke_workflow, capsys):
    code = main(
        ["check", str(smoke_workflow), "--set", "experiments.0.geometry.particles=1000000000"]
    )
    err = capsys.readouterr().err
    assert code == 0
    (cost,) = [line for line in err.splitlines() if "cost:" in line]
    assert cost.startswith("warning: lifting_cylinder: cost: up to 1,000,000,000 spheres x ")
    assert "particle-steps" in cost and "an upper bound" in cost
