"""Does a cheap rung follow the faithful one across the parameter box (issue 17)?

Multi-fidelity GSMC (calibrate/gsmc_mf.py) learns the faithful surface as ``rho`` x the
cheap surface plus a discrepancy, so a cheap rung helps only when its response to the
parameters has the faithful response's direction and roughly its size; being close at
one parameter set says nothing about that. Per rung and targeted measure this module
compares the change from the ``low`` to the ``high`` set, Δ = mean(high) − mean(low),
of the rung with that of its knob's most faithful (reference) rung, each with its
standard error from the seeds, and their scale rho = Δ_rung / Δ_ref. It then picks the
fidelities block: the cheapest rung that follows on every targeted measure, and the
deck the answer is for. Pure: no runs, no files.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from orchestrator.fidelity.judge import Difference, SeedValues, Spread
from orchestrator.fidelity.ladder import Rung
from orchestrator.fidelity.qualify import numbers
from orchestrator.fidelity.recommend import LadderJudgement
from orchestrator.measures.overlap import OVERLAP_WARNING_RATIO

#: A change counts as resolved when it exceeds this many of its standard errors: below
#: that, seed noise alone could have made it (about 5 % chance at 2 se), and a rung
#: whose change is noise cannot be said to follow, nor a reference that has none be
#: followed.
RESOLVE_SE = 2.0
#: The least and largest scale rho = Δ_rung / Δ_ref that counts as following. Within a
#: factor of two the co-kriging's learned rho carries the cheap surface over; beyond
#: it the cheap rung's shape is mostly discrepancy, which the few faithful runs must then
#: learn alone, and the cheap runs buy little.
RHO_MIN = 0.5
RHO_MAX = 2.0
#: The two parameter sets the change is taken between (qualify.parameter_sets' names).
LOW, HIGH = "low", "high"

#: Verdicts of one measure: only ``follows`` passes; ``unresolved`` (the rung's change)
#: and ``reference unresolved`` say more seeds or a wider box are needed, not a failure.
FOLLOWS = "follows"
WRONG_SIGN = "wrong sign"
OUT_OF_SCALE = "rho out of range"
UNRESOLVED = "unresolved"
REFERENCE_UNRESOLVED = "reference unresolved"
MISSING = "missing"


@dataclass(frozen=True)
class Change:
    """A measure's change from the low to the high set, with its standard error."""

    delta: float
    se: float

    @classmethod
    def of(cls, low: Sequence[float], high: Sequence[float]) -> Change:
        """From the seeds' values at each set; se is NaN with fewer than two seeds at a set."""
        if not low or not high:
            return cls(math.nan, math.nan)
        difference = Difference.of(high, low)
        return cls(difference.deviation, difference.se)

    @property
    def resolved(self) -> bool:
        """|Δ| > ``RESOLVE_SE`` standard errors (never with an unknown standard error)."""
        return math.isfinite(self.se) and abs(self.delta) > RESOLVE_SE * self.se

    def shown(self) -> str:
        if not math.isfinite(self.delta):
            return "-"
        se = f"{self.se:.2g}" if math.isfinite(self.se) else "?"
        return f"{self.delta:+.3g} ± {se}"


@dataclass(frozen=True)
class Following:
    """One measure of one rung against its reference: both changes, rho and the verdict."""

    measure: str
    rung: Change
    reference: Change

    @property
    def rho(self) -> float:
        if not (math.isfinite(self.rung.delta) and math.isfinite(self.reference.delta)):
            return math.nan
        return self.rung.delta / self.reference.delta if self.reference.delta else math.nan

    @property
    def status(self) -> str:
        """One of the verdicts above, checked in the order they are listed there."""
        if not (math.isfinite(self.rung.delta) and math.isfinite(self.reference.delta)):
            return MISSING
        if not self.reference.resolved:
            return REFERENCE_UNRESOLVED
        if not self.rung.resolved:
            return UNRESOLVED
        if self.rho <= 0:
            return WRONG_SIGN
        if not RHO_MIN <= self.rho <= RHO_MAX:
            return OUT_OF_SCALE
        return FOLLOWS

    @property
    def follows(self) -> str:
        """``yes``, ``no`` or ``unresolved`` (seeds too few to tell, or nothing measured)."""
        status = self.status
        if status == FOLLOWS:
            return "yes"
        return "no" if status in (WRONG_SIGN, OUT_OF_SCALE) else "unresolved"

    def shown(self) -> str:
        """Why it does not follow, in a few words, for a message."""
        rho = f"rho {self.rho:.2g}" if math.isfinite(self.rho) else "rho -"
        return (
            f"{self.measure}: {self.status} (Δ {self.rung.shown()} against the reference's "
            f"{self.reference.shown()}, {rho})"
        )

    def to_json(self) -> dict[str, Any]:
        return {
            "measure": self.measure,
            "delta": self.rung.delta,
            "delta_se": self.rung.se,
            "reference_delta": self.reference.delta,
            "reference_delta_se": self.reference.se,
            "rho": self.rho,
            "status": self.status,
            "follows": self.follows,
        }


def following(
    measure: str,
    low: SeedValues,
    high: SeedValues,
    reference_low: SeedValues,
    reference_high: SeedValues,
) -> Following:
    """How one rung's change of ``measure`` across the sets follows the reference's."""
    return Following(
        measure,
        Change.of(numbers(low, measure), numbers(high, measure)),
        Change.of(numbers(reference_low, measure), numbers(reference_high, measure)),
    )


@dataclass(frozen=True)
class RungCorrelation:
    """One rung across the sets: whether every seed ran at every set, its mean
    particle-steps over the sets, and per targeted measure how it follows its reference."""

    rung: str
    knob: str
    reference: str
    overrides: dict[str, Any]
    complete: bool
    overlap_too_large: bool
    particle_steps: float
    measures: dict[str, Following]

    @property
    def is_reference(self) -> bool:
        return self.rung == self.reference

    @property
    def follows(self) -> bool:
        return bool(self.measures) and all(f.status == FOLLOWS for f in self.measures.values())

    def to_json(self) -> dict[str, Any]:
        return {
            "rung": self.rung,
            "knob": self.knob,
            "reference": self.reference,
            "complete": self.complete,
            "overlap_too_large": self.overlap_too_large,
            "particle_steps": self.particle_steps,
            "follows": self.follows,
            "measures": {m: f.to_json() for m, f in self.measures.items()},
        }


def correlate(
    rungs: Sequence[Rung],
    values: Mapping[tuple[str, str], SeedValues],
    references: Mapping[str, str],
    measures: Sequence[str],
    seeds: int,
) -> list[RungCorrelation]:
    """Every rung against its knob's reference (``references``: knob -> rung name), from
    (set, rung) -> seed values at the ``LOW`` and ``HIGH`` sets (and any others, which
    count for completeness and cost only)."""
    sets = sorted({s for s, _ in values})
    out = []
    for rung in rungs:
        reference = references[rung.knob]
        ran = [values[(s, rung.name)] for s in sets]
        steps = [Spread.of(v.particle_steps).mean for v in ran]
        overlaps = [x for v in ran for x in numbers(v, "max_overlap_ratio")]
        out.append(
            RungCorrelation(
                rung=rung.name,
                knob=rung.knob,
                reference=reference,
                overrides=dict(rung.overrides),
                complete=seeds > 0 and all(v.complete == seeds for v in ran),
                overlap_too_large=bool(overlaps) and max(overlaps) > OVERLAP_WARNING_RATIO,
                particle_steps=sum(steps) / len(steps) if steps else math.nan,
                measures={
                    m: following(
                        m,
                        values[(LOW, rung.name)],
                        values[(HIGH, rung.name)],
                        values[(LOW, reference)],
                        values[(HIGH, reference)],
                    )
                    for m in measures
                },
            )
        )
    return out


def level_name(rung: str) -> str:
    """A rung's name as a ``calibration.fidelities`` name (a token): every character a
    token may not hold becomes ``_`` (``youngs_modulus=1e+08`` -> ``youngs_modulus_1e_08``)."""
    name = re.sub(r"[^A-Za-z0-9_.-]", "_", rung).lstrip(".")
    return name or "rung"


@dataclass(frozen=True)
class Level:
    """One entry of ``calibration.fidelities``: its name, overrides and the rung it is."""

    name: str
    overrides: dict[str, Any]
    rung: str | None
    particle_steps: float

    def to_yaml(self) -> dict[str, Any]:
        return {"name": self.name, "overrides": dict(self.overrides)}


@dataclass
class FidelitiesChoice:
    """The recommended fidelities block (cheap, faithful), or None and why not."""

    cheap: Level | None
    faithful: Level
    reason: str = ""
    notes: list[str] = field(default_factory=list)
    #: The faithful level is the knob's reference rung (the deck as given was rejected).
    faithful_is_reference: bool = False

    @property
    def levels(self) -> list[Level] | None:
        return None if self.cheap is None else [self.cheap, self.faithful]

    def to_json(self) -> dict[str, Any]:
        return {
            "fidelities": [lv.to_yaml() for lv in self.levels] if self.levels else None,
            "cheap_rung": self.cheap.rung if self.cheap else None,
            "faithful_rung": self.faithful.rung,
            "cheap_particle_steps": self.cheap.particle_steps if self.cheap else None,
            "faithful_particle_steps": self.faithful.particle_steps,
            "faithful_is_reference": self.faithful_is_reference,
            "reason": self.reason,
            "notes": list(self.notes),
        }


#: The level name of the deck as given when no rung of the knob is it.
AS_GIVEN_LEVEL = "as_given"


def choose_fidelities(
    correlations: Sequence[RungCorrelation],
    *,
    as_given: Mapping[str, str],
    rejected: Mapping[str, str],
) -> FidelitiesChoice:
    """The cheap level (the cheapest rung, by mean particle-steps, that follows its
    reference on every targeted measure, ran every seed at every set without too large an
    overlap, and is cheaper than the faithful level) and the faithful level (the deck as
    given, i.e. the knob's as-given rung, unless the ladder rejected that rung against
    the reference: then the reference rung).

    ``as_given``: knob -> its rung that is the workflow as given; ``rejected``: knob ->
    why the ladder rejected its as-given rung."""
    by_name = {c.rung: c for c in correlations}

    def faithful_of(knob: str) -> Level:
        reference = next(c for c in correlations if c.knob == knob and c.is_reference)
        if knob in rejected:
            chosen = reference
        elif as_given.get(knob) is not None:
            chosen = by_name[as_given[knob]]
        else:
            return Level(AS_GIVEN_LEVEL, {}, None, reference.particle_steps)
        return Level(level_name(chosen.rung), chosen.overrides, chosen.rung, chosen.particle_steps)

    candidates = []
    failed = []
    for c in correlations:
        faithful = faithful_of(c.knob)
        if c.is_reference or c.rung == faithful.rung:
            continue
        if not c.complete or c.overlap_too_large:
            why = "not every seed complete at every set" if not c.complete else "overlap too large"
            failed.append(f"{c.rung}: {why}")
            continue
        if not c.follows:
            bad = [f.shown() for f in c.measures.values() if f.status != FOLLOWS]
            failed.append(f"{c.rung}: " + ("; ".join(bad) or "no targeted measure"))
            continue
        if not c.particle_steps < faithful.particle_steps:
            failed.append(
                f"{c.rung}: follows, but not cheaper than {faithful.rung or AS_GIVEN_LEVEL} "
                f"({c.particle_steps:.3g} against {faithful.particle_steps:.3g} particle-steps)"
            )
            continue
        candidates.append(c)
    notes = [f"{knob}: the deck as given was rejected ({why})" for knob, why in rejected.items()]
    if not candidates:
        knob = correlations[0].knob if correlations else ""
        return FidelitiesChoice(
            None,
            faithful_of(knob) if correlations else Level(AS_GIVEN_LEVEL, {}, None, math.nan),
            reason="no rung is both cheaper and following its reference on every targeted "
            "measure: " + " | ".join(failed),
            notes=notes,
        )
    best = min(candidates, key=lambda c: c.particle_steps)
    faithful = faithful_of(best.knob)
    cheap = Level(level_name(best.rung), best.overrides, best.rung, best.particle_steps)
    if cheap.name == faithful.name:
        cheap = Level(f"{cheap.name}_cheap", cheap.overrides, cheap.rung, cheap.particle_steps)
    if faithful.rung is None:
        notes.append(
            f"{best.knob}: no rung is the deck as given, so the ladder did not judge it and "
            "its cost is taken as the most faithful rung's"
        )
    return FidelitiesChoice(
        cheap, faithful, notes=notes, faithful_is_reference=best.knob in rejected
    )


def as_given_verdicts(
    judgements: Mapping[str, LadderJudgement],
) -> tuple[dict[str, str], dict[str, str]]:
    """From the ladder's one-set judgement at each set: knob -> its rung that is the deck
    as given, and knob -> why that rung was rejected against the reference (not
    acceptable at some set: a judged measure out of tolerance, failed runs, overlap)."""
    as_given: dict[str, str] = {}
    rejected: dict[str, str] = {}
    for set_name, judgement in judgements.items():
        for s in judgement.summaries:
            if not s.as_given or as_given.setdefault(s.knob, s.rung) != s.rung:
                continue
            if s.acceptable or s.knob in rejected:
                continue
            out = [d.shown() for m in judgement.judgements if (d := s.measures[m]).within is False]
            if s.complete < s.seeds:
                out.append(f"{s.complete}/{s.seeds} complete")
            if s.overlap_too_large:
                out.append("overlap too large")
            rejected[s.knob] = f"{s.rung} at {set_name}: " + ("; ".join(out) or "not acceptable")
    return as_given, rejected
