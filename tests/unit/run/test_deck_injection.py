"""No deck line that no template wrote (issue 15): hostile strings in every string that
reaches a template either stop the render with a ConfigError or leave the deck's
commands as the benign strings render them."""

import dataclasses
import glob

import pytest

import orchestrator.run.deck as deck
from orchestrator.errors import ConfigError
from orchestrator.experiments import REGISTRY
from orchestrator.run.deck import one_line, render_text, step_bound
from orchestrator.run.runspec import build_specs
from orchestrator.workflow.load import load_workflow
from tests.conftest import REPO

KINDS = sorted(REGISTRY)
MATERIAL = {"radius": 0.0025, "density": 2500, "youngs_modulus": 5e6, "poisson_ratio": 0.3}

#: Strings that would start, continue, comment or quote an engine command, or a path.
BREAKING = [
    "a\nshell touch /tmp/demcal-pwned",
    "a\rshell touch /tmp/demcal-pwned",
    "a\u2028shell touch /tmp/demcal-pwned",
    "a\u0085shell touch /tmp/demcal-pwned",
    "a\x0bshell",
    "a\x00b",
    "$(touch /tmp/demcal-pwned)",
    "${x}",
    "a # rest",
    "a &",
    'a" "shell touch /tmp/demcal-pwned',
    "a' 'shell",
]
#: Strings the engine reads as plain words: harmless where a template puts a value.
PLAIN = ["a;shell", "..", "../../etc/passwd", "/etc/passwd", "a|b"]


def default_spec(kind: str):
    workflow = load_workflow(
        {
            "schema_version": 1,
            "name": f"inject-{kind}",
            "material": MATERIAL,
            "experiments": [{"kind": kind}],
        }
    )
    return build_specs(workflow)[0]


def commands(text: str) -> list[str]:
    """The deck's command lines (comments and blank lines left out)."""
    return [line for line in text.splitlines() if line.strip() and not line.startswith("#")]


def first_words(text: str) -> set[str]:
    return {line.split()[0] for line in commands(text)}


@pytest.fixture(scope="module")
def known_commands() -> set[str]:
    """Every command the templates use: first words of every shipped workflow's decks and
    of every experiment at its defaults."""
    found: set[str] = set()
    for path in sorted(glob.glob(str(REPO / "workflows" / "*.yaml"))):
        for spec in build_specs(load_workflow(path)):
            found |= first_words(render_text(spec)[0])
    for kind in KINDS:
        found |= first_words(render_text(default_spec(kind))[0])
    return found


def test_the_known_commands_hold_no_shell_and_no_include(known_commands):
    assert {"fix", "run", "variable", "print"} <= known_commands
    assert not {"shell", "include", "python"} & known_commands


@pytest.mark.parametrize("kind", KINDS)
def test_a_label_never_reaches_the_deck(kind):
    """The experiment's name is in no deck (nor in the run id), so no name, hostile or
    renamed, changes what the engine runs."""
    spec = default_spec(kind)
    plain = render_text(spec)[0]
    for label in (*BREAKING, *PLAIN):
        assert render_text(dataclasses.replace(spec, label=label))[0] == plain


def hostile_everywhere(value, hostile):
    """``value`` with every string inside it (lists, tuples, dicts) replaced."""
    if isinstance(value, str):
        return hostile
    if isinstance(value, list | tuple):
        return type(value)(hostile_everywhere(v, hostile) for v in value)
    if isinstance(value, dict):
        return {k: hostile_everywhere(v, hostile) for k, v in value.items()}
    return value


@pytest.fixture
def every_string_hostile(monkeypatch):
    """Render with every string variable of the template context replaced: what a new
    field that forgets validation could carry into any template."""
    state = {"hostile": None}
    real = deck.environment

    class Template:
        def __init__(self, template):
            self.template = template

        def render(self, **variables):
            return self.template.render(**hostile_everywhere(variables, state["hostile"]))

    class Environment:
        def get_template(self, name):
            return Template(real().get_template(name))

    monkeypatch.setattr(deck, "environment", Environment)
    return state


@pytest.mark.parametrize("kind", KINDS)
def test_hostile_strings_in_every_template_variable(kind, every_string_hostile, known_commands):
    spec = default_spec(kind)
    for hostile in BREAKING:
        every_string_hostile["hostile"] = hostile
        with pytest.raises(ConfigError, match="deck value"):
            render_text(spec)
    for hostile in PLAIN:
        every_string_hostile["hostile"] = hostile
        text = render_text(spec)[0]
        assert first_words(text) <= known_commands, first_words(text) - known_commands


def test_the_finalize_lets_numbers_and_words_through_and_stops_line_breaks():
    assert one_line(0.25) == 0.25 and one_line("epsd2") == "epsd2" and one_line(None) is None
    for hostile in BREAKING:
        with pytest.raises(ConfigError, match="deck value"):
            one_line(hostile)


def test_macros_still_write_their_lines():
    template = deck.environment().from_string(
        "{% macro two(x) %}\nfix a all {{ x }}\nrun 1\n{% endmacro %}{{ two(v) }}"
    )
    assert template.render(v=3) == "fix a all 3\nrun 1\n"
    with pytest.raises(ConfigError, match="line break"):
        template.render(v="3\nshell touch /tmp/demcal-pwned")


def test_step_bound_counts_every_settle_loop_at_its_cap():
    text = (
        "run 10\nvariable fill_i loop 4\nlabel fill_loop\nrun 100\nnext fill_i\n"
        "jump SELF fill_loop\nrun 5\n"
    )
    assert step_bound(text) == 10 + 4 * 100 + 5


def test_an_enormous_workflow_warns_with_its_cost(smoke_workflow):
    (spec,) = build_specs(load_workflow(smoke_workflow))
    assert not any("cost:" in w for w in render_text(spec)[1].warnings)
    big = load_workflow(smoke_workflow, ["experiments.0.geometry.particles=1000000000"])
    (warning,) = [w for w in render_text(build_specs(big)[0])[1].warnings if "cost:" in w]
    assert "1,000,000,000 spheres" in warning and "particle-steps" in warning
    assert "an upper bound" in warning and "engine.timeout_s=300" in warning
    assert "days) of engine time" in warning
