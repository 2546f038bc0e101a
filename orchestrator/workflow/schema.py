"""The workflow YAML schema: one strict, validated model behind the YAML and the Python API.

Every error names the field's path, the value given and what is allowed; unknown keys
are errors that suggest the nearest valid key. Loading never mutates its input.
"""

from __future__ import annotations

import copy
import difflib
import types
import typing
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import (
    BaseModel,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from orchestrator.errors import ConfigError
from orchestrator.inputs.base import Strict
from orchestrator.inputs.contact import Contact
from orchestrator.inputs.engine import EngineConfig
from orchestrator.inputs.fidelity import Fidelity
from orchestrator.inputs.material import Material
from orchestrator.inputs.parameters import PARAMETERS, Range, with_values


class Target(Strict):
    """A lab value with its measurement error; an angle may come from a side-view photo
    (``photo``, with ``px_per_m`` and ``roi``), measured by the same image algorithm that
    demcal applies to rendered simulations (``measures.image_aor``)."""

    value: float
    error: float = Field(gt=0, description="measurement error, the half-width of the band")
    px_per_m: float | None = Field(None, gt=0)
    roi: tuple[int, int, int, int] | None = None
    #: the photo ``value`` was measured from (set when the target gave ``photo:``)
    measured_from: str | None = None

    @model_validator(mode="before")
    @classmethod
    def _value_from_photo(cls, data: Any) -> Any:
        if not isinstance(data, dict) or data.get("photo") is None:
            return data
        if data.get("value") is not None:
            raise ValueError(
                f"give value or photo, not both (got value={data['value']}, "
                f"photo={data['photo']!r})"
            )
        from orchestrator.errors import MeasureError
        from orchestrator.measures.image_aor import image_angle_of_repose, load_image

        try:
            measured = image_angle_of_repose(
                load_image(data["photo"]),
                px_per_m=data.get("px_per_m"),
                roi=tuple(data["roi"]) if data.get("roi") else None,
            )
        except MeasureError as exc:
            raise ValueError(f"photo {data['photo']!r}: {exc}") from None
        rest = {k: v for k, v in data.items() if k != "photo"}
        return {**rest, "value": measured.aor_deg, "measured_from": data["photo"]}


class ExperimentConfig(Strict):
    kind: str
    name: str | None = None
    geometry: dict[str, Any] = Field(default_factory=dict)
    fidelity: dict[str, Any] = Field(default_factory=dict)
    targets: dict[str, Target] = Field(default_factory=dict)
    seed: int = Field(1, ge=0)

    @property
    def label(self) -> str:
        return self.name or self.kind

    @model_validator(mode="after")
    def _known_to_experiment(self) -> ExperimentConfig:
        from orchestrator.experiments import get_experiment

        experiment = get_experiment(self.kind)
        _validate_nested(experiment.Geometry, self.geometry, "geometry")
        _validate_nested(Fidelity, self.fidelity, "fidelity")
        unknown = sorted(set(self.targets) - set(experiment.measures))
        if unknown:
            raise ConfigError(
                f"targets.{unknown[0]}: {self.kind} does not measure {unknown[0]!r}; "
                f"its measures: {', '.join(experiment.measures)}",
                field=f"targets.{unknown[0]}",
            )
        return self


# --- sweeps: design, executor, output ---------------------------------------------------

#: The fields each design kind takes (besides ``kind``).
DESIGN_FIELDS = {
    "full_factorial": ("levels", "repeats"),
    "lhs": ("n", "seed", "parameters", "repeats"),
    "sobol": ("n", "seed", "parameters", "repeats"),
}


class DesignConfig(Strict):
    """The parameter sets of a sweep, on the Workflow: every set runs on every experiment.

    ``full_factorial``: ``levels`` maps a parameter to a number of evenly spaced levels
    across its range in ``parameters``, or to an explicit list of values. ``lhs`` and
    ``sobol``: ``n`` points over the ranges of ``parameters`` (all of them, or the names
    listed), drawn with ``seed``. ``repeats: N`` runs each set with N engine seeds.
    """

    kind: Literal["full_factorial", "lhs", "sobol"]
    levels: dict[str, Any] | None = None
    n: int | None = Field(None, ge=1)
    seed: int = Field(0, ge=0)
    parameters: list[str] | None = Field(None, min_length=1)
    repeats: int = Field(1, ge=1)

    @model_validator(mode="after")
    def _fields_of_kind(self) -> DesignConfig:
        allowed = DESIGN_FIELDS[self.kind]
        for name in sorted(self.model_fields_set - {"kind"}):
            if name not in allowed:
                raise ConfigError(
                    f"{name}: not used by a {self.kind} design; it takes: {', '.join(allowed)}",
                    field=name,
                )
        if self.kind == "full_factorial":
            if not self.levels:
                raise ConfigError(
                    "levels: a full_factorial design needs levels, e.g. "
                    "{sliding_friction: 4, rolling_friction: [0.1, 0.3]}",
                    field="levels",
                )
            for name, spec in self.levels.items():
                _check_levels(name, spec)
        elif self.n is None:
            raise ConfigError(f"n: a {self.kind} design needs n, the number of points", field="n")
        return self


def _check_levels(name: str, spec: Any) -> None:
    if isinstance(spec, bool) or not isinstance(spec, int | list):
        raise ConfigError(
            f"levels.{name}: give a number of levels (an integer >= 1) or a list of values, "
            f"got {_short(spec)}",
            field=f"levels.{name}",
        )
    if isinstance(spec, int) and spec < 1:
        raise ConfigError(f"levels.{name}: at least 1 level, got {spec}", field=f"levels.{name}")
    if isinstance(spec, list):
        if not spec:
            raise ConfigError(f"levels.{name}: the list of values is empty", field=f"levels.{name}")
        bad = [v for v in spec if isinstance(v, bool) or not isinstance(v, int | float)]
        if bad:
            raise ConfigError(
                f"levels.{name}: values must be numbers, got {_short(bad[0])}",
                field=f"levels.{name}",
            )
        if len(set(spec)) != len(spec):
            raise ConfigError(
                f"levels.{name}: values must be distinct, got {_short(spec)}",
                field=f"levels.{name}",
            )


class ExecutorConfig(Strict):
    """Where the runs of a sweep execute.

    ``local``: a pool of ``workers`` threads (or processes, ``pool: process``) driving
    single-rank LIGGGHTS subprocesses; default workers = number of cores. ``dask``: an
    existing scheduler at ``scheduler``, or a new ``cluster`` (``local`` for a
    LocalCluster, or a dask-jobqueue kind such as ``slurm``) built with
    ``cluster_kwargs``; ``workers`` is how many runs are in flight (default: the
    cluster's worker threads), and for a jobqueue cluster how many workers it scales to.
    """

    kind: Literal["local", "dask"] = "local"
    workers: int | None = Field(None, ge=1)
    pool: Literal["thread", "process"] | None = None
    scheduler: str | None = Field(None, min_length=1)
    cluster: Literal["local", "slurm", "pbs", "sge", "lsf", "htcondor", "moab", "oar"] | None = None
    cluster_kwargs: dict[str, Any] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _consistent(self) -> ExecutorConfig:
        if self.kind == "local":
            for name in ("scheduler", "cluster", "cluster_kwargs"):
                if name in self.model_fields_set:
                    raise ConfigError(
                        f"{name}: only a dask executor takes it, got kind=local; "
                        "set kind: dask or remove it",
                        field=name,
                    )
        else:
            if self.pool is not None:
                raise ConfigError(
                    "pool: only a local executor takes it, got kind=dask", field="pool"
                )
            if self.scheduler is not None and (self.cluster or self.cluster_kwargs):
                raise ConfigError(
                    f"scheduler: give either a scheduler address or a cluster, not both, "
                    f"got scheduler={self.scheduler!r}, cluster={self.cluster!r}",
                    field="scheduler",
                )
            if self.cluster not in (None, "local") and self.workers is None:
                raise ConfigError(
                    f"workers: a {self.cluster} cluster needs the number of workers to scale "
                    "to, e.g. workers: 16",
                    field="workers",
                )
        return self


class OutputConfig(Strict):
    """Where a workflow's runs go; ``keep_dumps: final`` keeps only each run's final frame."""

    dir: str | None = None
    keep_dumps: Literal["final", "all"] = "final"


class CalibrationConfig(Strict):
    """How ``demcal calibrate`` chooses parameter sets and judges them.

    ``factorial``: every combination of ``levels`` per free parameter (chapter §1.7.2).
    ``gsmc``: a Gaussian-process loop (chapter §1.9) with a Sobol start of ``initial``
    points (default: the power of two at or above 2 (d + 1)), ``batch`` proposals per
    round (default: the executor's workers), at most ``budget`` parameter sets. Both:
    ``repeats`` engine seeds per parameter set, band widening by ``widen`` times the
    repeat spread, ``weights`` of the cumulative error, and ``unique_extent``, the
    largest share of a parameter's range the feasible region may span to be "unique".
    """

    method: Literal["factorial", "gsmc"]
    levels: int | dict[str, int] = 8
    repeats: int = Field(1, ge=1)
    widen: float = Field(0.0, ge=0)
    weights: dict[str, float] = Field(default_factory=dict)
    unique_extent: float = Field(0.2, gt=0, le=1)
    budget: int = Field(40, ge=2)
    batch: int | None = Field(None, ge=1)
    initial: int | None = Field(None, ge=2)
    acquisition: Literal["ei", "lcb"] = "ei"
    improvement_tol: float = Field(0.05, ge=0)
    seed: int = Field(0, ge=0)

    @model_validator(mode="after")
    def _levels(self) -> CalibrationConfig:
        levels = [self.levels] if isinstance(self.levels, int) else list(self.levels.values())
        if any(n < 2 for n in levels):
            raise ValueError(f"levels: at least 2 per parameter, got {self.levels}")
        return self


class StageConfig(Strict):
    """One step of the staged procedure (chapter Figure 1.6).

    ``density``: solve the particle density from the stage's bulk_density experiment.
    ``direct``: a direct-measurement test (DMA) gives a parameter its target's value;
    ``assign`` maps parameter -> measure (``{restitution: restitution}``), and the test
    runs once at that value to show how the model reproduces it. ``factorial`` and
    ``gsmc``: calibrate ``parameters`` (ranges from the workflow's ``parameters``) against
    the stage's experiments; ``calibration`` holds that method's settings (levels,
    budget, ...). ``validate``: run the experiments with the final values and judge each
    targeted measure against its band. Values found in a stage are fixed for the next.
    """

    name: str = Field(min_length=1)
    method: Literal["density", "direct", "factorial", "gsmc", "validate"]
    experiments: list[str] = Field(min_length=1)
    parameters: list[str] = Field(default_factory=list)
    assign: dict[str, str] = Field(default_factory=dict)
    calibration: dict[str, Any] = Field(default_factory=dict)
    max_runs: int = Field(4, ge=1, description="density solver runs at most")


#: The knobs of the default fidelity ladders (orchestrator/fidelity.py documents them).
LADDER_KNOBS = (
    "particles",
    "youngs_modulus",
    "timestep_fraction",
    "settle_velocity",
    "speed",
    "coarse_graining",
)


class FidelityRung(Strict):
    """One rung of a fidelity ladder: overrides by dotted path on the whole workflow.

    ``overrides`` maps a path to a value (``experiments.0.geometry.particles: 300``,
    ``material.youngs_modulus: 2.0e7``); the path ``experiment.<...>`` means the ladder's
    experiment. Rungs of one ``knob`` are compared with that knob's most faithful rung:
    the one flagged ``reference``, else the one with most particles, the stiffest, the
    smallest time step, the tightest settle threshold and the slowest speeds.
    """

    name: str = Field(min_length=1)
    knob: str = Field("ladder", min_length=1)
    overrides: dict[str, Any] = Field(min_length=1)
    reference: bool = False

    @field_validator("overrides", mode="before")
    @classmethod
    def _pairs(cls, value: Any) -> Any:
        """Also accept a list of ``path=value`` strings, as ``--set`` takes them."""
        if not isinstance(value, list):
            return value
        pairs = {}
        for item in value:
            key, sep, raw = str(item).partition("=")
            if not sep or not key:
                raise ValueError(f"an override is path=value, got {item!r}")
            pairs[key] = yaml.safe_load(raw)
        return pairs


class FidelityLadderConfig(Strict):
    """What ``demcal fidelity`` runs: a ladder of fidelities, each with ``seeds`` seeds.

    ``rungs``: an explicit ladder. Without rungs, the default ladder of each of ``knobs``
    (default: every knob that applies to the experiment). ``tolerance``: measure -> the
    largest deviation from the most faithful rung that is acceptable, in the measure's
    unit (``null``: report only); a measure without one is judged at its target's error,
    else at ``relative_tolerance`` of the most faithful rung's value. ``confidence``:
    standard errors of the deviation (from the seeds) added to it before the comparison:
    0 judges the mean deviation, 2 asks that a rung be within tolerance with ~95 %
    confidence (more seeds then let cheaper rungs through).
    """

    experiment: str | None = None
    seeds: int = Field(3, ge=1)
    knobs: list[Literal[LADDER_KNOBS]] | None = Field(None, min_length=1)  # type: ignore[valid-type]
    rungs: list[FidelityRung] | None = Field(None, min_length=2)
    tolerance: dict[str, float | None] = Field(default_factory=dict)
    relative_tolerance: float = Field(0.05, gt=0)
    confidence: float = Field(0.0, ge=0, description="standard errors")

    @model_validator(mode="after")
    def _consistent(self) -> FidelityLadderConfig:
        if self.rungs is not None and self.knobs is not None:
            raise ConfigError(
                "knobs: choose default ladders (knobs) or list rungs, not both, "
                f"got knobs={self.knobs} and {len(self.rungs)} rungs",
                field="knobs",
            )
        names = [r.name for r in self.rungs or []]
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise ConfigError(
                f"rungs: names must be unique, {twice[0]!r} is used twice", field="rungs"
            )
        for knob in {r.knob for r in self.rungs or []}:
            flagged = [r.name for r in self.rungs if r.knob == knob and r.reference]
            if len(flagged) > 1:
                raise ConfigError(
                    f"rungs: knob {knob!r} flags {len(flagged)} rungs as reference "
                    f"({', '.join(flagged)}); flag at most one",
                    field="rungs",
                )
        for name, value in self.tolerance.items():
            if value is not None and not value >= 0:
                raise ConfigError(
                    f"tolerance.{name}: a tolerance is >= 0 (or null: report only), got {value!r}",
                    field=f"tolerance.{name}",
                )
        return self


class Workflow(Strict):
    schema_version: Literal[1]
    name: str = Field(min_length=1)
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
    def _clumps_roll_freely(cls, data: Any) -> Any:
        """Clumps default to no rolling friction (chapter §1.5.1.3), particles and walls.

        A rolling friction the user sets is kept; the deck then warns (deck.shape_warnings).
        """
        if not isinstance(data, dict):
            return data
        material = data.get("material")
        shape = (
            material.shape
            if isinstance(material, Material)
            else (material or {}).get("shape", "sphere")
        )
        if shape == "sphere":
            return data
        contact = data.get("contact")
        if isinstance(contact, Contact):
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
        from orchestrator.experiments import REGISTRY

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
                    + _did_you_mean(name, PARAMETERS),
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
        from orchestrator.experiments import get_experiment
        from orchestrator.experiments.base import GENERIC_MEASURES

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
                    + _did_you_mean(name, measures),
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
                    f"{', '.join(labels)}" + _did_you_mean(label, labels),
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
                    + _did_you_mean(name, PARAMETERS),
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


# --- loading -------------------------------------------------------------------------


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
        try:
            text = path.read_text()
        except OSError as exc:
            raise ConfigError(f"cannot read workflow {path}: {exc.strerror}") from None
        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise ConfigError(f"{path}: not valid YAML: {exc}") from None
        if not isinstance(data, dict):
            raise ConfigError(f"{path}: a workflow is a mapping, got {type(data).__name__}")
        _resolve_photos(data, path.parent)
    for item in overrides or []:
        apply_override(data, item)
    try:
        return Workflow.model_validate(data)
    except ValidationError as exc:
        raise config_error(exc, Workflow, source=where) from None


def _resolve_photos(data: dict, base: Path) -> None:
    """Photo targets are paths relative to the workflow file."""
    experiments = data.get("experiments")
    for experiment in experiments if isinstance(experiments, list) else []:
        targets = experiment.get("targets") if isinstance(experiment, dict) else None
        for target in (targets or {}).values() if isinstance(targets, dict) else []:
            if isinstance(target, dict) and isinstance(target.get("photo"), str):
                target["photo"] = str(base / target["photo"])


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
                + _did_you_mean(key, PARAMETERS),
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


def _validate_nested(model: type[BaseModel], data: dict, prefix: str) -> BaseModel:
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
            hint = _did_you_mean(str(loc[-1]), allowed)
            lines.append(f"{field}: unknown key{hint}; allowed keys here: {', '.join(allowed)}")
        elif kind == "missing":
            lines.append(f"{field}: required field is missing")
        elif kind == "value_error":
            message = err["msg"].removeprefix("Value error, ")
            lines.append(f"{field or '(top level)'}: {message}")
        else:
            shown = _short(err.get("input"))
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
            parts.append(str(item))
    return ".".join(parts)


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _did_you_mean(name: str, choices) -> str:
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
