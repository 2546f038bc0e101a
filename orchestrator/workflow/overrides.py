"""``--set`` overrides: ``path=value`` applied to a workflow's plain data before validation."""

from __future__ import annotations

from typing import Any

import yaml

from orchestrator.errors import ConfigError
from orchestrator.inputs.parameters import PARAMETERS
from orchestrator.workflow.messages import did_you_mean, short
from orchestrator.workflow.yamlfile import parse_yaml


def override_value(key: str, raw: str) -> Any:
    """The value of ``key=raw``: YAML, read by the workflow loader (no tags, no bombs)."""
    try:
        return parse_yaml(raw, f"--set {key}")
    except ConfigError as exc:
        raise ConfigError(
            f'{exc}; the value is YAML: a number, a word, "a quoted string", [a, list] '
            "or {a: mapping}",
            field=key,
        ) from None


def apply_override(data: dict, item: str) -> None:
    """Apply ``path=value`` (``contact.rolling_friction=0.2`` or ``rolling_friction=0.2``)."""
    key, sep, raw = item.partition("=")
    if not sep or not key:
        raise ConfigError(f"--set: expected key=value, got {item!r}", field="--set")
    value = override_value(key, raw)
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
    if any(not part for part in parts):
        raise ConfigError(f"--set {key}: a dotted path has no empty parts", field=key)
    for k, part in enumerate(parts[:-1]):
        if isinstance(node, list):
            try:
                node = node[int(part)]
            except (ValueError, IndexError):
                raise ConfigError(f"--set {key}: no list item {part!r}", field=key) from None
        elif isinstance(node, dict):
            if node.get(part) is None:
                node[part] = {}
            node = node[part]
        else:
            _not_a_block(key, parts[:k], node)
    if isinstance(node, list):
        raise ConfigError(f"--set {key}: cannot set a list item", field=key)
    if not isinstance(node, dict):
        _not_a_block(key, parts[:-1], node)
    node[parts[-1]] = value


def _not_a_block(key: str, parents: list[str], node: Any) -> None:
    where = ".".join(parents)
    raise ConfigError(
        f"--set {key}: {where} is a value ({short(node)}), not a block of settings "
        "with keys of its own",
        field=where,
    )


def override_item(path: str, value: Any, experiment_index: int) -> str:
    """``path=value`` for apply_override; ``experiment.<...>`` becomes
    ``experiments.<experiment_index>.<...>``."""
    if path.startswith("experiment."):
        path = f"experiments.{experiment_index}." + path.removeprefix("experiment.")
    text = yaml.safe_dump(value, default_flow_style=True, width=1 << 20).strip()
    return f"{path}={text.removesuffix('...').strip()}"
