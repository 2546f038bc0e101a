"""The workflow's settings blocks: design, executor, output, calibration, stages and the
fidelity ladder. Each validates its own fields; cross-checks against the rest of the
document live on the Workflow."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field, field_validator, model_validator

from orchestrator.errors import ConfigError
from orchestrator.inputs.base import Label, Strict, Token
from orchestrator.inputs.paths import output_refusal
from orchestrator.workflow.messages import short
from orchestrator.workflow.yamlfile import parse_yaml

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
            f"got {short(spec)}",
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
                f"levels.{name}: values must be numbers, got {short(bad[0])}",
                field=f"levels.{name}",
            )
        if len(set(spec)) != len(spec):
            raise ConfigError(
                f"levels.{name}: values must be distinct, got {short(spec)}",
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

    @field_validator("dir")
    @classmethod
    def _not_a_system_folder(cls, value: str | None) -> str | None:
        reason = output_refusal(value) if value is not None else None
        if reason is not None:
            raise ValueError(reason)
        return value


class FidelityLevelConfig(Strict):
    """One rung of a multi-fidelity calibration (``calibration.fidelities``).

    ``overrides``: dotted workflow paths and values applied to the workflow for this
    rung's runs (``experiment.geometry.particles: 500`` applies to every experiment);
    ``cost``: the cost per run in any unit, the same for every rung; left out on any
    rung, every rung's cost is measured from its runs' engine logs (particle-steps).
    """

    name: Token
    overrides: dict[str, Any] = Field(default_factory=dict)
    cost: float | None = Field(None, gt=0)


class CalibrationConfig(Strict):
    """How ``demcal calibrate`` chooses parameter sets and judges them.

    ``factorial``: every combination of ``levels`` per free parameter (chapter §1.7.2).
    ``gsmc``: a Gaussian-process loop (chapter §1.9) with a Sobol start of ``initial``
    points (default: the power of two at or above 2 (d + 1)), ``batch`` proposals per
    round (default: the executor's workers), at most ``budget`` runs (a set run at
    ``repeats`` seeds is that many runs). Both:
    ``repeats`` engine seeds per parameter set, band widening by ``widen`` times the
    repeat spread, ``weights`` of the cumulative error, and ``unique_extent``, the
    largest share of a parameter's range the feasible region may span to be "unique".
    The region is where every measure's noise-free mean is inside its band with
    probability >= ``region_level``; GSMC stops once its answer's probability reaches
    ``confidence``, its measures are known to ``precision`` (posterior std of each
    measure's mean at the answer, as a share of the band's half-width) and the region has
    stopped moving (or on budget).

    ``fidelities`` (gsmc only): rungs cheapest first, the last the one the answer is for;
    many cheap runs steer a few faithful ones (multi-fidelity GSMC), ``budget_cost``
    (default: ``budget``) counts cost in runs of the last rung, and ``initial`` is the
    size of the cheapest rung's Sobol start.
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
    confidence: float = Field(0.9, gt=0, lt=1)
    precision: float = Field(0.25, gt=0)
    region_level: float = Field(0.5, gt=0, lt=1)
    fidelities: list[FidelityLevelConfig] = Field(default_factory=list)
    budget_cost: float | None = Field(None, gt=0)

    @model_validator(mode="after")
    def _fidelities(self) -> CalibrationConfig:
        if not self.fidelities:
            return self
        names = [f.name for f in self.fidelities]
        if self.method != "gsmc":
            raise ConfigError(
                f"calibration.fidelities: multi-fidelity needs method gsmc, got {self.method}",
                field="calibration.fidelities",
            )
        if len(names) < 2 or len(set(names)) != len(names):
            raise ConfigError(
                f"calibration.fidelities: at least two rungs with distinct names, got "
                f"{', '.join(names)}",
                field="calibration.fidelities",
            )
        return self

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
    ``repeats``: engine seeds a ``direct`` or ``validate`` stage runs each experiment on;
    the seed mean is judged (one run is a draw, not a value).
    """

    #: A token: the stage's folder is ``stages/<name>``.
    name: Token
    method: Literal["density", "direct", "factorial", "gsmc", "validate"]
    experiments: list[str] = Field(min_length=1)
    parameters: list[str] = Field(default_factory=list)
    assign: dict[str, str] = Field(default_factory=dict)
    calibration: dict[str, Any] = Field(default_factory=dict)
    max_runs: int = Field(4, ge=1, description="density solver runs at most")
    repeats: int = Field(1, ge=1, description="engine seeds per experiment (direct, validate)")


#: The knobs of the default fidelity ladders (orchestrator/fidelity/ladder.py builds them).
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

    #: A rung's name labels tables and charts; a knob names chart files
    #: (``measures_vs_<knob>.png``), so it is a token.
    name: Label
    knob: Token = "ladder"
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
            pairs[key] = parse_yaml(raw, f"override {key}")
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
