"""Planning a sweep: a workflow's design (or a calibrator's points) as RunSpecs, and the
executor a sweep runs on (the workflow's, overridden by the command line)."""

from __future__ import annotations

import logging

from pydantic import ValidationError

from orchestrator.run.runspec import RunSpec, build_specs
from orchestrator.sweep.design import parameter_sets, repeat_seeds
from orchestrator.workflow.configs import ExecutorConfig
from orchestrator.workflow.messages import config_error
from orchestrator.workflow.schema import Workflow

log = logging.getLogger(__name__)


def plan(
    workflow: Workflow,
    points: list[dict[str, float]] | None = None,
    repeats: int | None = None,
    experiments: list[str] | None = None,
) -> list[RunSpec]:
    """Every run of the workflow's design (or of ``points``, the parameter sets a
    calibrator asks for): parameter set x experiment x repeat seed. ``experiments``
    names the experiments to run (default: all)."""
    design = workflow.design
    if repeats is None:
        repeats = design.repeats if design is not None and points is None else 1
    sets = points if points is not None else parameter_sets(design, workflow.parameters)
    chosen = [workflow.experiment(label) for label in experiments or []] or workflow.experiments
    specs: dict[str, RunSpec] = {}
    for values in sets:
        for config in chosen:
            for seed in repeat_seeds(config.seed, repeats):
                (spec,) = build_specs(workflow, values, experiments=[config.label], seed=seed)
                if spec.run_id in specs:
                    log.warning(
                        "%s at %s: same run as an earlier one, run once", spec.label, values
                    )
                specs.setdefault(spec.run_id, spec)
    return list(specs.values())


def executor_config(
    workflow: Workflow,
    kind: str | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
) -> ExecutorConfig:
    """The workflow's executor with command-line choices on top.

    Choosing another kind drops the settings of the workflow's kind; a scheduler
    address implies ``dask`` and replaces any cluster.
    """
    data = workflow.executor.model_dump(exclude_unset=True)
    if scheduler is not None:
        kind = kind or "dask"
        data = {k: v for k, v in data.items() if k not in ("cluster", "cluster_kwargs")}
        data["scheduler"] = scheduler
    if kind is not None and kind != workflow.executor.kind:
        data = {k: v for k, v in data.items() if k in ("workers", "scheduler")}
    if kind is not None:
        data["kind"] = kind
    if workers is not None:
        data["workers"] = workers
    try:
        return ExecutorConfig.model_validate(data)
    except ValidationError as exc:
        raise config_error(exc, ExecutorConfig, prefix="executor") from None
