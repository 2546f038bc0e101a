"""Loading a workflow: YAML file or mapping, overrides, photo paths, one validation."""

from __future__ import annotations

import copy
from pathlib import Path

from pydantic import ValidationError

from orchestrator.errors import ConfigError
from orchestrator.workflow.messages import config_error
from orchestrator.workflow.overrides import apply_override
from orchestrator.workflow.schema import Workflow
from orchestrator.workflow.yamlfile import read_yaml_file


def load_workflow(
    source: str | Path | dict | Workflow, overrides: list[str] | None = None
) -> Workflow:
    """Validate a workflow from a YAML path or a mapping; ``overrides`` are ``key=value``."""
    if isinstance(source, Workflow):
        if not overrides:
            return source
        source = source.model_dump(mode="json", exclude_unset=True)
    if isinstance(source, dict):
        data = copy.deepcopy(source)
        where = "<dict>"
    else:
        path = Path(source)
        where = str(path)
        data = read_yaml_file(path)
        if not isinstance(data, dict):
            raise ConfigError(f"{path}: a workflow is a mapping, got {type(data).__name__}")
        _resolve_photos(data, path.parent)
    if overrides and isinstance(data.get("output"), str):
        data["output"] = {"dir": data["output"]}  # so that --set output.dir=... applies
    for item in overrides or []:
        apply_override(data, item)
    try:
        return Workflow.model_validate(data)
    except ValidationError as exc:
        raise config_error(exc, Workflow, source=where) from None


def _resolve_photos(data: dict, base: Path) -> None:
    """A target's files (``photo``, ``photos``, ``replicates_csv``) are paths relative to
    the workflow file."""
    experiments = data.get("experiments")
    for experiment in experiments if isinstance(experiments, list) else []:
        targets = experiment.get("targets") if isinstance(experiment, dict) else None
        for target in (targets or {}).values() if isinstance(targets, dict) else []:
            if not isinstance(target, dict):
                continue
            for key in ("photo", "replicates_csv"):
                if isinstance(target.get(key), str):
                    target[key] = str(base / target[key])
            if isinstance(target.get("photos"), list):
                target["photos"] = [
                    str(base / p) if isinstance(p, str) else p for p in target["photos"]
                ]
