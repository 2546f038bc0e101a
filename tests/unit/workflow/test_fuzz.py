"""A standing fuzz suite (issue 15): mutations of the shipped workflows.

``demcal check`` either accepts a mutated workflow or exits 2 with exactly one
``error:`` line that names a field (never a traceback); and no accepted workflow renders
a deck line whose first word is not a command the templates use.
"""

from __future__ import annotations

import contextlib
import copy
import io
import math
import os
import re
import tempfile
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from orchestrator.cli.commands import main
from orchestrator.run.deck import render_text
from orchestrator.run.runspec import build_specs
from orchestrator.workflow.load import load_workflow
from tests.conftest import REPO

WORKFLOWS = sorted((REPO / "workflows").glob("*.yaml"))
TEXTS = {p.name: p.read_text() for p in WORKFLOWS}
DATA = {name: yaml.safe_load(text) for name, text in TEXTS.items()}


def fuzz(max_examples: int) -> settings:
    """Deterministic, no deadline (a check renders decks), sized for ~60 s on one core."""
    return settings(
        deadline=None,
        derandomize=True,
        database=None,
        max_examples=max_examples,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )


HOSTILE_STRINGS = [
    "a\nshell touch /tmp/demcal-fuzz",
    "a\rshell touch /tmp/demcal-fuzz",
    "a\u2028shell touch /tmp/demcal-fuzz",
    "$(touch /tmp/demcal-fuzz)",
    "${x}",
    "a; shell ls",
    "a # b",
    "a &",
    '"quoted" shell',
    "..",
    "../../etc",
    "/etc/passwd",
    "/",
    "",
    " ",
    "é",
    "x" * 300,
    "{{ 7*7 }}",
    "liggghts",
    "sphere",
]
HUGE = [1e308, -1e308, 1e-308, 5e-324, 1e30, -1e30, 10**30, -(10**18), 2**63, 0, -1]

values = st.one_of(
    st.integers(min_value=-(10**12), max_value=10**12),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([math.inf, -math.inf, math.nan]),
    st.sampled_from(HUGE),
    st.booleans(),
    st.none(),
    st.sampled_from(HOSTILE_STRINGS),
    st.text(max_size=12),
    st.lists(st.integers(min_value=-5, max_value=5), max_size=3),
    st.dictionaries(st.sampled_from(["a", "kind", "value", "zz"]), st.integers(), max_size=2),
)


def paths_of(data: Any, prefix: tuple = ()) -> list[tuple]:
    """Every path (tuple of keys and indices) into ``data``, the root's children first."""
    found = []
    if isinstance(data, dict):
        items = list(data.items())
    elif isinstance(data, list):
        items = list(enumerate(data))
    else:
        return found
    for key, value in items:
        found.append((*prefix, key))
        found += paths_of(value, (*prefix, key))
    return found


PATHS = {name: paths_of(data) for name, data in DATA.items()}


def parent_of(data: Any, path: tuple) -> Any:
    node = data
    for key in path[:-1]:
        node = node[key]
    return node


@st.composite
def mutated_data(draw) -> tuple[str, dict]:
    """A shipped workflow with one to three values replaced, deleted or keys added."""
    name = draw(st.sampled_from(sorted(DATA)))
    data = copy.deepcopy(DATA[name])
    for _ in range(draw(st.integers(min_value=1, max_value=3))):
        paths = paths_of(data)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = parent_of(data, path)
        action = draw(st.sampled_from(["replace", "replace", "replace", "delete", "unknown"]))
        if action == "replace":
            parent[path[-1]] = draw(values)
        elif action == "delete":
            del parent[path[-1]]
        elif isinstance(parent, dict):
            key = draw(st.sampled_from(["zz_unknown", "a\nshell x", "name ", "Kind", "1"]))
            parent[key] = draw(values)
        else:
            parent.append(draw(values))
    return name, data


KEY_LINE = re.compile(r"^(\s*)([A-Za-z_]\w*):")


def _still_yaml(text: str) -> bool:
    try:
        yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    except yaml.YAMLError:
        return False
    return True


def _duplicable(text: str) -> list[int]:
    """The key lines of ``text`` that, given twice, leave valid YAML with a duplicate key
    (not a line inside a flow collection continued over lines)."""
    lines = text.splitlines(keepends=True)
    return [
        k
        for k, line in enumerate(lines)
        if KEY_LINE.match(line) and _still_yaml("".join([*lines[: k + 1], line, *lines[k + 1 :]]))
    ]


DUPLICABLE = {name: _duplicable(text) for name, text in TEXTS.items()}


@st.composite
def duplicated_key_text(draw) -> tuple[str, str]:
    """A shipped workflow's text with one block-style key line given twice."""
    name = draw(st.sampled_from(sorted(TEXTS)))
    lines = TEXTS[name].splitlines(keepends=True)
    k = draw(st.sampled_from(DUPLICABLE[name]))
    return name, "".join([*lines[: k + 1], lines[k], *lines[k + 1 :]])


def check(text: str) -> tuple[int, str, list[str]]:
    """``demcal check`` in-process on ``text``: exit code, stderr, the ``error:`` lines."""
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "fuzzed.yaml"
        path.write_text(text)
        err = io.StringIO()
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            code = main(["check", str(path)])
    errors = [line for line in err.getvalue().splitlines() if line.startswith("error:")]
    return code, err.getvalue(), errors


#: An error names a field: a dotted path (``experiments[0].name``, ``contact``), or the
#: ``--set`` or document it is about, after the file name.
NAMED_FIELD = re.compile(
    r"^error: (?:\S+fuzzed\.yaml: )?"
    r"(?:invalid workflow:$|(?:[\w.\[\]-]|'[^']*'|\"[^\"]*\")+[ :])"
)


def first_words(text: str) -> set[str]:
    return {
        line.split()[0]
        for line in text.splitlines()
        if line.strip() and not line.lstrip().startswith("#")
    }


KNOWN_COMMANDS: set[str] = set()


@pytest.fixture(scope="module", autouse=True)
def known_commands():
    """The first words of every deck of every shipped workflow."""
    if not KNOWN_COMMANDS:
        for path in WORKFLOWS:
            for spec in build_specs(load_workflow(path)):
                KNOWN_COMMANDS.update(first_words(render_text(spec)[0]))
    assert "shell" not in KNOWN_COMMANDS and "fix" in KNOWN_COMMANDS


def assert_checked(text: str) -> int:
    code, err, errors = check(text)
    assert "Traceback" not in err
    assert code in (0, 2), err
    if code == 2:
        assert len(errors) == 1, err
        assert NAMED_FIELD.match(errors[0]), errors[0]
    return code


def assert_decks_known(data: dict) -> None:
    for spec in build_specs(load_workflow(data)):
        words = first_words(render_text(spec)[0])
        assert words <= KNOWN_COMMANDS, words - KNOWN_COMMANDS


def test_every_shipped_workflow_is_accepted():
    for path in WORKFLOWS:
        assert assert_checked(path.read_text()) == 0, path.name


@fuzz(int(os.environ.get("DEMCAL_FUZZ_EXAMPLES", 120)))
@given(mutated_data())
def test_mutated_workflows_are_accepted_or_refused_naming_a_field(case):
    _, data = case
    text = yaml.safe_dump(data, allow_unicode=True, sort_keys=False)
    if assert_checked(text) == 0:
        assert_decks_known(yaml.safe_load(text))


@fuzz(25)
@given(duplicated_key_text())
def test_a_duplicated_key_is_refused_naming_it(case):
    _, text = case
    code, err, errors = check(text)
    assert code == 2 and len(errors) == 1, err
    assert "duplicate key on line" in errors[0]
    assert NAMED_FIELD.match(errors[0]), errors[0]


@fuzz(20)
@given(st.sampled_from(sorted(TEXTS)), st.binary(min_size=1, max_size=64))
def test_bytes_spliced_into_a_workflow_never_make_a_traceback(name, junk):
    raw = TEXTS[name].encode()
    middle = len(raw) // 2
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "fuzzed.yaml"
        path.write_bytes(raw[:middle] + junk + raw[middle:])
        err = io.StringIO()
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            code = main(["check", str(path)])
    assert code in (0, 2) and "Traceback" not in err.getvalue()
    if code == 2:
        assert len([x for x in err.getvalue().splitlines() if x.startswith("error:")]) == 1
