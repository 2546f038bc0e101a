"""The workflow document: one strict, validated model behind the YAML and the Python API.

Every error names the field's path, the value given and what is allowed; unknown keys
are errors that suggest the nearest valid key. Loading never mutates its input.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any, Literal

from pydantic import (
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from orchestrator.errors import ConfigError
from orchestrator.experiments import REGISTRY, get_experiment
from orchestrator.experiments.base import GENERIC_MEASURES
from orchestrator.inputs.base import Strict, Token, refuse_non_finite
from orchestrator.inputs.contact import Contact
from orchestrator.inputs.engine import EngineConfig
from orchestrator.inputs.fidelity import Fidelity
from orchestrator.inputs.material import Material
from orchestrator.inputs.parameters import PARAMETERS, Range, with_values
from orchestrator.workflow.configs import (
    CalibrationConfig,
    DesignConfig,
    ExecutorConfig,
    FidelityLadderConfig,
    OutputConfig,
    StageConfig,
)
from orchestrator.workflow.messages import config_error, did_you_mean, validate_nested
from orchestrator.workflow.overrides import apply_override, override_item
from orchestrator.workflow.targets import Target


class ExperimentConfig(Strict):
    kind: str
    #: A token: it names the run's folder under ``render --out`` and a deck comment.
    name: Token | None = None
    geometry: dict[str, Any] = Field(default_factory=dict)
    fidelity: dict[str, Any] = Field(default_factory=dict)
    targets: dict[str, Target] = Field(default_factory=dict)
    seed: int = Field(1, ge=0)

    @property
    def label(self) -> str:
        return self.name or self.kind

    @model_validator(mode="after")
    def _known_to_experiment(self) -> ExperimentConfig:
        experiment = get_experiment(self.kind)
        validate_nested(experiment.Geometry, self.geometry, "geometry")
        validate_nested(Fidelity, self.fidelity, "fidelity")
        unknown = sorted(set(self.targets) - set(experiment.measures))
        if unknown:
            raise ConfigError(
                f"targets.{unknown[0]}: {self.kind} does not measure {unknown[0]!r}; "
                f"its measures: {', '.join(experiment.measures)}",
                field=f"targets.{unknown[0]}",
            )
        return self


class Workflow(Strict):
    schema_version: Literal[1]
    #: A token: the default output folder is ``runs/<name>``.
    name: Token
    engine: EngineConfig = Field(default_factory=EngineConfig)
    material: Material
    contact: Contact = Field(default_factory=Contact)
    fidelity: Fidelity = Field(default_factory=Fidelity)
    parameters: dict[str, Range] = Field(default_factory=dict)
    experiments: list[ExperimentConfig] = Field(min_length=1)
    #: A path (the plain string form) or ``{dir: ..., keep_dumps: final|all}``.
    output: OutputConfig = Field(default_factory=OutputConfig)
    design: DesignConfig | None = None
    executor: ExecutorConfig = Field(default_factory=ExecutorConfig)
    calibration: CalibrationConfig | None = None
    stages: list[StageConfig] | None = Field(None, min_length=1)
    fidelity_ladder: FidelityLadderConfig | None = None

    @field_validator("output", mode="before")
    @classmethod
    def _output_path(cls, value: Any) -> Any:
        return {"dir": value} if isinstance(value, str) else value

    @model_validator(mode="before")
    @classmethod
    def _finite(cls, data: Any) -> Any:
        """No ``.inf`` or ``.nan`` anywhere, free-form blocks (geometry, overrides) too."""
        refuse_non_finite(data)
        return data

    @model_validator(mode="before")
    @classmethod
    def _clumps_roll_freely(cls, data: Any) -> Any:
        """Clumps default to no rolling friction (chapter §1.5.1.3), particles and walls.

        A rolling friction the user sets is kept; the deck then warns (deck.shape_warnings).
        """
        if not isinstance(data, dict):
            return data
        material = data.get("material")
        if isinstance(material, Material):
            shape = material.shape
        elif isinstance(material, dict):
            shape = material.get("shape", "sphere")
        else:
            return data  # not a block: the field's own validation says so
        if shape == "sphere":
            return data
        contact = data.get("contact")
        if isinstance(contact, Contact) or not isinstance(contact, dict | None):
            return data
        defaults = {"rolling_friction": 0.0, "wall_rolling_friction": 0.0}
        return {**data, "contact": {**defaults, **(contact or {})}}

    @model_validator(mode="after")
    def _clumps_on_one_process(self) -> Workflow:
        if self.material.is_clump and self.engine.mpi_ranks > 1:
            raise ConfigError(
                f"engine.mpi_ranks: LIGGGHTS-PUBLIC integrates multi-sphere clumps on one "
                f"process only, got mpi_ranks={self.engine.mpi_ranks} with material.shape="
                f"{self.material.shape!r}; use mpi_ranks: 1 (parallelise across runs)",
                field="engine.mpi_ranks",
            )
        return self

    @model_validator(mode="after")
    def _fidelity_fits_experiments(self) -> Workflow:
        """An experiment whose deck cannot model a periodic depth refuses it."""
        plane_tests = [kind for kind, e in REGISTRY.items() if e.takes_periodic_depth]
        for k, config in enumerate(self.experiments):
            if REGISTRY[config.kind].takes_periodic_depth:
                continue
            if not self.fidelity_for(config).periodic_depth:
                continue
            own = "periodic_depth" in config.fidelity
            where = f"experiments.{k}.fidelity" if own else "fidelity"
            raise ConfigError(
                f"{where}.periodic_depth: {config.kind} ({config.label}) has no periodic "
                f"depth to model, got periodic_depth=true; only the plane tests "
                f"{', '.join(plane_tests)} take it"
                + (
                    ""
                    if own
                    else "; set it per experiment in experiments.<n>.fidelity instead of "
                    "the workflow's fidelity block"
                ),
                field=f"{where}.periodic_depth",
            )
        return self

    @model_validator(mode="after")
    def _parameters_are_fields(self) -> Workflow:
        for name, bounds in self.parameters.items():
            if name not in PARAMETERS:
                raise ConfigError(
                    f"parameters.{name}: unknown parameter; known: {', '.join(PARAMETERS)}"
                    + did_you_mean(name, PARAMETERS),
                    field=f"parameters.{name}",
                )
            for end in ("low", "high"):
                value = getattr(bounds, end)
                try:
                    self.with_values({name: value})
                except ConfigError as exc:
                    raise ConfigError(
                        f"parameters.{name}.{end}: {exc}", field=f"parameters.{name}.{end}"
                    ) from None
        labels = [e.label for e in self.experiments]
        duplicated = sorted({x for x in labels if labels.count(x) > 1})
        if duplicated:
            raise ConfigError(
                f"experiments: names must be unique, {duplicated[0]!r} is used twice; "
                "give each a distinct name:",
                field="experiments",
            )
        if self.design is not None:
            self._check_design(self.design)
        for k, stage in enumerate(self.stages or []):
            self._check_stage(k, stage)
        if self.fidelity_ladder is not None:
            self._check_ladder(self.fidelity_ladder)
        return self

    def _check_ladder(self, ladder: FidelityLadderConfig) -> None:
        """The ladder's experiment exists, its tolerances name measures, and every rung's
        overrides give a valid workflow."""
        if ladder.experiment is not None:
            try:
                self.experiment(ladder.experiment)
            except ConfigError as exc:
                raise ConfigError(
                    f"fidelity_ladder.experiment: {exc}", field="fidelity_ladder.experiment"
                ) from None
        chosen = [ladder.experiment] if ladder.experiment else [e.label for e in self.experiments]
        measures = dict(GENERIC_MEASURES)
        for label in chosen:
            measures |= get_experiment(self.experiment(label).kind).measures
        for name in ladder.tolerance:
            if name not in measures:
                raise ConfigError(
                    f"fidelity_ladder.tolerance.{name}: not a measure of "
                    f"{' or '.join(chosen)}; measures: {', '.join(measures)}"
                    + did_you_mean(name, measures),
                    field=f"fidelity_ladder.tolerance.{name}",
                )
        data = self.model_dump(mode="json", exclude_unset=True, exclude={"fidelity_ladder"})
        labels = [e.label for e in self.experiments]
        for k, rung in enumerate(ladder.rungs or []):
            for label in chosen:
                where = f"fidelity_ladder.rungs[{k}].overrides"
                try:
                    rung_data = copy.deepcopy(data)
                    for path, value in rung.overrides.items():
                        apply_override(rung_data, override_item(path, value, labels.index(label)))
                    Workflow.model_validate(rung_data)
                except ConfigError as exc:
                    raise ConfigError(f"{where} ({rung.name}): {exc}", field=where) from None
                except ValidationError as exc:
                    inner = config_error(exc, Workflow)
                    raise ConfigError(f"{where} ({rung.name}): {inner}", field=where) from None

    def _check_stage(self, k: int, stage: StageConfig) -> None:
        where = f"stages[{k}]"
        labels = [e.label for e in self.experiments]
        names = [s.name for s in self.stages or []]
        if names.count(stage.name) > 1:
            raise ConfigError(f"{where}.name: {stage.name!r} is used twice", field=where)
        for label in stage.experiments:
            if label not in labels:
                raise ConfigError(
                    f"{where}.experiments: no experiment named {label!r}; the workflow has: "
                    f"{', '.join(labels)}" + did_you_mean(label, labels),
                    field=f"{where}.experiments",
                )
        for name in stage.parameters:
            if name not in self.parameters:
                raise ConfigError(
                    f"{where}.parameters: {name!r} has no range in parameters; give it "
                    f"low/high there (ranged: {', '.join(self.parameters) or 'none'})",
                    field=f"{where}.parameters",
                )
        if stage.method in ("factorial", "gsmc") and not stage.parameters:
            raise ConfigError(
                f"{where}.parameters: a {stage.method} stage needs free parameters",
                field=f"{where}.parameters",
            )
        if stage.method == "direct":
            if not stage.assign:
                raise ConfigError(
                    f"{where}.assign: a direct stage maps parameter -> measure, e.g. "
                    "{restitution: restitution}",
                    field=f"{where}.assign",
                )
            targeted = {
                m for e in self.experiments if e.label in stage.experiments for m in e.targets
            }
            for parameter, measure in stage.assign.items():
                if parameter not in PARAMETERS:
                    raise ConfigError(
                        f"{where}.assign.{parameter}: unknown parameter; known: "
                        f"{', '.join(PARAMETERS)}",
                        field=f"{where}.assign",
                    )
                if measure not in targeted:
                    raise ConfigError(
                        f"{where}.assign.{parameter}: measure {measure!r} has no target in "
                        f"the stage's experiments (targeted: {', '.join(sorted(targeted))})",
                        field=f"{where}.assign",
                    )
        if stage.calibration and stage.method not in ("factorial", "gsmc"):
            raise ConfigError(
                f"{where}.calibration: only factorial and gsmc stages take settings",
                field=f"{where}.calibration",
            )
        if stage.repeats > 1 and stage.method not in ("direct", "validate"):
            raise ConfigError(
                f"{where}.repeats: {stage.repeats} seeds are for direct and validate stages; "
                f"a {stage.method} stage sets its own (calibration.repeats for gsmc)",
                field=f"{where}.repeats",
            )

    def _check_design(self, design: DesignConfig) -> None:
        """Design parameters are known, sampled ones have ranges, listed values are valid."""
        if design.kind == "full_factorial":
            names = list(design.levels or {})
            where = "design.levels"
        else:
            names = list(design.parameters or self.parameters)
            where = "design.parameters"
            if not names:
                raise ConfigError(
                    f"design: a {design.kind} design samples the ranges in parameters, "
                    "and this workflow declares none",
                    field="design",
                )
        for name in names:
            field = f"{where}.{name}" if where == "design.levels" else where
            if name not in PARAMETERS:
                raise ConfigError(
                    f"{field}: unknown parameter {name!r}; known: {', '.join(PARAMETERS)}"
                    + did_you_mean(name, PARAMETERS),
                    field=field,
                )
            spec = (design.levels or {}).get(name)
            bounds = self.parameters.get(name)
            if bounds is None and not isinstance(spec, list):
                raise ConfigError(
                    f"{field}: {name} has no range; add parameters.{name}: {{low: ..., "
                    f"high: ...}} or list its values",
                    field=field,
                )
            for value in spec if isinstance(spec, list) else []:
                if bounds is not None and not bounds.low <= value <= bounds.high:
                    raise ConfigError(
                        f"{field}: {value:g} lies outside parameters.{name} "
                        f"[{bounds.low:g}, {bounds.high:g}]",
                        field=field,
                    )
                try:
                    self.with_values({name: value})
                except ConfigError as exc:
                    raise ConfigError(f"{field}: {exc}", field=field) from None

    @property
    def output_dir(self) -> Path:
        return Path(self.output.dir or f"runs/{self.name}")

    @property
    def keep_dumps(self) -> str:
        return self.output.keep_dumps

    def experiment(self, label: str) -> ExperimentConfig:
        for e in self.experiments:
            if e.label == label:
                return e
        raise ConfigError(
            f"--experiment: no experiment named {label!r}; "
            f"this workflow has: {', '.join(e.label for e in self.experiments)}",
            field="experiments",
        )

    def fidelity_for(self, experiment: ExperimentConfig) -> Fidelity:
        return Fidelity(**{**self.fidelity.model_dump(), **experiment.fidelity})

    def with_values(self, values: dict[str, float]) -> Workflow:
        """A copy with parameter values applied (``{"rolling_friction": 0.2}``)."""
        material, contact = with_values(self.material, self.contact, values)
        return self.model_copy(update={"material": material, "contact": contact})
