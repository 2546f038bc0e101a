"""Reading workflow YAML that may be hostile: one-line errors, never a traceback or a hang.

A workflow is a small UTF-8 text file. The loader is PyYAML's safe one (no tags that
build Python objects) and also refuses what would make a document mean something its
reader does not see: a key given twice in one mapping (the second silently replaced the
first: a repeated ``contact:`` block reset the other contact values to their defaults),
and aliases that expand far beyond the document ("billion laughs": nine levels of nine
aliases made 200 s and 3 GB before a traceback).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from orchestrator.errors import ConfigError
from orchestrator.inputs.base import printable

#: A workflow file is at most this large (the shipped ones are a few kB).
MAX_BYTES = 1 << 20
#: Aliases may expand the document to at most this many nodes (anchors share a block;
#: they do not multiply it).
MAX_EXPANDED_NODES = 100_000
#: Mappings and lists nest at most this deep.
MAX_DEPTH = 64

_MERGE_TAG = "tag:yaml.org,2002:merge"


class _Refused(yaml.YAMLError):
    """A document the loader refuses; ``field`` is the dotted path where it was found."""

    def __init__(self, message: str, field: str | None = None):
        super().__init__(message)
        self.field = field


#: libyaml's safe loader when PyYAML was built with it (ten times faster; it also stops a
#: 5000-level nesting at once, where the pure-Python one recurses for seconds).
_SafeLoader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class WorkflowLoader(_SafeLoader):
    """The safe loader, refusing duplicate keys, alias bombs and deep nesting before any
    value is constructed."""

    def get_single_node(self):
        node = super().get_single_node()
        if node is not None:
            _check_tree(node)
        return node


def _check_tree(root: yaml.Node) -> None:
    sizes: dict[int, int] = {}
    on_path: set[int] = set()

    def walk(node: yaml.Node, path: str, depth: int) -> int:
        key = id(node)
        if key in on_path:
            raise _Refused(f"{path or '(top level)'}: an alias refers to its own block", path)
        if key in sizes:
            return sizes[key]
        if depth > MAX_DEPTH:
            raise _Refused(f"{path}: nested more than {MAX_DEPTH} levels deep", path)
        on_path.add(key)
        size = 1
        if isinstance(node, yaml.MappingNode):
            seen: dict[Any, int] = {}
            for key_node, value_node in node.value:
                name = key_node.value if isinstance(key_node, yaml.ScalarNode) else None
                shown = printable(name) if isinstance(name, str) else name
                if key_node.tag != _MERGE_TAG and isinstance(name, str):
                    line = key_node.start_mark.line + 1
                    where = f"{path}.{shown}" if path else shown
                    if name in seen:
                        raise _Refused(
                            f"{where}: duplicate key on line {line} (first on line "
                            f"{seen[name]}); a key may appear once in a mapping, the second "
                            "would silently replace the first",
                            where,
                        )
                    seen[name] = line
                child = f"{path}.{shown}" if path else str(shown)
                size += walk(key_node, child, depth + 1) + walk(value_node, child, depth + 1)
        elif isinstance(node, yaml.SequenceNode):
            for k, item in enumerate(node.value):
                size += walk(item, f"{path}[{k}]", depth + 1)
        on_path.discard(key)
        sizes[key] = size
        if size > MAX_EXPANDED_NODES:
            raise _Refused(
                f"{path or '(top level)'}: aliases expand the document to more than "
                f"{MAX_EXPANDED_NODES} values; a workflow shares blocks with anchors, it "
                "does not multiply them",
                path,
            )
        return size

    walk(root, "", 0)


def parse_yaml(text: str, where: str) -> Any:
    """The data of one YAML document, or a ConfigError on one line naming ``where``."""
    try:
        return yaml.load(text, Loader=WorkflowLoader)  # a SafeLoader: no Python objects
    except _Refused as exc:
        raise ConfigError(f"{where}: {exc}", field=exc.field) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = exc.problem or exc.context or "malformed"
        if "constructor for the tag" in problem:
            problem += " (YAML tags are not allowed in a workflow)"
        raise ConfigError(f"{where}: not valid YAML{at}: {problem}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{where}: not valid YAML: {' '.join(str(exc).split())}") from None
    except RecursionError:
        raise ConfigError(f"{where}: not valid YAML: nested too deeply") from None


def read_yaml_file(path: Path) -> Any:
    """The data of the workflow file at ``path``: UTF-8 text, at most MAX_BYTES."""
    try:
        with open(path, "rb") as handle:
            raw = handle.read(MAX_BYTES + 1)
    except OSError as exc:
        raise ConfigError(f"cannot read workflow {path}: {exc.strerror}") from None
    if len(raw) > MAX_BYTES:
        raise ConfigError(
            f"{path}: larger than {MAX_BYTES // 1024} kB; a workflow is a small YAML text file"
        )
    if b"\x00" in raw:
        raise ConfigError(f"{path}: a binary file (it holds NUL bytes), not a YAML workflow")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ConfigError(
            f"{path}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset {exc.start}); "
            "save the workflow as UTF-8"
        ) from None
    return parse_yaml(text, str(path))
