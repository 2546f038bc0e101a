"""``--set`` overrides: ``path=value`` applied to a workflow's plain data before validation."""

from __future__ import annotations

from typing import Any

import yaml

from orchestrator.errors import ConfigError
from orchestrator.inputs.parameters import PARAMETERS
from orchestrator.workflow.messages import did_you_mean


def apply_override(data: dict, item: str) -> None:
    """Apply ``path=value`` (``contact.rolling_friction=0.2`` or ``rolling_friction=0.2``)."""
    key, sep, raw = item.partition("=")
    if not sep or not key:
        raise ConfigError(f"--set: expected key=value, got {item!r}", field="--set")
    value = yaml.safe_load(raw)
    if "." not in key:
        if key not in PARAMETERS:
            raise ConfigError(
                f"--set {key}: not a parameter name; use a dotted path "
                f"(contact.{key}) or one of: {', '.join(PARAMETERS)}"
                + did_you_mean(key, PARAMETERS),
                field=key,
            )
        key = PARAMETERS[key].path
    node: Any = data
    parts = key.split(".")
    for part in parts[:-1]:
        if isinstance(node, list):
            try:
                node = node[int(part)]
            except (ValueError, IndexError):
                raise ConfigError(f"--set {key}: no list item {part!r}", field=key) from None
        else:
            node = node.setdefault(part, {})
    if isinstance(node, list):
        raise ConfigError(f"--set {key}: cannot set a list item", field=key)
    node[parts[-1]] = value


def override_item(path: str, value: Any, experiment_index: int) -> str:
    """``path=value`` for apply_override; ``experiment.<...>`` becomes
    ``experiments.<experiment_index>.<...>``."""
    if path.startswith("experiment."):
        path = f"experiments.{experiment_index}." + path.removeprefix("experiment.")
    text = yaml.safe_dump(value, default_flow_style=True, width=1 << 20).strip()
    return f"{path}={text.removesuffix('...').strip()}"
