"""Speed against accuracy: run a ladder of fidelities and pick the cheapest that answers.

DEM practice makes calibration affordable by modelling less: fewer particles, softer
particles, a longer time step, a looser settle criterion, a faster rig (chapter §1.5.2,
§1.5.5, Table 1.1). Each reduction costs accuracy somewhere, so demcal measures the
trade instead of guessing it (issue 8). A *rung* is a set of overrides by dotted path on
the workflow (``experiments.0.geometry.particles=300``); every rung runs with several
seeds through the sweep machinery (so runs are cached in the ledger), and is compared
with the most faithful rung of its *knob*. The recommendation is, per knob, the cheapest
rung (mean wall time) whose every judged measure lies within its tolerance of the most
faithful rung, with all seeds complete and no ``overlap_too_large``.

Default ladders, used when the workflow has no ``fidelity_ladder.rungs`` (one knob at a
time, everything else as the workflow gives it):

=================  ==========================================================  =========
knob               rungs                                                       faithful
=================  ==========================================================  =========
particles          0.5, 1, 2 x the experiment's ``geometry.particles`` (its    2 x
                   workflow value, else the geometry default); only for
                   experiments whose geometry has a ``particles`` field
youngs_modulus     5e6, 2e7, 1e8 Pa (5e6 is the engine's minimum)              1e8
timestep_fraction  0.1, 0.2, 0.3 of the Rayleigh time                          0.1
settle_velocity    0.002, 0.005, 0.02 m/s (RMS translational)                  0.002
speed              0.5, 1, 2 x every geometry field named ``*_speed``          0.5 x
                   (lift, piston, shear speeds), scaled together
coarse_graining    ``fidelity.particle_scale`` coarse graining by 1, 1.3, 1.6  1
                   (radii x factor, rig kept: 1, 0.46, 0.24 x the particles)
=================  ==========================================================  =========

With two knobs or more, the per-knob recommendations together are then *run* as one
more rung, ``combined``,
beside the workflow as given: its measured cost ratio, and its deviation from the most
faithful rungs (its measured offset from the workflow as given plus the as-given rung's
deviation in each knob), judged like a rung's. The knobs' interactions are thus measured,
not assumed away.

Judged measures and their tolerances (the largest acceptable deviation from the most
faithful rung, in the measure's unit): ``fidelity_ladder.tolerance`` first (``null``:
report only), else the target's error, else for a boolean measure (``heap_formed``,
``flowed``) exact agreement of the share of seeds where it holds. When that judges no
float measure (no targets, no tolerances), every float measure is judged at
``relative_tolerance`` (default 5 %) of the most faithful rung's mean. Counts and the
generic ``max_overlap_ratio`` are reported, never judged (an overlap above 5 % of the
radius makes a rung ineligible instead).
"""

from __future__ import annotations

import itertools
import json
import logging
import math
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml

from orchestrator.errors import ConfigError, ReadError
from orchestrator.experiments import get_experiment
from orchestrator.experiments.base import GENERIC_MEASURES
from orchestrator.io.enginelog import read_particle_steps
from orchestrator.layout import FIDELITY_DIR, FIDELITY_SUMMARY, FIDELITY_TABLE, LOG_NAME
from orchestrator.measures.overlap import OVERLAP_WARNING_RATIO
from orchestrator.workflow.configs import FidelityLadderConfig
from orchestrator.workflow.load import load_workflow
from orchestrator.workflow.overrides import apply_override, override_item
from orchestrator.workflow.schema import Workflow

if TYPE_CHECKING:
    import pandas as pd

    from orchestrator.sweep.launcher import Progress

log = logging.getLogger(__name__)

#: Sections a rung's workflow does not need: it runs one experiment at given values.
DROPPED_SECTIONS = ("design", "calibration", "stages", "fidelity_ladder")

#: Default ladders: knob -> (values, or factors of the workflow's value for particles and
#: speed; which end is the most faithful).
DEFAULT_LADDERS: dict[str, tuple[tuple[float, ...], str]] = {
    "particles": ((0.5, 1.0, 2.0), "max"),
    "youngs_modulus": ((5.0e6, 2.0e7, 1.0e8), "max"),
    "timestep_fraction": ((0.1, 0.2, 0.3), "min"),
    "settle_velocity": ((0.002, 0.005, 0.02), "min"),
    "speed": ((0.5, 1.0, 2.0), "min"),
    "coarse_graining": ((1.0, 1.3, 1.6), "min"),
}
#: The rung that runs every knob's recommendation together.
COMBINED = "combined"


@dataclass(frozen=True)
class Rung:
    """One fidelity: overrides by dotted path, in the knob it belongs to."""

    name: str
    knob: str
    overrides: dict[str, Any]
    #: The knob's value at this rung, for charts (None: the rung has no single value).
    value: float | None = None
    reference: bool = False

    def items(self, experiment_index: int) -> list[str]:
        """The overrides as ``path=value`` strings for ``apply_override``."""
        return [override_item(p, v, experiment_index) for p, v in self.overrides.items()]


@dataclass
class LadderReport:
    """What a ladder measured and what it recommends."""

    workflow: str
    experiment: str
    kind: str
    seeds: int
    out_dir: Path
    table: pd.DataFrame
    judged: dict[str, dict[str, Any]]
    knobs: dict[str, dict[str, Any]]
    combined: dict[str, Any]
    #: measure -> bool, count or float
    kinds: dict[str, str] = field(default_factory=dict)
    #: rung -> its run directories (relative to ``out_dir``)
    runs: dict[str, list[str]] = field(default_factory=dict)
    files: list[Path] = field(default_factory=list)
    stopped: bool = False

    @property
    def report_dir(self) -> Path:
        return self.out_dir / FIDELITY_DIR / self.experiment

    @property
    def recommended_overrides(self) -> dict[str, Any]:
        return dict(self.combined.get("overrides", {}))

    def to_json(self) -> dict[str, Any]:
        return _plain(
            {
                "workflow": self.workflow,
                "experiment": self.experiment,
                "kind": self.kind,
                "seeds": self.seeds,
                "out_dir": str(self.out_dir),
                "judged": self.judged,
                "knobs": self.knobs,
                "combined": self.combined,
                "runs": self.runs,
                "stopped": self.stopped,
                "files": [str(p) for p in self.files],
            }
        )

    def describe(self) -> str:
        """The recommendation in a few lines, for the terminal."""
        lines = [f"fidelity ladder of {self.experiment} ({self.kind}), {self.seeds} seed(s):"]
        judged = [
            f"{m} within {j['tolerance']:.3g} ({j['source']})"
            if j["tolerance"] is not None
            else f"{m} within {100 * j['relative']:g} % ({j['source']})"
            for m, j in self.judged.items()
        ]
        lines.append(f"  judged: {', '.join(judged) or 'nothing'}")
        for knob, k in self.knobs.items():
            head = (
                f"  {knob}: most faithful {k['reference']} ({_seconds(k['reference_runtime_s'])})"
            )
            if k["recommended"] is None:
                lines.append(f"{head}; no recommendation: {k['reason']}")
            elif k["recommended"] == k["reference"]:
                lines.append(f"{head}; recommended: the most faithful rung itself")
            else:
                lines.append(
                    f"{head}; recommended {k['recommended']} "
                    f"({_seconds(k['recommended_runtime_s'])}, {k['speedup']:.2g}x faster; "
                    f"measured wall times {k['wall_time_ratio']:.2g}x)"
                )
            lines.extend(f"    note: {note}" for note in k["notes"])
        c = self.combined
        if c.get("overrides"):
            shown = ", ".join(
                f"{p}={v:g}" if isinstance(v, float) else f"{p}={v}"
                for p, v in c["overrides"].items()
            )
            lines.append(f"  recommended overrides: {shown}")
        speedup = c.get("estimated_speedup")
        if speedup is not None:
            ratio = f"{speedup:.2g}x faster" if speedup >= 1 else f"{1 / speedup:.2g}x slower"
            lines.append(
                f"  combination: ~{ratio} than the workflow as given "
                "(estimated from the rungs, knobs taken as independent)"
            )
        measured = c.get("measured")
        if measured:
            ratio = measured["speedup"]
            cost = measured["ranked_by"].replace("_", " ")
            cheaper = f"{ratio:.2g}x less" if ratio >= 1 else f"{1 / ratio:.2g}x more"
            if measured["most_faithful"]:
                verdict = "every knob's most faithful rung: the most faithful scene itself"
            elif measured["acceptable"]:
                verdict = "every judged measure within tolerance"
            else:
                verdict = "NOT within tolerance: apply knob by knob instead"
            lines.append(
                f"  combination run ({measured['complete']}/{measured['seeds']} complete): "
                f"{cheaper} {cost} than the workflow as given; {verdict}"
            )
            for m, v in measured["measures"].items():
                tol = "n/a" if v["tolerance"] is None else f"{v['tolerance']:.3g}"
                lines.append(
                    f"    {m}: {v['mean']:.4g}; the workflow as given differs by "
                    f"{0.0 - v['offset_from_as_given']:+.3g} +- {v['offset_se']:.2g}"
                    + (
                        f" (the knobs one by one add up to {v['knobs_added'] + 0.0:+.3g})"
                        if measured["most_faithful"]
                        else f"; {v['deviation']:+.3g} +- {v['deviation_se']:.2g} from the "
                        f"most faithful rungs (tolerance {tol})"
                    )
                )
            lines.extend(f"    note: {note}" for note in measured["notes"])
        lines.extend(f"  note: {note}" for note in c.get("notes", []))
        if self.files:
            lines.append(f"  report: {self.report_dir}")
        return "\n".join(lines)


# --- the ladder ----------------------------------------------------------------------------


def choose_experiment(workflow: Workflow, experiment: str | None = None) -> str:
    """The label the ladder runs: the argument, else the ladder's, else the only one."""
    ladder = workflow.fidelity_ladder
    label = experiment or (ladder.experiment if ladder is not None else None)
    if label is not None:
        return workflow.experiment(label).label
    if len(workflow.experiments) == 1:
        return workflow.experiments[0].label
    raise ConfigError(
        "--experiment: this workflow has several experiments "
        f"({', '.join(e.label for e in workflow.experiments)}); name the one to ladder",
        field="--experiment",
    )


def ladder_config(workflow: Workflow) -> FidelityLadderConfig:
    return workflow.fidelity_ladder or FidelityLadderConfig()


def ladder_rungs(workflow: Workflow, label: str) -> list[Rung]:
    """The workflow's explicit rungs, or the default ladders of its knobs."""
    config = ladder_config(workflow)
    if config.rungs is None:
        return default_rungs(workflow, label, config.knobs)
    varying = _varying_paths(config.rungs)
    return [
        Rung(
            r.name,
            r.knob,
            dict(r.overrides),
            _single_value({p: v for p, v in r.overrides.items() if p in varying[r.knob]}),
            r.reference,
        )
        for r in config.rungs
    ]


def _varying_paths(rungs) -> dict[str, set[str]]:
    """knob -> the override paths whose value differs between the knob's rungs (the
    knob's own setting; the others are held fixed)."""
    values: dict[str, dict[str, list]] = {}
    for r in rungs:
        for path in r.overrides:
            values.setdefault(r.knob, {}).setdefault(path, [])
    for r in rungs:
        for path, seen in values[r.knob].items():
            seen.append(json.dumps(r.overrides.get(path)))
    return {
        knob: {p for p, seen in paths.items() if len(set(seen)) > 1}
        for knob, paths in values.items()
    }


def default_rungs(workflow: Workflow, label: str, knobs: list[str] | None = None) -> list[Rung]:
    """The default ladder of each knob (module docstring) that applies to ``label``;
    without ``knobs``, the knobs that do not apply are left out."""
    config = workflow.experiment(label)
    geometry = get_experiment(config.kind).Geometry.model_validate(config.geometry)
    rungs: list[Rung] = []
    for knob in knobs or list(DEFAULT_LADDERS):
        values, faithful = DEFAULT_LADDERS[knob]
        found = _knob_points(knob, values, geometry)
        if found is None:
            if knobs:
                raise ConfigError(
                    f"fidelity_ladder.knobs: {config.kind} has no geometry field for the "
                    f"{knob!r} knob; remove it or give rungs",
                    field="fidelity_ladder.knobs",
                )
            continue
        shown, points = found
        best = (max if faithful == "max" else min)(v for v, _ in points)
        rungs += [
            Rung(f"{shown}={v:g}", knob, overrides, float(v), v == best) for v, overrides in points
        ]
    return rungs


def _knob_points(knob: str, values, geometry) -> tuple[str, list[tuple[float, dict]]] | None:
    """The name shown for a default knob and its (value, overrides) points; None when the
    experiment has nothing to scale for it."""
    fields = type(geometry).model_fields
    if knob == "particles":
        if "particles" not in fields:
            return None
        counts = [max(1, round(f * geometry.particles)) for f in values]
        return knob, [(n, {"experiment.geometry.particles": n}) for n in counts]
    if knob == "youngs_modulus":
        return knob, [(v, {"material.youngs_modulus": v}) for v in values]
    if knob in ("timestep_fraction", "settle_velocity"):
        return knob, [(v, {f"experiment.fidelity.{knob}": v}) for v in values]
    if knob == "coarse_graining":
        return knob, [
            (f, {"experiment.fidelity.particle_scale": coarse_graining(f)}) for f in values
        ]
    speeds = [n for n in fields if n.endswith("_speed") and getattr(geometry, n) is not None]
    if not speeds:
        return None
    points = [
        (
            f * getattr(geometry, speeds[0]),
            {f"experiment.geometry.{n}": f * getattr(geometry, n) for n in speeds},
        )
        for f in values
    ]
    return (speeds[0] if len(speeds) == 1 else "speed"), points


def coarse_graining(factor: float) -> dict[str, Any] | None:
    """The ``fidelity.particle_scale`` of a coarse-graining rung (None: the particles as
    the material gives them)."""
    return None if factor == 1.0 else {"method": "coarse_graining", "factor": factor}


def _single_value(overrides: dict[str, Any]) -> float | None:
    values = [
        v for v in overrides.values() if isinstance(v, int | float) and not isinstance(v, bool)
    ]
    return float(values[0]) if len(values) == 1 and len(overrides) == 1 else None


def rung_workflow(base: Workflow, rung: Rung | None, label: str) -> Workflow:
    """The workflow of one rung: the overrides applied, only ``label``'s experiment kept,
    at the workflow's own parameter values (no design, calibration or stages)."""
    data = base.model_dump(mode="json", exclude_unset=True)
    index = [e.label for e in base.experiments].index(label)
    for item in rung.items(index) if rung is not None else []:
        apply_override(data, item)
    data["experiments"] = [data["experiments"][index]]
    for section in DROPPED_SECTIONS:
        data.pop(section, None)
    try:
        return load_workflow(data)
    except ConfigError as exc:
        raise ConfigError(f"rung {rung.name if rung else '(as given)'}: {exc}", exc.field) from None


def faithfulness(workflow: Workflow) -> dict[str, float]:
    """The knob values of a one-experiment workflow, signed so that larger is more faithful."""
    (config,) = workflow.experiments
    geometry = get_experiment(config.kind).Geometry.model_validate(config.geometry)
    fidelity = workflow.fidelity_for(config)
    values = {
        "youngs_modulus": workflow.material.youngs_modulus,
        "timestep_fraction": -fidelity.timestep_fraction,
        "settle_velocity": -fidelity.settle_velocity,
        "settle_max_time_s": fidelity.settle_max_time_s,
    }
    for name in type(geometry).model_fields:
        value = getattr(geometry, name)
        if name == "particles":
            values[name] = value
        elif name.endswith("_speed") and value is not None:
            values[name] = -value
    return values


def reference_rung(rungs: list[Rung], workflows: dict[str, Workflow]) -> Rung:
    """The most faithful rung of one knob: the flagged one, else the one at least as
    faithful as every other on every knob value."""
    flagged = [r for r in rungs if r.reference]
    if flagged:
        return flagged[0]
    vectors = {r.name: faithfulness(workflows[r.name]) for r in rungs}
    for rung in rungs:
        mine = vectors[rung.name]
        if all(mine[k] >= vectors[o.name][k] for o in rungs for k in mine):
            return rung
    raise ConfigError(
        f"fidelity_ladder.rungs: no rung of knob {rungs[0].knob!r} is the most faithful on "
        f"every knob ({', '.join(r.name for r in rungs)}); flag one with reference: true",
        field="fidelity_ladder.rungs",
    )


# --- running -------------------------------------------------------------------------------


def run_ladder(
    source,
    experiment: str | None = None,
    *,
    overrides: list[str] | None = None,
    seeds: int | None = None,
    out: Path | None = None,
    workers: int | None = 1,
    stop: threading.Event | None = None,
    on_progress: Callable[[Progress], None] | None = None,
    handle_signals: bool = False,
    write: bool = True,
) -> LadderReport:
    """Run every rung of the workflow's ladder with ``seeds`` seeds into ``out``'s ledger
    (runs already there are not run again), summarise, recommend, write the report."""
    from orchestrator.sweep.launcher import plan, run_sweep

    base = load_workflow(source, overrides)
    label = choose_experiment(base, experiment)
    config = ladder_config(base)
    seeds = seeds or config.seeds
    rungs = ladder_rungs(base, label)
    workflows = {r.name: rung_workflow(base, r, label) for r in rungs}
    as_given = {s.run_id for s in plan(rung_workflow(base, None, label), [{}], seeds)}
    out_dir = Path(out) if out is not None else base.output_dir
    stop = stop or threading.Event()
    rows: dict[str, list[dict]] = {}
    stopped = False

    def run_rung(name: str, workflow: Workflow) -> list[dict]:
        nonlocal stopped
        log.info("fidelity %s: rung %s", label, name)
        sweep = run_sweep(
            workflow,
            out=out_dir,
            points=[{}],
            repeats=seeds,
            workers=workers,
            stop=stop,
            on_progress=on_progress,
            handle_signals=handle_signals,
        )
        stopped |= sweep.stopped
        return sweep.rows

    for rung in rungs:
        if stop.is_set():
            stopped = True
            break
        rows[rung.name] = run_rung(rung.name, workflows[rung.name])
    _add_particle_steps(rows, out_dir)
    given = {r.name for r in rungs if {row["id"] for row in rows.get(r.name, [])} == as_given}
    config_experiment = base.experiment(label)
    report = summarise(
        rungs,
        rows,
        workflows,
        measures=measure_units(config_experiment.kind),
        targets={m: t.error for m, t in config_experiment.targets.items()},
        ladder=config,
        seeds=seeds,
        as_given=given,
        experiment_index=[e.label for e in base.experiments].index(label),
    )
    if len(report.knobs) > 1 and report.combined.get("overrides") and not stop.is_set():
        combined = Rung(COMBINED, COMBINED, report.combined["overrides"])
        found = {
            name: run_rung(name, rung_workflow(base, rung, label))
            for name, rung in ((COMBINED, combined), ("as given", None))
        }
        _add_particle_steps(found, out_dir)
        rows[COMBINED] = found[COMBINED]
        units = measure_units(config_experiment.kind)
        report.combined["measured"] = measure_combination(
            _values(found[COMBINED], units),
            _values(found["as given"], units),
            report,
            ladder=config,
        )
    report.workflow, report.experiment, report.kind = base.name, label, config_experiment.kind
    report.out_dir, report.stopped = out_dir, stopped
    report.runs = {name: [row["run_dir"] for row in found] for name, found in rows.items()}
    if write:
        write_report(report)
    return report


def _add_particle_steps(rows: dict[str, list[dict]], out_dir: Path) -> None:
    """Each complete run's steps x atoms from its engine log: a cost independent of load."""
    for row in itertools.chain.from_iterable(rows.values()):
        if row["status"] == "complete" and "particle_steps" not in row:
            try:
                row["particle_steps"] = read_particle_steps(out_dir / row["run_dir"] / LOG_NAME)
            except ReadError as exc:
                log.debug("no particle-steps for %s: %s", row["id"], exc)


def measure_units(kind: str) -> dict[str, str]:
    """The experiment's measures and the generic ones every run gets, with their units."""
    return {**get_experiment(kind).measures, **GENERIC_MEASURES}


# --- summarising ---------------------------------------------------------------------------


def summarise(
    rungs: list[Rung],
    rows: dict[str, list[dict]],
    workflows: dict[str, Workflow] | None,
    *,
    measures: dict[str, str],
    targets: dict[str, float],
    ladder: FidelityLadderConfig,
    seeds: int,
    as_given: set[str] = frozenset(),
    experiment_index: int = 0,
) -> LadderReport:
    """The table, the judged measures and the per-knob recommendation (pure: ledger rows
    in, no engine, no files)."""
    import pandas as pd

    values = {r.name: _values(rows.get(r.name, []), measures) for r in rungs}
    kinds = _measure_kinds(measures, values)
    judged = judged_measures(kinds, targets, ladder)
    records, knobs = [], {}
    groups: dict[str, list[Rung]] = {}
    for rung in rungs:
        groups.setdefault(rung.knob, []).append(rung)
    for knob, group in groups.items():
        reference = (
            reference_rung(group, workflows)
            if workflows is not None
            else next((r for r in group if r.reference), group[-1])
        )
        ref = values[reference.name]
        knob_records = []
        for rung in group:
            mine = values[rung.name]
            record = {
                "knob": knob,
                "rung": rung.name,
                "value": rung.value,
                "reference": rung is reference,
                "as_given": rung.name in as_given,
                "overrides": json.dumps(rung.overrides),
                "seeds": seeds,
                "complete": mine["complete"],
                "failures": ", ".join(f"{k} x{n}" for k, n in sorted(mine["failures"].items())),
                **_mean_std("wall_time_s", mine["wall_time_s"]),
                **_mean_std("loop_time_s", mine["loop_time_s"]),
                **_mean_std("particle_steps", mine["particle_steps"]),
            }
            within_all = mine["complete"] == seeds and seeds > 0
            for m in kinds:
                stats = _compare(mine["measures"][m], ref["measures"][m])
                tolerance = _tolerance(judged.get(m), stats["reference_mean"])
                within = _within(stats, tolerance, ladder.confidence)
                record |= {
                    f"{m}_mean": stats["mean"],
                    f"{m}_std": stats["std"],
                    f"{m}_deviation": stats["deviation"],
                    f"{m}_deviation_se": stats["se"],
                    f"{m}_tolerance": tolerance,
                    f"{m}_within": within,
                }
                if m in judged and within is not True:
                    within_all = False
            overlaps = mine["measures"].get("max_overlap_ratio", [])
            record["overlap_too_large"] = bool(overlaps) and max(overlaps) > OVERLAP_WARNING_RATIO
            record["acceptable"] = within_all and not record["overlap_too_large"]
            knob_records.append(record)
        _add_runtime(knob_records)
        _mark_pareto(knob_records, judged)
        knobs[knob] = _recommend(knob_records, reference.name, judged)
        for record in knob_records:
            record["recommended"] = record["rung"] == knobs[knob]["recommended"]
        records += knob_records
    table = pd.DataFrame.from_records(records)
    combined = _combine(rungs, knobs, records, judged, experiment_index)
    return LadderReport(
        workflow="",
        experiment="",
        kind="",
        seeds=seeds,
        out_dir=Path("."),
        table=table,
        judged=judged,
        knobs=knobs,
        combined=combined,
        kinds=kinds,
    )


def _values(rows: list[dict], measures: dict[str, str]) -> dict[str, Any]:
    """Per-seed wall and loop times and measure values of a rung's complete runs."""
    complete = [r for r in rows if r["status"] == "complete"]
    failures: dict[str, int] = {}
    for r in rows:
        if r["status"] != "complete":
            kind = r.get("failure_kind") or r["status"]
            failures[kind] = failures.get(kind, 0) + 1
    per_measure: dict[str, list] = {m: [] for m in measures}
    for r in complete:
        for m in measures:
            v = r["measures"].get(m)
            if isinstance(v, bool | int | float) and v is not None:
                per_measure[m].append(v)
    return {
        "complete": len(complete),
        "failures": failures,
        "wall_time_s": [r["wall_time_s"] for r in complete if r.get("wall_time_s") is not None],
        "loop_time_s": [r["loop_time_s"] for r in complete if r.get("loop_time_s") is not None],
        "particle_steps": [r["particle_steps"] for r in complete if "particle_steps" in r],
        "measures": per_measure,
    }


def _measure_kinds(measures: dict[str, str], values: dict[str, dict]) -> dict[str, str]:
    """``bool``, ``count`` (integers: scene sizes) or ``float`` for every measure seen."""
    kinds = {}
    for m, unit in measures.items():
        seen = [v for rung in values.values() for v in rung["measures"][m]]
        if not seen:
            continue
        if unit == "bool" or all(isinstance(v, bool) for v in seen):
            kinds[m] = "bool"
        elif all(isinstance(v, int) for v in seen):
            kinds[m] = "count"
        else:
            kinds[m] = "float"
    return kinds


def judged_measures(
    kinds: dict[str, str], targets: dict[str, float], ladder: FidelityLadderConfig
) -> dict[str, dict[str, Any]]:
    """measure -> {tolerance (absolute, or None with ``relative``), source}."""
    judged: dict[str, dict[str, Any]] = {}
    for m, kind in kinds.items():
        if m in ladder.tolerance:
            if ladder.tolerance[m] is not None:
                judged[m] = {"tolerance": ladder.tolerance[m], "relative": None, "source": "ladder"}
        elif m in targets:
            judged[m] = {"tolerance": targets[m], "relative": None, "source": "target error"}
        elif kind == "bool":
            judged[m] = {"tolerance": 0.0, "relative": None, "source": "must agree"}
    if not any(kinds.get(m) == "float" for m in judged):
        for m, kind in kinds.items():
            if kind == "float" and m not in ladder.tolerance and m not in GENERIC_MEASURES:
                judged[m] = {
                    "tolerance": None,
                    "relative": ladder.relative_tolerance,
                    "source": "relative",
                }
    return judged


def _within(stats: dict[str, float], tolerance: float | None, confidence: float) -> bool | None:
    """|deviation| + confidence x its standard error <= tolerance (None: not judged).

    A deviation whose standard error exceeds the tolerance is not resolved by the seeds:
    it may be within by chance, so it is not."""
    if tolerance is None or not math.isfinite(stats["deviation"]):
        return None
    if math.isfinite(stats["se"]) and stats["se"] > tolerance:
        return False
    margin = 0.0
    if confidence > 0:
        if not math.isfinite(stats["se"]):
            return False  # one seed: no standard error to be confident with
        margin = confidence * stats["se"]
    return bool(abs(stats["deviation"]) + margin <= tolerance)


def _tolerance(judge: dict | None, reference_mean: float) -> float | None:
    if judge is None:
        return None
    if judge["tolerance"] is not None:
        return float(judge["tolerance"])
    return judge["relative"] * abs(reference_mean) if math.isfinite(reference_mean) else None


def _mean_std(name: str, values: list) -> dict[str, float]:
    array = np.asarray(values, dtype=float)
    return {
        f"{name}_mean": float(array.mean()) if len(array) else math.nan,
        f"{name}_std": float(array.std(ddof=1)) if len(array) > 1 else math.nan,
    }


def _compare(mine: list, reference: list) -> dict[str, float]:
    """Mean, seed spread, deviation from the reference mean and its standard error."""
    a = np.asarray(mine, dtype=float)
    b = np.asarray(reference, dtype=float)
    mean = float(a.mean()) if len(a) else math.nan
    ref_mean = float(b.mean()) if len(b) else math.nan
    var_a = a.var(ddof=1) / len(a) if len(a) > 1 else math.nan
    var_b = b.var(ddof=1) / len(b) if len(b) > 1 else math.nan
    same = len(a) == len(b) and np.array_equal(a, b)
    return {
        "mean": mean,
        "std": float(a.std(ddof=1)) if len(a) > 1 else math.nan,
        "reference_mean": ref_mean,
        "deviation": 0.0 if same else mean - ref_mean,
        "se": 0.0 if same else float(math.sqrt(var_a + var_b)),
    }


def _add_runtime(records: list[dict]) -> None:
    """``runtime_s``: each rung's engine work at the knob's mean throughput (total wall
    time over total particle-steps), so that rungs compare at equal machine load; the
    measured wall time where particle-steps are unknown."""
    known = [r for r in records if r["complete"] and math.isfinite(r["particle_steps_mean"])]
    if known and all(math.isfinite(r["wall_time_s_mean"]) for r in known):
        seconds_per_step = sum(r["wall_time_s_mean"] for r in known) / sum(
            r["particle_steps_mean"] for r in known
        )
        for r in records:
            r["runtime_s"] = r["particle_steps_mean"] * seconds_per_step
    else:
        for r in records:
            r["runtime_s"] = r["wall_time_s_mean"]


def _mark_pareto(records: list[dict], judged: dict) -> None:
    """``<measure>_pareto``: no other rung of the knob is both faster and closer."""
    for m in judged:
        points = [
            (r["runtime_s"], abs(r[f"{m}_deviation"]))
            if r["complete"] and math.isfinite(r[f"{m}_deviation"])
            else None
            for r in records
        ]
        for r, p in zip(records, points, strict=True):
            r[f"{m}_pareto"] = p is not None and not any(
                q is not None and q[0] <= p[0] and q[1] <= p[1] and q != p for q in points
            )


def _recommend(records: list[dict], reference: str, judged: dict) -> dict[str, Any]:
    ref = next(r for r in records if r["rung"] == reference)
    out = {
        "reference": reference,
        "reference_wall_time_s": ref["wall_time_s_mean"],
        "reference_runtime_s": ref["runtime_s"],
        "recommended": None,
        "recommended_wall_time_s": None,
        "speedup": None,
        "reason": "",
        "notes": [],
    }
    if not ref["acceptable"]:
        out["reason"] = (
            f"the most faithful rung {reference} is itself not usable "
            f"({ref['complete']}/{ref['seeds']} complete"
            + (f"; {ref['failures']}" if ref["failures"] else "")
            + ("; overlap_too_large" if ref["overlap_too_large"] else "")
            + ")"
        )
        return out
    best, cost = cheapest(records)
    out |= {
        "recommended": best["rung"],
        "recommended_wall_time_s": best["wall_time_s_mean"],
        "recommended_runtime_s": best["runtime_s"],
        "speedup": ref["runtime_s"] / best["runtime_s"],
        "wall_time_ratio": ref["wall_time_s_mean"] / best["wall_time_s_mean"],
        "work_ratio": ref[cost] / best[cost],
        "ranked_by": cost.removesuffix("_mean"),
        "recommended_overrides": json.loads(best["overrides"]),
        "as_given_wall_time_s": next(
            (r["wall_time_s_mean"] for r in records if r["as_given"]), None
        ),
        "as_given_cost_ratio": next((r[cost] / best[cost] for r in records if r["as_given"]), None),
        "deviations": {m: best[f"{m}_deviation"] for m in judged},
    }
    for r in records:
        if r["complete"] < r["seeds"]:
            out["notes"].append(
                f"{r['rung']}: {r['complete']}/{r['seeds']} complete ({r['failures']})"
            )
        elif r["overlap_too_large"]:
            out["notes"].append(f"{r['rung']}: overlap_too_large, not eligible")
        elif not r["acceptable"]:
            noisy = [
                f"{m} {r[f'{m}_deviation']:+.3g} +- {r[f'{m}_deviation_se']:.2g}"
                for m in judged
                if r[f"{m}_tolerance"] is not None
                and r[f"{m}_deviation_se"] > r[f"{m}_tolerance"]
                and abs(r[f"{m}_deviation"]) - 2 * r[f"{m}_deviation_se"] <= r[f"{m}_tolerance"]
            ]
            if noisy:
                out["notes"].append(
                    f"{r['rung']}: not resolved, the seed noise of its deviation exceeds the "
                    f"tolerance ({'; '.join(noisy)}); more seeds are needed to tell it from "
                    "the most faithful rung"
                )
                continue
            unresolved = [
                f"{m} {r[f'{m}_deviation']:+.3g} +- {r[f'{m}_deviation_se']:.2g}"
                for m in judged
                if r[f"{m}_within"] is False
                and r[f"{m}_tolerance"] is not None
                and abs(r[f"{m}_deviation"]) - 2 * r[f"{m}_deviation_se"] <= r[f"{m}_tolerance"]
            ]
            if unresolved:
                out["notes"].append(
                    f"{r['rung']}: rejected, but within two standard errors of the tolerance "
                    f"({'; '.join(unresolved)}): more seeds would tell"
                )
    return out


#: Rungs whose cost differs by less than this fraction count as equally cheap.
COST_TIE = 0.01


def cheapest(records: list[dict]) -> tuple[dict, str]:
    """The acceptable rung of least engine work (particle-steps: the same whatever the
    machine's load; wall time when unknown). Equally cheap rungs go to the most faithful,
    then to the workflow as given, then to the least wall time. Returns the rung's record
    and the cost column used."""
    eligible = [r for r in records if r["acceptable"]]
    cost = "particle_steps_mean" if _known(eligible, "particle_steps_mean") else "wall_time_s_mean"
    least = min(r[cost] for r in eligible)
    tied = [r for r in eligible if r[cost] <= least * (1 + COST_TIE)]
    best = min(tied, key=lambda r: (not r["reference"], not r["as_given"], r["wall_time_s_mean"]))
    return best, cost


def _known(records: list[dict], column: str) -> bool:
    return bool(records) and all(math.isfinite(_number(r.get(column))) for r in records)


def _number(value) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def _combine(rungs, knobs, records, judged, experiment_index: int) -> dict[str, Any]:
    """The recommended rungs of all knobs together, with an estimate of what the
    combination deviates (the knobs' deviations added) and saves (the product of each
    knob's cost ratio, as-given over recommended, in the ranked cost); it is not run."""
    by_name = {r.name: r for r in rungs}
    overrides: dict[str, Any] = {}
    notes = []
    for knob, k in knobs.items():
        if k["recommended"] is None:
            notes.append(f"{knob}: no recommendation, left as the workflow gives it")
            continue
        for item in by_name[k["recommended"]].items(experiment_index):
            path, _, raw = item.partition("=")
            value = yaml.safe_load(raw)
            if path in overrides and overrides[path] != value:
                notes.append(f"{path}: knobs disagree ({overrides[path]} vs {value}); {knob} wins")
            overrides[path] = value
    speedup = 1.0
    for k in knobs.values():
        if k["recommended"] is None or not k.get("as_given_cost_ratio"):
            speedup = None
            break
        speedup *= k["as_given_cost_ratio"]
    deviation = {}
    for m in judged:
        parts = [
            r[f"{m}_deviation"]
            for r in records
            if r["recommended"] and math.isfinite(r[f"{m}_deviation"])
        ]
        deviation[m] = float(sum(parts)) if parts else math.nan
    return {
        "overrides": overrides,
        "estimated_speedup": speedup,
        "estimated_deviation": deviation,
        "notes": notes,
    }


def measure_combination(
    combined: dict[str, Any],
    as_given: dict[str, Any],
    report: LadderReport,
    *,
    ladder: FidelityLadderConfig,
) -> dict[str, Any]:
    """What the ``combined`` rung measured against the workflow as given (both from
    ``_values``): cost ratio, and per judged measure the deviation from the most faithful
    rungs, i.e. the combination's offset from the workflow as given plus, for every knob,
    the as-given rung's deviation from that knob's most faithful rung (pure). When every
    knob recommends its most faithful rung, the combination is the most faithful scene
    itself: its deviation is 0, and the sum says how far the knobs' effects add up."""
    seeds = report.seeds
    faithful = all(k["recommended"] == k["reference"] for k in report.knobs.values())
    table = report.table
    given_rows = table[table["as_given"]] if "as_given" in table else table.iloc[0:0]
    out: dict[str, Any] = {"complete": combined["complete"], "seeds": seeds, "measures": {}}
    cost_key = (
        "particle_steps"
        if combined["particle_steps"] and as_given["particle_steps"]
        else ("wall_time_s")
    )
    cost = {
        k: float(np.mean(v[cost_key])) if v[cost_key] else math.nan
        for k, v in (("combined", combined), ("as_given", as_given))
    }
    out["speedup"] = cost["as_given"] / cost["combined"] if cost["combined"] else math.nan
    out["ranked_by"] = cost_key
    walls = [
        np.mean(v["wall_time_s"]) if v["wall_time_s"] else math.nan for v in (combined, as_given)
    ]
    out["wall_time_s"], out["as_given_wall_time_s"] = map(float, walls)
    out["most_faithful"] = faithful
    acceptable = combined["complete"] == seeds and seeds > 0
    notes = []
    for m, judge in report.judged.items():
        offset = _compare(combined["measures"].get(m, []), as_given["measures"].get(m, []))
        deviation, variance = offset["deviation"], offset["se"] ** 2
        for knob in report.knobs:
            mine = given_rows[given_rows["knob"] == knob]
            if mine.empty:
                notes.append(
                    f"{knob}: no rung is the workflow as given; its deviation is not counted"
                )
                continue
            deviation += float(mine[f"{m}_deviation"].iloc[0])
            variance += float(mine[f"{m}_deviation_se"].iloc[0]) ** 2
        stats = {"deviation": deviation, "se": math.sqrt(variance)}
        tolerance = _tolerance(judge, offset["reference_mean"])
        if faithful:
            stats = {"deviation": 0.0, "se": 0.0}
        within = _within(stats, tolerance, ladder.confidence)
        out["measures"][m] = {
            "mean": offset["mean"],
            "std": offset["std"],
            "offset_from_as_given": offset["deviation"],
            "offset_se": offset["se"],
            "knobs_added": deviation - offset["deviation"],
            "deviation": stats["deviation"],
            "deviation_se": stats["se"],
            "tolerance": tolerance,
            "within": within,
        }
        acceptable &= within is not False
    out["acceptable"] = bool(acceptable)
    out["notes"] = sorted(set(notes))
    return out


# --- writing -------------------------------------------------------------------------------


def write_report(report: LadderReport) -> list[Path]:
    """The CSV table, the JSON summary and the charts, under OUT/fidelity/<experiment>/."""
    from orchestrator.fidelity.plots import plot_measure_vs_knob, plot_runtime_deviation

    directory = report.report_dir
    directory.mkdir(parents=True, exist_ok=True)
    files = [directory / FIDELITY_TABLE]
    report.table.to_csv(files[0], index=False)
    floats = [m for m in report.judged if report.kinds.get(m) == "float"]
    generic = [m for m in GENERIC_MEASURES if f"{m}_mean" in report.table]
    for knob, group in report.table.groupby("knob", sort=False):
        title = f"{report.experiment}: {knob}"
        varying = [
            m
            for m in report.judged
            if report.kinds.get(m) == "bool" and group[f"{m}_mean"].nunique() > 1
        ]
        charted = [*floats, *varying, *generic]
        if floats:
            files.append(
                plot_runtime_deviation(
                    group,
                    floats,
                    directory / f"runtime_vs_deviation_{knob}.png",
                    title=title,
                )
            )
        files.append(
            plot_measure_vs_knob(
                group,
                charted,
                directory / f"measures_vs_{knob}.png",
                title=title,
                knob=knob_label(group["overrides"], knob),
            )
        )
    report.files = [*files, directory / FIDELITY_SUMMARY]
    (directory / FIDELITY_SUMMARY).write_text(json.dumps(report.to_json(), indent=2))
    return report.files


#: Units of the knob values charted on the x axis, by the last part of the override path.
KNOB_UNITS = {
    "youngs_modulus": "Pa",
    "timestep_fraction": "of the Rayleigh time",
    "settle_velocity": "m/s",
    "settle_max_time_s": "s",
}


def knob_label(overrides, knob: str) -> str:
    """The x-axis label of a knob: the one path whose value its rungs vary, with its unit."""
    rungs = [json.loads(text) for text in overrides]
    paths = {p for r in rungs for p in r}
    varying = [p for p in paths if len({json.dumps(r.get(p)) for r in rungs}) > 1]
    if len(varying) != 1:
        return knob
    name = varying[0].rsplit(".", 1)[-1]
    unit = KNOB_UNITS.get(name, "m/s" if name.endswith("_speed") else "")
    return f"{name} [{unit}]" if unit else name


def apply_recommendation(
    source, report: LadderReport, path: Path, overrides: list[str] | None = None
) -> Path:
    """A copy of the workflow with the recommended overrides, written to ``path``."""
    base = load_workflow(source, overrides)
    data = base.model_dump(mode="json", exclude_unset=True)
    for key, value in report.recommended_overrides.items():
        apply_override(data, override_item(key, value, 0))
    load_workflow(data)
    header = (
        f"# {base.name} with the fidelity demcal fidelity recommends for {report.experiment}\n"
        f"# ({report.seeds} seeds per rung; see {report.report_dir}).\n"
    )
    path = Path(path)
    path.write_text(header + yaml.safe_dump(data, sort_keys=False))
    return path


def _seconds(value: float | None) -> str:
    return "n/a" if value is None or not math.isfinite(value) else f"{value:.1f} s"


def _plain(value: Any) -> Any:
    """JSON-safe: NaN becomes None, numpy scalars become Python numbers."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
