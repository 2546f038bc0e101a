"""A workflow's calibration block made into its calibrator: the targets under the names
the calibrator sees, the free parameters' box, the method and its options, and for a
multi-fidelity calibration each rung's workflow. Nothing runs here; ``loop`` drives it."""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from typing import Any

from orchestrator.calibrate.base import Calibrator
from orchestrator.calibrate.factorial import Factorial
from orchestrator.calibrate.gsmc import GSMC
from orchestrator.calibrate.gsmc_mf import MultiFidelityGSMC
from orchestrator.calibrate.space import Space
from orchestrator.errors import ConfigError
from orchestrator.experiments import get_experiment
from orchestrator.workflow.load import load_workflow
from orchestrator.workflow.overrides import apply_override, override_item
from orchestrator.workflow.schema import Workflow
from orchestrator.workflow.targets import Target


def measure_keys(workflow: Workflow) -> dict[tuple[str, str], str]:
    """(experiment label, measure) -> the name the calibrator sees: the measure's own name
    when no other experiment has it, else ``label.measure``."""
    owners: dict[str, list[str]] = {}
    for config in workflow.experiments:
        for measure in get_experiment(config.kind).measures:
            owners.setdefault(measure, []).append(config.label)
    return {
        (label, measure): measure if len(labels) == 1 else f"{label}.{measure}"
        for measure, labels in owners.items()
        for label in labels
    }


def calibration_targets(workflow: Workflow) -> dict[str, Target]:
    keys = measure_keys(workflow)
    targets = {
        keys[(config.label, measure)]: target
        for config in workflow.experiments
        for measure, target in config.targets.items()
    }
    if not targets:
        raise ConfigError(
            "experiments: no experiment has targets; a calibration needs at least one "
            "(targets: {aor_deg: {value: 30, error: 1}})",
            field="experiments",
        )
    return targets


def make_calibrator(workflow: Workflow, workers: int = 1) -> Calibrator:
    cfg = workflow.calibration
    if cfg is None:
        raise ConfigError(
            "calibration: the workflow has no calibration block; add e.g. "
            "calibration: {method: factorial, levels: 4}",
            field="calibration",
        )
    if not workflow.parameters:
        raise ConfigError(
            "parameters: a calibration needs free parameters with low/high bounds",
            field="parameters",
        )
    space = Space.of(workflow.parameters)
    targets = calibration_targets(workflow)
    unknown = sorted(set(cfg.weights) - set(targets))
    if unknown:
        raise ConfigError(
            f"calibration.weights.{unknown[0]}: not a targeted measure; targeted: "
            f"{', '.join(targets)}",
            field=f"calibration.weights.{unknown[0]}",
        )
    common = {
        "weights": cfg.weights,
        "widen": cfg.widen,
        "unique_extent": cfg.unique_extent,
        "level": cfg.region_level,
        "seed": cfg.seed,
    }
    if cfg.method == "factorial":
        if isinstance(cfg.levels, dict):
            missing = sorted(set(space.names) - set(cfg.levels))
            if missing:
                raise ConfigError(
                    f"calibration.levels: no levels for free parameter {missing[0]!r}",
                    field="calibration.levels",
                )
        return Factorial(space, targets, levels=cfg.levels, **common)
    options = {
        "batch": cfg.batch or workers,
        "acquisition": cfg.acquisition,
        "improvement_tol": cfg.improvement_tol,
        "repeats": cfg.repeats,
        "confidence": cfg.confidence,
        "precision": cfg.precision,
        **common,
    }
    if cfg.fidelities:
        given = [f.cost for f in cfg.fidelities]
        return MultiFidelityGSMC(
            space,
            targets,
            levels=[f.name for f in cfg.fidelities],
            costs=[1.0 if c is None else c for c in given] if None in given else given,
            budget_cost=cfg.budget_cost or cfg.budget,
            cheap_initial=cfg.initial,
            **options,
        )
    return GSMC(space, targets, budget=cfg.budget, initial=cfg.initial, **options)


def level_workflows(workflow: Workflow) -> dict[str, Workflow]:
    """Each rung's workflow: ``calibration.fidelities``' overrides applied (an
    ``experiment.`` path to every experiment); {} without fidelities."""
    cfg = workflow.calibration
    if cfg is None or not cfg.fidelities:
        return {}
    base = workflow.model_dump(mode="json", exclude_unset=True)
    out = {}
    for rung in cfg.fidelities:
        data = json.loads(json.dumps(base))
        for path, value in rung.overrides.items():
            indices = range(len(workflow.experiments)) if path.startswith("experiment.") else [0]
            for index in indices:
                apply_override(data, override_item(path, value, index))
        try:
            out[rung.name] = load_workflow(data)
        except ConfigError as exc:
            raise ConfigError(
                f"calibration.fidelities.{rung.name}: {exc}", exc.field or "calibration.fidelities"
            ) from None
    return out


def measures_cost(calibrator: Calibrator, workflow: Workflow) -> bool:
    """Whether the runs' particle-steps are told as their cost: a multi-fidelity
    calibration where some rung gives no cost."""
    cfg = workflow.calibration
    return isinstance(calibrator, MultiFidelityGSMC) and any(f.cost is None for f in cfg.fidelities)


def told_calibrator(
    workflow: Workflow, told: Iterable[Mapping[str, Any]], loop_state: Mapping[str, Any]
) -> Calibrator:
    """The workflow's calibrator told runs as a saved result or an ask/tell state file
    records them (parameters, measures, failed, and a rung's level and cost), in order,
    then given its loop state (``Calibrator.restore_loop_state``)."""
    calibrator = make_calibrator(workflow)
    if isinstance(calibrator, Factorial):
        calibrator.ask()
    for run in told:
        calibrator.tell(
            run["parameters"], run.get("measures"), failed=run.get("failed"), **tell_at(run)
        )
    calibrator.restore_loop_state(loop_state)
    return calibrator


def tell_at(run: Mapping[str, Any]) -> dict[str, Any]:
    """The level and cost of a told run, as ``tell`` takes them (none without a level)."""
    at = {"level": run["level"]} if run.get("level") is not None else {}
    if run.get("cost") is not None:
        at["cost"] = run["cost"]
    return at
