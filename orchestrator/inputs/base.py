"""The ground floor's model base: strict, frozen pydantic models."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _omit_at_default(model: BaseModel, data: Any, names: tuple[str, ...]) -> Any:
    """``data`` without the fields ``names`` that hold their default value.

    Fields added to a model after runs were hashed are dropped from its dump while they
    are at their default, so the run ids (and spec.json) of existing workflows stay.
    """
    if isinstance(data, dict):
        for name in names:
            if name in data and getattr(model, name) == type(model).model_fields[name].default:
                del data[name]
    return data
