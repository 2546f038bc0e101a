"""A run: one experiment x one parameter set x one seed x one fidelity, with its identity."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from typing import Any

from pydantic import BaseModel

from orchestrator.experiments import get_experiment
from orchestrator.inputs.contact import Contact
from orchestrator.inputs.engine import EngineConfig
from orchestrator.inputs.fidelity import Fidelity
from orchestrator.inputs.material import Material
from orchestrator.run.deck import template_sha256
from orchestrator.run.engine import engine_version
from orchestrator.workflow.schema import Workflow

#: The version of the run-id recipe (``RunSpec.canonical``). Version 2 hashes every field
#: of the resolved inputs; version 1 left out fields added later while at their defaults.
#: A run made under another version is not reused (the sweep says so).
RUN_ID_VERSION = 2


@dataclass(frozen=True)
class RunSpec:
    experiment: str
    experiment_version: int
    template_sha256: str
    label: str
    material: Material
    contact: Contact
    geometry: BaseModel
    fidelity: Fidelity
    seed: int
    engine: EngineConfig
    values: dict[str, float] = field(default_factory=dict)
    #: ``orchestrator.run.engine.engine_version``; build_specs fills it in.
    engine_version: str = "unknown"

    def canonical(self) -> dict[str, Any]:
        """Everything that changes the result of the run, as plain JSON data."""
        return {
            "run_id_version": RUN_ID_VERSION,
            "experiment": self.experiment,
            "experiment_version": self.experiment_version,
            "template_sha256": self.template_sha256,
            "material": self.material.model_dump(mode="json"),
            "contact": self.contact.model_dump(mode="json"),
            "geometry": self.geometry.model_dump(mode="json"),
            "fidelity": self.fidelity.model_dump(mode="json"),
            "seed": self.seed,
            "engine": {
                "executable": self.engine.executable,
                "mpi_ranks": self.engine.mpi_ranks,
                "version": self.engine_version,
            },
        }

    @property
    def run_id(self) -> str:
        return content_id(self.canonical())


def content_id(data: dict[str, Any]) -> str:
    """sha256 of the canonical JSON of ``data``: key order never matters, any value does."""
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def build_specs(
    workflow: Workflow,
    values: dict[str, float] | None = None,
    experiments: list[str] | None = None,
    seed: int | None = None,
) -> list[RunSpec]:
    """One RunSpec per selected experiment at the workflow's values plus ``values``."""
    values = dict(values or {})
    resolved = workflow.with_values(values) if values else workflow
    chosen = (
        [workflow.experiment(label) for label in experiments]
        if experiments
        else workflow.experiments
    )
    specs = []
    for config in chosen:
        experiment = get_experiment(config.kind)
        specs.append(
            RunSpec(
                experiment=config.kind,
                experiment_version=experiment.version,
                template_sha256=template_sha256(experiment.template),
                label=config.label,
                material=resolved.material,
                contact=resolved.contact,
                geometry=experiment.Geometry.model_validate(config.geometry),
                fidelity=workflow.fidelity_for(config),
                seed=config.seed if seed is None else seed,
                engine=workflow.engine,
                values=values,
                engine_version=engine_version(workflow.engine.executable),
            )
        )
    return specs
