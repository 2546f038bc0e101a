"""The ladder's report: the terminal summary, fidelity.csv, fidelity.json, the charts, and
the workflow copy with the recommendation applied."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from orchestrator.errors import ConfigError
from orchestrator.experiments.base import GENERIC_MEASURES
from orchestrator.fidelity.combination import CombinationRun
from orchestrator.fidelity.correlation import (
    FOLLOWS,
    HIGH,
    LOW,
    RHO_MAX,
    RHO_MIN,
    FidelitiesChoice,
    RungCorrelation,
)
from orchestrator.fidelity.judge import SeedValues
from orchestrator.fidelity.ladder import Rung
from orchestrator.fidelity.plots import plot_measure_vs_knob, plot_runtime_deviation
from orchestrator.fidelity.recommend import LadderJudgement, judge_ladder
from orchestrator.layout import FIDELITY_DIR, FIDELITY_MD, FIDELITY_SUMMARY, FIDELITY_TABLE
from orchestrator.workflow.configs import FidelityLadderConfig
from orchestrator.workflow.load import load_workflow
from orchestrator.workflow.overrides import apply_override, override_item
from orchestrator.workflow.schema import Workflow


@dataclass
class LadderReport:
    """What a ladder measured and what it recommends. ``judged``, ``knobs`` and
    ``combined`` are the judgement as fidelity.json spells it."""

    workflow: str
    experiment: str
    kind: str
    seeds: int
    out_dir: Path
    judgement: LadderJudgement
    #: What the combination of every knob's recommendation measured, once run.
    combination_run: CombinationRun | None = None
    #: rung -> its run directories (relative to ``out_dir``)
    runs: dict[str, list[str]] = field(default_factory=dict)
    files: list[Path] = field(default_factory=list)
    stopped: bool = False
    #: With ``--sets``: set -> its parameter values; the tables, charts and ``judgement``
    #: above are the first set's, ``set_judgements`` every set's.
    sets: dict[str, dict[str, float]] = field(default_factory=dict)
    set_judgements: dict[str, LadderJudgement] = field(default_factory=dict)
    #: With the low and high sets: how each rung follows its reference across them.
    correlations: list[RungCorrelation] = field(default_factory=list)
    fidelities: FidelitiesChoice | None = None

    @property
    def report_dir(self) -> Path:
        return self.out_dir / FIDELITY_DIR / self.experiment

    @property
    def table(self) -> pd.DataFrame:
        return self.judgement.table

    @property
    def kinds(self) -> dict[str, str]:
        return self.judgement.kinds

    @property
    def judged(self) -> dict[str, dict[str, Any]]:
        return {m: j.to_json() for m, j in self.judgement.judgements.items()}

    @property
    def knobs(self) -> dict[str, dict[str, Any]]:
        return {knob: k.to_json() for knob, k in self.judgement.knobs.items()}

    @property
    def combined(self) -> dict[str, Any]:
        combined = self.judgement.combination.to_json()
        if self.combination_run is not None:
            combined["measured"] = self.combination_run.to_json()
        return combined

    @property
    def recommended_overrides(self) -> dict[str, Any]:
        return dict(self.judgement.combination.overrides)

    def to_json(self) -> dict[str, Any]:
        out = {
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
        if self.sets:
            out |= {
                "sets": self.sets,
                "knobs_by_set": {
                    s: {knob: k.to_json() for knob, k in j.knobs.items()}
                    for s, j in self.set_judgements.items()
                },
                "correlation": [c.to_json() for c in self.correlations],
                "fidelities": self.fidelities.to_json() if self.fidelities else None,
            }
        return _plain(out)

    def markdown(self) -> str:
        """fidelity.md: per rung, how its change from the low to the high set follows its
        knob's most faithful rung on every targeted measure, and the fidelities block."""
        lines = [
            f"Fidelity ladder of {self.experiment} ({self.kind}) in {self.workflow}: "
            f"{self.seeds} seeds per rung and set, sets "
            + "; ".join(
                f"{s} ({', '.join(f'{p} {v:g}' for p, v in values.items()) or 'as given'})"
                for s, values in self.sets.items()
            ),
            "",
            f"Δ = mean({HIGH}) − mean({LOW}) ± its standard error from the seeds; rho = "
            f"Δ rung / Δ reference. A rung follows when both changes exceed 2 se, have the "
            f"same sign and rho is within [{RHO_MIN:g}, {RHO_MAX:g}].",
        ]
        for c in self.correlations:
            steps = f"{c.particle_steps:.3g}" if math.isfinite(c.particle_steps) else "-"
            flags = "" if c.complete else ", not every seed complete"
            flags += ", overlap too large" if c.overlap_too_large else ""
            lines += [
                "",
                f"### {c.rung} ({c.knob}; reference {c.reference}; {steps} particle-steps{flags})",
                "",
                "| measure | Δ rung ± se | Δ reference ± se | rho | follows |",
                "|---|---|---|---|---|",
            ]
            for m, f in c.measures.items():
                rho = f"{f.rho:.3g}" if math.isfinite(f.rho) else "-"
                verdict = f.follows if f.status in (FOLLOWS,) else f"{f.follows} ({f.status})"
                lines.append(
                    f"| {m} | {f.rung.shown()} | {f.reference.shown()} | {rho} | {verdict} |"
                )
        lines += ["", *self._fidelities_lines()]
        return "\n".join(lines) + "\n"

    def _fidelities_lines(self) -> list[str]:
        choice = self.fidelities
        if choice is None:
            return []
        if choice.levels is None:
            lines = [f"No fidelities block: {choice.reason}"]
        else:
            cheap, faithful = choice.levels
            ratio = faithful.particle_steps / cheap.particle_steps
            source = (
                "the most faithful rung: the deck as given was rejected"
                if choice.faithful_is_reference
                else "the deck as given"
            )
            lines = [
                f"Fidelities for multi-fidelity GSMC: cheap {cheap.name} (rung {cheap.rung}), "
                f"faithful {faithful.name} ({source}); {ratio:.2g}x fewer particle-steps per run"
            ]
        return lines + [f"note: {n}" for n in choice.notes]

    def describe(self) -> str:
        """The recommendation in a few lines, for the terminal."""
        lines = [f"fidelity ladder of {self.experiment} ({self.kind}), {self.seeds} seed(s):"]
        judged = [
            f"{m} within {j.tolerance:.3g} ({j.source})"
            if j.tolerance is not None
            else f"{m} within {100 * j.relative:g} % ({j.source})"
            for m, j in self.judgement.judgements.items()
        ]
        lines.append(f"  judged: {', '.join(judged) or 'nothing'}")
        for knob, k in self.judgement.knobs.items():
            head = f"  {knob}: most faithful {k.reference} ({_seconds(k.reference_runtime_s)})"
            if k.recommended is None:
                lines.append(f"{head}; no recommendation: {k.reason}")
            elif k.recommended == k.reference:
                lines.append(f"{head}; recommended: the most faithful rung itself")
            else:
                lines.append(
                    f"{head}; recommended {k.recommended} "
                    f"({_seconds(k.recommended_runtime_s)}, {k.speedup:.2g}x faster; "
                    f"measured wall times {k.wall_time_ratio:.2g}x)"
                )
            lines.extend(f"    note: {note}" for note in k.notes)
        c = self.judgement.combination
        if c.overrides:
            shown = ", ".join(
                f"{p}={v:g}" if isinstance(v, float) else f"{p}={v}" for p, v in c.overrides.items()
            )
            lines.append(f"  recommended overrides: {shown}")
        if c.estimated_speedup is not None:
            speedup = c.estimated_speedup
            ratio = f"{speedup:.2g}x faster" if speedup >= 1 else f"{1 / speedup:.2g}x slower"
            lines.append(
                f"  combination: ~{ratio} than the workflow as given "
                "(estimated from the rungs, knobs taken as independent)"
            )
        if self.combination_run is not None:
            lines.extend(_describe_run(self.combination_run))
        lines.extend(f"  note: {note}" for note in c.notes)
        if self.sets:
            first = next(iter(self.sets))
            lines.append(
                f"  (the recommendation above is at set {first}; sets: {', '.join(self.sets)})"
            )
            lines.extend(f"  {line}" for line in self._fidelities_lines())
        if self.files:
            lines.append(f"  report: {self.report_dir}")
        return "\n".join(lines)


def _describe_run(measured: CombinationRun) -> list[str]:
    """The lines on the combination run."""
    ratio = measured.speedup
    cost = measured.ranked_by.replace("_", " ")
    cheaper = f"{ratio:.2g}x less" if ratio >= 1 else f"{1 / ratio:.2g}x more"
    if measured.most_faithful:
        verdict = "every knob's most faithful rung: the most faithful scene itself"
    elif measured.acceptable:
        verdict = "every judged measure within tolerance"
    else:
        verdict = "NOT within tolerance: apply knob by knob instead"
    lines = [
        f"  combination run ({measured.complete}/{measured.seeds} complete): "
        f"{cheaper} {cost} than the workflow as given; {verdict}"
    ]
    for m, v in measured.measures.items():
        tol = "n/a" if v.tolerance is None else f"{v.tolerance:.3g}"
        lines.append(
            f"    {m}: {v.mean:.4g}; the workflow as given differs by "
            f"{0.0 - v.offset_from_as_given:+.3g} +- {v.offset_se:.2g}"
            + (
                f" (the knobs one by one add up to {v.knobs_added + 0.0:+.3g})"
                if measured.most_faithful
                else f"; {v.deviation:+.3g} +- {v.deviation_se:.2g} from the "
                f"most faithful rungs (tolerance {tol})"
            )
        )
    lines.extend(f"    note: {note}" for note in measured.notes)
    return lines


def summarise(
    rungs: Sequence[Rung],
    rows: Mapping[str, list[dict]],
    workflows: Mapping[str, Workflow] | None,
    *,
    measures: Mapping[str, str],
    targets: Mapping[str, float],
    ladder: FidelityLadderConfig,
    seeds: int,
    as_given: set[str] = frozenset(),
    experiment_index: int = 0,
) -> LadderReport:
    """The report of the rungs' ledger rows: table, judged measures, per-knob
    recommendation and their combination, not yet run (pure: no engine, no files)."""
    values = {r.name: SeedValues.of(rows.get(r.name, []), measures) for r in rungs}
    judgement = judge_ladder(
        rungs,
        values,
        workflows,
        measures=measures,
        targets=targets,
        ladder=ladder,
        seeds=seeds,
        as_given=as_given,
        experiment_index=experiment_index,
    )
    return LadderReport("", "", "", seeds, Path("."), judgement)


def write_report(report: LadderReport) -> list[Path]:
    """The CSV table, the JSON summary and the charts, under OUT/fidelity/<experiment>/."""
    directory = report.report_dir
    directory.mkdir(parents=True, exist_ok=True)
    files = [directory / FIDELITY_TABLE]
    table = report.table
    table.to_csv(files[0], index=False)
    judged, kinds = report.judgement.judgements, report.kinds
    floats = [m for m in judged if kinds.get(m) == "float"]
    generic = [m for m in GENERIC_MEASURES if f"{m}_mean" in table]
    for knob, group in table.groupby("knob", sort=False):
        title = f"{report.experiment}: {knob}"
        varying = [m for m in judged if kinds.get(m) == "bool" and group[f"{m}_mean"].nunique() > 1]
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
    if report.sets:
        (directory / FIDELITY_MD).write_text(report.markdown())
        files.append(directory / FIDELITY_MD)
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


def write_fidelities(
    source, report: LadderReport, path: Path, overrides: list[str] | None = None
) -> Path:
    """A copy of the workflow with ``calibration.fidelities`` the ladder's cheap and
    faithful levels and ``calibration.method: gsmc`` (other calibration fields kept),
    written to ``path`` once it loads; ConfigError when the ladder found no block."""
    choice = report.fidelities
    if choice is None or choice.levels is None:
        raise ConfigError(
            f"--fidelities: no block written: {choice.reason if choice else 'no sets run'}",
            field="--fidelities",
        )
    base = load_workflow(source, overrides)
    data = base.model_dump(mode="json", exclude_unset=True)
    index = [e.label for e in base.experiments].index(report.experiment)
    several = len(base.experiments) > 1
    levels = [
        {
            "name": level.name,
            "overrides": {
                (override_item(p, v, index).partition("=")[0] if several else p): v
                for p, v in level.overrides.items()
            },
        }
        for level in choice.levels
    ]
    data["calibration"] = {**data.get("calibration", {}), "method": "gsmc", "fidelities": levels}
    load_workflow(data)
    cheap, faithful = choice.levels
    header = (
        f"# {base.name} with the fidelities demcal fidelity recommends for {report.experiment}:\n"
        f"# {cheap.name} (cheap) follows its knob's most faithful rung from the {LOW} to the "
        f"{HIGH} set on every targeted measure; {faithful.name} is the deck the answer is for\n"
        f"# ({report.seeds} seeds per rung and set; see {report.report_dir}).\n"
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
