"""Every ``demcal`` command is a call of an ``orchestrator.api`` function with a typed
result, so nothing the CLI does is out of reach of a notebook."""

import inspect
import re

import pytest

from orchestrator import api
from orchestrator.cli.commands import COMMANDS


@pytest.mark.parametrize("name", list(COMMANDS))
def test_each_command_calls_typed_api_functions(name):
    command, _ = COMMANDS[name]
    called = set(re.findall(r"\bapi\.(\w+)\(", inspect.getsource(command)))
    assert called, f"demcal {name} calls no api function"
    for function in called:
        target = getattr(api, function, None)
        assert callable(target), f"demcal {name}: api.{function} does not exist"
        assert target.__doc__, f"api.{function} has no docstring"
        returns = inspect.signature(target).return_annotation
        assert returns not in (inspect.Signature.empty, "None"), f"api.{function} is untyped"
