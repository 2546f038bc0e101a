"""The ground floor's model base: strict, frozen pydantic models, names and finite numbers.

A workflow file travels (users share them, CI and cluster jobs run them unattended), so
every string that reaches a deck or a path is a ``Token`` and every number is finite.
"""

from __future__ import annotations

import math
import re
from typing import Annotated, Any

from pydantic import AfterValidator, BaseModel, ConfigDict

from orchestrator.errors import ConfigError

#: What a name may hold: it becomes a folder, a file name and a deck comment.
TOKEN = re.compile(r"[A-Za-z0-9_.-]+")
TOKEN_RULE = "letters, digits, '_', '.' and '-' only, not starting with '.'"


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def check_token(value: str) -> str:
    """``value`` if it is a name (``TOKEN``, no leading dot), else a ValueError saying why."""
    if not TOKEN.fullmatch(value) or value.startswith("."):
        raise ValueError(f"a name is {TOKEN_RULE}, got {_short(value)}")
    return value


#: A name that may become a path component or part of a deck (experiment, stage, knob...).
Token = Annotated[str, AfterValidator(check_token)]


def check_label(value: str) -> str:
    """``value`` if it is a one-line printable label (a table's row name), else a ValueError."""
    if not value.strip() or not value.isprintable() or len(value) > 200:
        raise ValueError(
            f"a label is one line of at most 200 printable characters, got {_short(value)}"
        )
    return value


#: A name shown in tables and charts, never in a path or a deck (a fidelity rung's).
Label = Annotated[str, AfterValidator(check_label)]


class Strict(BaseModel):
    """Unknown keys are errors, models are frozen and numbers are finite (``.inf`` and
    ``.nan`` are refused: an infinite target error makes every result "inside")."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def printable(key: str) -> str:
    """A key as an error shows it: as it is, or quoted when it would break the line."""
    return key if key and key.isprintable() and key.strip() == key else repr(key)


def non_finite_path(data: Any, path: str = "") -> tuple[str, float] | None:
    """The dotted path and value of the first non-finite float inside ``data``, if any.

    Walks mappings and lists, so free-form blocks (``geometry``, ``overrides``,
    ``cluster_kwargs``) are covered as well as typed fields.
    """
    if isinstance(data, float):
        return None if math.isfinite(data) else (path, data)
    if isinstance(data, dict):
        items = (
            (f"{path}.{printable(str(k))}" if path else printable(str(k)), v)
            for k, v in data.items()
        )
    elif isinstance(data, list | tuple):
        items = ((f"{path}[{k}]", v) for k, v in enumerate(data))
    else:
        return None
    for where, value in items:
        found = non_finite_path(value, where)
        if found is not None:
            return found
    return None


def refuse_non_finite(data: Any, prefix: str = "") -> None:
    """A ConfigError naming the first non-finite number inside ``data``."""
    found = non_finite_path(data, prefix)
    if found is not None:
        where, value = found
        raise ConfigError(
            f"{where or '(top level)'}: numbers must be finite, got {value!r}", field=where
        )
