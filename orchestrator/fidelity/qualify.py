"""Qualifying a deck for calibration (issue 18): is its answer good to half a lab band?

A deck is *calibration grade* for a measure when, at the parameter sets a calibration
visits (the low and high friction corners of the workflow's box),

1. its seed scatter (sample standard deviation over >= 5 seeds) is at most half the
   measure's typical lab band (``LAB_BANDS``),
2. its deviation from the next more faithful deck, for every numerical knob (one rung
   each: ``next_rungs``), is at most half a band, and resolved by the seeds: a deviation
   below two standard errors is *unresolved* (it may be small by luck), unless its upper
   bound ``|dev| + 2 se`` already fits,
3. the measure answers to the parameters: its change between the low and high set is at
   least ``MIN_SENSITIVITY_BANDS`` bands (the chapter's Table 1.1 says which parameter a
   measure calibrates; a change smaller than that cannot pin a parameter at the band).

This module is pure: the lab bands, the rungs and sets to run, and the judgement of the
ledger rows. ``qualify_run`` runs them through the sweep and writes the report.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from orchestrator.errors import ConfigError
from orchestrator.experiments import get_experiment
from orchestrator.fidelity.judge import Difference, SeedValues, Spread
from orchestrator.fidelity.ladder import Rung
from orchestrator.measures.overlap import OVERLAP_WARNING_RATIO
from orchestrator.workflow.schema import Workflow


@dataclass(frozen=True)
class Band:
    """A typical lab band (half-width) of one measure: absolute in the measure's unit, or
    ``relative`` (a fraction of the measure's value)."""

    value: float
    relative: bool = False

    def at(self, mean: float) -> float:
        """The band in the measure's unit at a measured mean."""
        return self.value * abs(mean) if self.relative else self.value

    def shown(self) -> str:
        return f"+-{100 * self.value:g} %" if self.relative else f"+-{self.value:g}"


#: Where the bands come from: the tracker's issue 18 ("typical lab band"), which takes
#: them from the repeatability of the chapter's Table 1.2 bench tests (a heap angle read
#: to about a degree, a yield locus to 1-2 degrees, a weighed flow to a few percent).
BAND_SOURCE = (
    "issue 18, 'What to build' 1: typical lab bands of the Table 1.2 tests; compression "
    "stiffness and penetration force +-5 % (demcal's choice: the issue names none; a "
    "repeated oedometer or penetrometer test reads to a few per cent)"
)

#: Typical lab bands by measure (angles in degrees, as the measures report them).
LAB_BANDS: dict[str, Band] = {
    "aor_deg": Band(1.0),
    "aor_lower_deg": Band(1.0),
    "drained_aor_deg": Band(1.0),
    "dynamic_aor_deg": Band(1.0),
    "shear_angle_upper_deg": Band(1.0),
    "shear_angle_deg": Band(1.0),
    "internal_friction_angle_deg": Band(1.5),
    "residual_friction_angle_deg": Band(1.5),
    "wall_friction_angle_deg": Band(1.5),
    "mass_flow_rate_kg_s": Band(0.03, relative=True),
    "bulk_density_kg_m3": Band(0.01, relative=True),
    "restitution": Band(0.02),
    "bulk_stiffness_loading_pa": Band(0.05, relative=True),
    "bulk_stiffness_unloading_pa": Band(0.05, relative=True),
    "force_at_final_depth_n": Band(0.05, relative=True),
    "force_gradient_n_m": Band(0.05, relative=True),
}

#: Scatter and deviation may each be at most this fraction of the band.
BAND_FRACTION = 0.5
#: The change across the parameter range must be at least this many bands.
MIN_SENSITIVITY_BANDS = 4.0
#: A deviation counts as resolved by the seeds at this many standard errors.
RESOLVE_SE = 2.0
#: The least seeds a qualification may run (the issue's "at least 5").
MIN_SEEDS = 5

#: The numerical knobs, each one rung more faithful than the deck as given.
KNOBS = ("particles", "youngs_modulus", "timestep_fraction", "depth")
#: Knobs run only when asked: rig speeds are test conditions, settle is rarely a lever.
OPTIONAL_KNOBS = ("speed", "settle_velocity")
#: Step to the next more faithful rung: particles x2, stiffer x4 (5e6 -> 2e7 Pa, the
#: default ladder's next value), time step x0.5, rig speeds x0.5, settle velocity x0.4.
STEPS = {
    "particles": 2.0,
    "youngs_modulus": 4.0,
    "timestep_fraction": 0.5,
    "speed": 0.5,
    "settle_velocity": 0.4,
    "depth": 2.0,
}
#: The name of the deck as given, among the rungs.
AS_GIVEN = "as given"
#: The parameter sets a qualification knows.
SET_NAMES = ("low", "high", "given")


def choose_knobs(text: Sequence[str] | None) -> list[str]:
    """The knobs asked for (default ``KNOBS``), refused when unknown."""
    if not text:
        return list(KNOBS)
    allowed = (*KNOBS, *OPTIONAL_KNOBS)
    for knob in text:
        if knob not in allowed:
            raise ConfigError(
                f"--knobs: {knob!r} is not a knob; allowed: {', '.join(allowed)}", field="--knobs"
            )
    return list(dict.fromkeys(text))


def next_rungs(workflow: Workflow, label: str, knobs: Sequence[str]) -> list[Rung]:
    """One rung per knob, one step more faithful than ``label`` as the workflow gives it;
    a knob the experiment has nothing for (no ``particles`` field, not a plane test, no
    rig speed) is left out, and so is Young's modulus when the workflow calibrates it (a
    confined compression's stiffness answers to it: the response, not an error)."""
    config = workflow.experiment(label)
    experiment = get_experiment(config.kind)
    geometry = experiment.Geometry.model_validate(config.geometry)
    fields = type(geometry).model_fields
    fidelity = workflow.fidelity_for(config)
    rungs = []
    for knob in knobs:
        step = STEPS[knob]
        overrides: dict[str, Any]
        if knob == "particles":
            if "particles" not in fields:
                continue
            value = max(1, round(step * geometry.particles))
            overrides = {"experiment.geometry.particles": value}
        elif knob == "youngs_modulus":
            if "youngs_modulus" in workflow.parameters:
                continue
            value = step * workflow.material.youngs_modulus
            overrides = {"material.youngs_modulus": value}
        elif knob in ("timestep_fraction", "settle_velocity"):
            value = step * getattr(fidelity, knob)
            overrides = {f"experiment.fidelity.{knob}": value}
        elif knob == "depth":
            if not experiment.takes_periodic_depth:
                continue
            if not fidelity.periodic_depth:
                value, overrides = 1.0, {"experiment.fidelity.periodic_depth": True}
            else:
                depth = geometry.depth or 15 * 2 * workflow.material.max_radius
                value = step * depth
                overrides = {"experiment.geometry.depth": value}
        else:  # speed
            speeds = [n for n in fields if n.endswith("_speed") and getattr(geometry, n)]
            if not speeds:
                continue
            value = step * getattr(geometry, speeds[0])
            overrides = {f"experiment.geometry.{n}": step * getattr(geometry, n) for n in speeds}
        name = (
            "periodic_depth" if overrides == {"experiment.fidelity.periodic_depth": True} else None
        )
        rungs.append(Rung(name or f"{knob}={value:g}", knob, overrides, float(value), True))
    return rungs


def parameter_sets(workflow: Workflow, names: Sequence[str]) -> dict[str, dict[str, float]]:
    """The named sets: ``low``/``high`` put every free friction parameter (every free
    parameter when none is a friction) at its range's end, the rest at the workflow's
    value; ``given`` is the workflow as it is."""
    unknown = [n for n in names if n not in SET_NAMES]
    if unknown or not names:
        raise ConfigError(
            f"--sets: {','.join(unknown) or '(none)'} is not a set; allowed: "
            f"{', '.join(SET_NAMES)} (e.g. low,high)",
            field="--sets",
        )
    ranged = workflow.parameters
    if any(n in ("low", "high") for n in names) and not ranged:
        raise ConfigError(
            "--sets: low and high are the corners of the workflow's parameters box, and "
            "this workflow has none; add parameters: {sliding_friction: {low: .., high: ..}} "
            "or use --sets given",
            field="--sets",
        )
    free = [p for p in ranged if "friction" in p] or list(ranged)
    sets: dict[str, dict[str, float]] = {}
    for name in dict.fromkeys(names):
        if name == "given":
            sets[name] = {}
        else:
            sets[name] = {p: float(getattr(ranged[p], name)) for p in free}
    return sets


@dataclass(frozen=True)
class DeviationCheck:
    """The deck as given against one more faithful rung, at one set: the deck's mean minus
    the rung's (the error a calibration on the deck makes), with its standard error from
    the seeds, against half the band."""

    knob: str
    rung: str
    set: str
    deviation: float
    se: float
    limit: float
    complete: int

    @property
    def status(self) -> str:
        """``pass``, ``fail``, ``unresolved`` (|dev| < 2 se and the bound does not fit) or
        ``missing`` (not measured)."""
        if not (math.isfinite(self.deviation) and math.isfinite(self.se)):
            return "missing"
        size = abs(self.deviation)
        if size + RESOLVE_SE * self.se <= self.limit:
            return "pass"
        if size < RESOLVE_SE * self.se:
            return "unresolved"
        return "pass" if size <= self.limit else "fail"

    @property
    def seeds_to_resolve(self) -> int | None:
        """When unresolved, the seeds per deck (se ~ 1 / sqrt(n)) at which 2 se falls to
        |dev| (resolved from zero) or to the room under half a band (bounded inside),
        whichever comes first, if the deviation stays as measured."""
        if self.status != "unresolved" or self.complete < 2:
            return None
        size = abs(self.deviation)
        target = max(size, self.limit - size) / RESOLVE_SE
        return math.ceil(self.complete * (self.se / target) ** 2) if target > 0 else None

    def shown(self) -> str:
        return f"{self.deviation:+.3g} +- {self.se:.2g}"


@dataclass
class MeasureVerdict:
    """One measure's qualification: band, seed scatter per set, deviations per rung and
    set, the change across the range, and the verdict with the reasons it fails."""

    measure: str
    band: Band
    #: set -> the band in the measure's unit (at that set's mean as given)
    band_at: dict[str, float]
    #: set -> mean and seed spread of the deck as given
    spread: dict[str, Spread]
    checks: list[DeviationCheck]
    #: high minus low (as given), its standard error and its size in bands
    change: float = math.nan
    change_se: float = math.nan
    change_bands: float = math.nan
    reasons: list[str] = field(default_factory=list)
    verdict: str = "incomplete"

    @property
    def seed_std(self) -> float:
        """The largest seed spread over the sets."""
        stds = [s.std for s in self.spread.values() if math.isfinite(s.std)]
        return max(stds) if stds else math.nan

    def to_json(self) -> dict[str, Any]:
        return {
            "measure": self.measure,
            "band": self.band.shown(),
            "band_at": self.band_at,
            "mean": {s: v.mean for s, v in self.spread.items()},
            "seed_std": {s: v.std for s, v in self.spread.items()},
            "deviations": [
                {
                    "knob": c.knob,
                    "rung": c.rung,
                    "set": c.set,
                    "deviation": c.deviation,
                    "se": c.se,
                    "limit": c.limit,
                    "status": c.status,
                    "seeds_to_resolve": c.seeds_to_resolve,
                }
                for c in self.checks
            ],
            "change": self.change,
            "change_se": self.change_se,
            "change_bands": self.change_bands,
            "verdict": self.verdict,
            "reasons": self.reasons,
        }


def judge_measure(
    measure: str,
    band: Band,
    values: Mapping[tuple[str, str], SeedValues],
    rungs: Sequence[Rung],
    sets: Sequence[str],
    seeds: int,
) -> MeasureVerdict:
    """The verdict of one measure from every (set, rung) -> seed values (module
    docstring); ``incomplete`` when a deck as given lacks seeds or a rung was not run."""
    given = {s: numbers(values[(s, AS_GIVEN)], measure) for s in sets}
    spread = {s: Spread.of(v) for s, v in given.items()}
    band_at = {s: band.at(spread[s].mean) for s in sets}
    checks = []
    for rung in rungs:
        for s in sets:
            faithful = numbers(values[(s, rung.name)], measure)
            if faithful and given[s]:
                d = Difference.of(given[s], faithful)
                deviation, se = d.deviation, d.se
            else:
                deviation = se = math.nan
            checks.append(
                DeviationCheck(
                    rung.knob,
                    rung.name,
                    s,
                    deviation,
                    se,
                    BAND_FRACTION * band_at[s],
                    len(faithful),
                )
            )
    verdict = MeasureVerdict(measure, band, band_at, spread, checks)
    reasons, missing = [], []
    for s in sets:
        for deck in [AS_GIVEN, *(r.name for r in rungs)]:
            reasons += _run_problems(measure, deck, s, values[(s, deck)], seeds)
    for s in sets:
        n = len(given[s])
        if _ran(values[(s, AS_GIVEN)]) < seeds:
            missing.append(f"{s}: {n}/{seeds} seeds of the deck as given")
            continue
        limit = BAND_FRACTION * band_at[s]
        std = spread[s].std
        if n >= 2 and std > limit:
            reasons.append(f"seed std at {s} {std:.3g} > {limit:.3g} (x{std / limit:.2g})")
    for c in checks:
        status = c.status
        ran = values[(c.set, c.rung)]
        if _ran(ran) < seeds:
            missing.append(f"{c.rung} at {c.set}: {c.complete}/{seeds} seeds")
        elif status == "missing" or c.complete < seeds:
            continue  # said by _run_problems
        elif status == "fail":
            reasons.append(
                f"deviation {c.rung} at {c.set} {c.shown()} > {c.limit:.3g} "
                f"(by {abs(c.deviation) - c.limit:.3g})"
            )
        elif status == "unresolved":
            more = c.seeds_to_resolve
            reasons.append(
                f"deviation {c.rung} at {c.set} {c.shown()} unresolved (|dev| < 2 se"
                + (f"; ~{more} seeds would resolve it)" if more else ")")
            )
    if "low" in sets and "high" in sets and all(len(given[s]) >= 2 for s in ("low", "high")):
        low, high = given["low"], given["high"]
        d = Difference.of(high, low)
        unit = band.at(0.5 * (spread["low"].mean + spread["high"].mean))
        verdict.change, verdict.change_se = d.deviation, d.se
        verdict.change_bands = abs(d.deviation) / unit if unit > 0 else math.nan
        if not verdict.change_bands >= MIN_SENSITIVITY_BANDS:
            reasons.append(
                f"sensitivity {verdict.change_bands:.2g} bands < {MIN_SENSITIVITY_BANDS:g} "
                f"(change low -> high {d.deviation:+.3g} +- {d.se:.2g})"
            )
    elif not missing:
        reasons.append("sensitivity not measured (needs the low and high sets)")
    verdict.reasons = reasons + [f"missing: {m}" for m in missing]
    if reasons:
        verdict.verdict = "does not qualify"
    elif missing:
        verdict.verdict = "incomplete"
    else:
        verdict.verdict = "qualifies"
    return verdict


def numbers(ran: SeedValues, measure: str) -> list[float]:
    """The finite values of a measure (a heap that did not form reads NaN: no number)."""
    return [
        float(v)
        for v in ran.measures.get(measure, [])
        if not isinstance(v, bool) and math.isfinite(v)
    ]


#: Ledger statuses of runs not (or not yet wholly) made: missing, not failed.
NOT_RUN = ("pending", "running", "interrupted")


def _ran(ran: SeedValues) -> int:
    """Runs made: complete or failed."""
    return ran.complete + sum(n for k, n in ran.failures.items() if k not in NOT_RUN)


def _run_problems(measure: str, deck: str, set_name: str, ran: SeedValues, seeds: int):
    """Why a deck's runs at a set cannot count: failures, or complete runs that gave no
    number for the measure (a heap that did not form, a bed that did not flow); runs
    not yet made are not a problem here but missing."""
    problems = []
    failed = {k: n for k, n in ran.failures.items() if k not in NOT_RUN}
    if failed:
        shown = ", ".join(f"{k} x{n}" for k, n in sorted(failed.items()))
        problems.append(f"{deck} at {set_name}: runs failed ({shown})")
    found = len(numbers(ran, measure))
    if ran.complete and found < ran.complete:
        problems.append(
            f"{deck} at {set_name}: {ran.complete - found} of {ran.complete} complete runs "
            "gave no number"
        )
    return problems


@dataclass(frozen=True)
class DeckCost:
    """What one deck (rung) cost at one set: mean particle-steps and wall time, and the
    warnings its runs raised, counted."""

    rung: str
    knob: str
    set: str
    complete: int
    failures: str
    particle_steps: float
    wall_time_s: float
    max_overlap_ratio: float
    warnings: dict[str, int]

    @property
    def overlap_too_large(self) -> bool:
        return math.isfinite(self.max_overlap_ratio) and (
            self.max_overlap_ratio > OVERLAP_WARNING_RATIO
        )


def deck_cost(rung: str, knob: str, set_name: str, values: SeedValues, warnings) -> DeckCost:
    overlaps = [v for v in values.measures.get("max_overlap_ratio", []) if math.isfinite(v)]
    return DeckCost(
        rung,
        knob,
        set_name,
        values.complete,
        values.failure_text,
        Spread.of(values.particle_steps).mean,
        Spread.of(values.wall_time_s).mean,
        max(overlaps) if overlaps else math.nan,
        dict(warnings),
    )


def judged_measures(kind: str) -> list[str]:
    """The experiment's measures that have a lab band (the ones a verdict is given for)."""
    return [m for m in get_experiment(kind).measures if m in LAB_BANDS]
