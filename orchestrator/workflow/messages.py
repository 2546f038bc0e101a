"""Error messages of the workflow document: each names the field's dotted path, the value
given and what is allowed, and suggests the nearest valid key for a typo."""

from __future__ import annotations

import difflib
import types
import typing
from typing import Any

from pydantic import BaseModel, ValidationError

from orchestrator.errors import ConfigError
from orchestrator.inputs.base import printable


def validate_nested(model: type[BaseModel], data: dict, prefix: str) -> BaseModel:
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise config_error(exc, model, prefix=prefix) from None


def config_error(
    exc: ValidationError, model: type[BaseModel], *, prefix: str = "", source: str = ""
) -> ConfigError:
    """Turn a pydantic error into one ConfigError whose lines name field, value and rule."""
    lines = []
    first_field = None
    for err in exc.errors():
        loc = tuple(err["loc"])
        field = _dotted(prefix, loc)
        first_field = first_field or field
        ctx_error = err.get("ctx", {}).get("error")
        if isinstance(ctx_error, ConfigError):
            inner = str(ctx_error)
            inner_field = _dotted(prefix, loc) if loc else prefix
            lines.append(f"{inner_field + '.' if inner_field else ''}{inner}")
            if ctx_error.field:
                first_field = _join(inner_field, ctx_error.field)
            continue
        kind = err["type"]
        if kind == "extra_forbidden":
            allowed = _allowed_keys(model, loc[:-1])
            hint = did_you_mean(str(loc[-1]), allowed)
            lines.append(f"{field}: unknown key{hint}; allowed keys here: {', '.join(allowed)}")
        elif kind == "missing":
            lines.append(f"{field}: required field is missing")
        elif kind == "value_error":
            message = err["msg"].removeprefix("Value error, ")
            lines.append(f"{field or '(top level)'}: {message}")
        else:
            shown = short(err.get("input"))
            lines.append(f"{field or '(top level)'}: {err['msg']}, got {shown}")
    head = f"{source}: " if source else ""
    if len(lines) == 1:
        return ConfigError(head + lines[0], field=first_field)
    return ConfigError(head + "invalid workflow:\n  " + "\n  ".join(lines), field=first_field)


def _join(a: str, b: str) -> str:
    return f"{a}.{b}" if a else b


def _dotted(prefix: str, loc: tuple) -> str:
    parts = [prefix] if prefix else []
    for item in loc:
        if isinstance(item, int):
            parts[-1 if parts else 0 :] = [f"{parts[-1] if parts else ''}[{item}]"]
        else:
            parts.append(printable(str(item)))
    return ".".join(parts)


def short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def did_you_mean(name: str, choices) -> str:
    close = difflib.get_close_matches(name, list(choices), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _allowed_keys(model: type[BaseModel], loc: tuple) -> list[str]:
    """The field names of the model found at ``loc`` inside ``model``."""
    current: Any = model
    for item in loc:
        current = _unwrap(current)
        if isinstance(current, type) and issubclass(current, BaseModel):
            field = current.model_fields.get(str(item))
            if field is None:
                return []
            current = field.annotation
        else:
            args = typing.get_args(current)
            current = args[-1] if args else None
    current = _unwrap(current)
    if isinstance(current, type) and issubclass(current, BaseModel):
        return list(current.model_fields)
    return []


def _unwrap(annotation: Any) -> Any:
    """``X | None`` -> X."""
    args = [a for a in typing.get_args(annotation) if a is not type(None)]
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        return args[0] if len(args) == 1 else annotation
    return annotation
