"""Running a qualification (``demcal qualify``) and writing its report.

Every deck (the workflow as given and one more faithful rung per knob) runs at every set
with the same seeds through the sweep into one ledger, so a rerun runs only what is
missing and a long qualification can run in parts (``--knobs`` a few at a time, or
stopped and resumed). The decks as given run first at every set, then the rungs knob by
knob, so a stopped qualification has the scatter and sensitivity before the deviations.
The report goes to OUT/qualify/<experiment>/: qualify.csv (one row per measure, set and
deck), qualify.json (verdicts and costs), qualify.md (the tables) and qualify.png.
"""

from __future__ import annotations

import logging
import math
import threading
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from orchestrator.errors import ConfigError
from orchestrator.fidelity.judge import SeedValues
from orchestrator.fidelity.ladder import Rung, choose_experiment, rung_workflow
from orchestrator.fidelity.qualify import (
    AS_GIVEN,
    BAND_FRACTION,
    BAND_SOURCE,
    LAB_BANDS,
    MIN_SEEDS,
    MIN_SENSITIVITY_BANDS,
    DeckCost,
    MeasureVerdict,
    choose_knobs,
    deck_cost,
    judge_measure,
    judged_measures,
    next_rungs,
    parameter_sets,
)
from orchestrator.fidelity.report import _plain
from orchestrator.fidelity.run import add_particle_steps, measure_units
from orchestrator.layout import (
    QUALIFY_CHART,
    QUALIFY_DIR,
    QUALIFY_MD,
    QUALIFY_SUMMARY,
    QUALIFY_TABLE,
)
from orchestrator.sweep.launcher import Progress, run_sweep
from orchestrator.sweep.run_warnings import count_warnings
from orchestrator.workflow.load import load_workflow

log = logging.getLogger(__name__)


@dataclass
class Qualification:
    """What a qualification measured: per judged measure its verdict, per deck and set
    its cost, and where the runs and the report are."""

    workflow: str
    experiment: str
    kind: str
    seeds: int
    sets: dict[str, dict[str, float]]
    rungs: list[Rung]
    verdicts: dict[str, MeasureVerdict]
    costs: list[DeckCost]
    out_dir: Path
    stopped: bool = False
    command: str = ""
    files: list[Path] = field(default_factory=list)

    @property
    def report_dir(self) -> Path:
        return self.out_dir / QUALIFY_DIR / self.experiment

    @property
    def qualifies(self) -> bool:
        return bool(self.verdicts) and all(v.verdict == "qualifies" for v in self.verdicts.values())

    def cost(self, rung: str) -> tuple[float, float]:
        """Mean particle-steps and wall time of a deck over the sets it completed at."""
        found = [c for c in self.costs if c.rung == rung and c.complete]
        steps = [c.particle_steps for c in found if math.isfinite(c.particle_steps)]
        walls = [c.wall_time_s for c in found if math.isfinite(c.wall_time_s)]
        mean = lambda v: sum(v) / len(v) if v else math.nan  # noqa: E731
        return mean(steps), mean(walls)

    def table(self) -> pd.DataFrame:
        """qualify.csv: one row per measure, set and deck (the deck as given carries the
        scatter; each rung its deviation)."""
        rows = []
        costs = {(c.rung, c.set): c for c in self.costs}
        for m, v in self.verdicts.items():
            for s in self.sets:
                c = costs[(AS_GIVEN, s)]
                rows.append(
                    {
                        "experiment": self.experiment,
                        "measure": m,
                        "set": s,
                        "deck": AS_GIVEN,
                        "knob": "",
                        "band": v.band_at[s],
                        "mean": v.spread[s].mean,
                        "seed_std": v.spread[s].std,
                        "deviation": math.nan,
                        "deviation_se": math.nan,
                        "status": "",
                        **_cost_columns(c),
                    }
                )
                for check in (k for k in v.checks if k.set == s):
                    rows.append(
                        {
                            "experiment": self.experiment,
                            "measure": m,
                            "set": s,
                            "deck": check.rung,
                            "knob": check.knob,
                            "band": v.band_at[s],
                            "mean": math.nan,
                            "seed_std": math.nan,
                            "deviation": check.deviation,
                            "deviation_se": check.se,
                            "status": check.status,
                            **_cost_columns(costs[(check.rung, s)]),
                        }
                    )
        return pd.DataFrame(rows)

    def to_json(self) -> dict[str, Any]:
        return _plain(
            {
                "workflow": self.workflow,
                "experiment": self.experiment,
                "kind": self.kind,
                "seeds": self.seeds,
                "sets": self.sets,
                "rungs": [
                    {"name": r.name, "knob": r.knob, "overrides": r.overrides} for r in self.rungs
                ],
                "bands": {m: v.band.shown() for m, v in self.verdicts.items()},
                "band_source": BAND_SOURCE,
                "criteria": {
                    "seed_std_and_deviation_at_most": f"{BAND_FRACTION:g} band",
                    "sensitivity_at_least_bands": MIN_SENSITIVITY_BANDS,
                    "unresolved": "|deviation| < 2 se, unless |deviation| + 2 se fits",
                },
                "qualifies": self.qualifies,
                "verdicts": {m: v.to_json() for m, v in self.verdicts.items()},
                "costs": [vars(c) | {"overlap_too_large": c.overlap_too_large} for c in self.costs],
                "stopped": self.stopped,
                "command": self.command,
                "files": [str(p) for p in self.files],
            }
        )

    def markdown(self) -> str:
        """The verdict table and the cost table (qualify.md, and the terminal)."""
        sets = list(self.sets)
        knob_rungs = [r for r in self.rungs]
        lines = [
            f"Qualification of {self.experiment} ({self.kind}) in {self.workflow}: "
            f"{self.seeds} seeds, sets "
            + "; ".join(
                f"{s} ({', '.join(f'{p} {v:g}' for p, v in values.items()) or 'as given'})"
                for s, values in self.sets.items()
            ),
            "",
        ]
        if self.command:
            lines += [f"`{self.command}`", ""]
        head = ["measure", "band", f"seed std ({' / '.join(sets)})"]
        head += [f"dev {r.name} ({' / '.join(sets)})" for r in knob_rungs]
        head += ["change low->high (bands)", "verdict"]
        lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for m, v in self.verdicts.items():
            cells = [m, v.band.shown(), " / ".join(_num(v.spread[s].std) for s in sets)]
            for r in knob_rungs:
                found = {c.set: c for c in v.checks if c.rung == r.name}
                cells.append(
                    " / ".join(
                        f"{found[s].shown()}{_flag(found[s].status)}" if s in found else "-"
                        for s in sets
                    )
                )
            cells.append(
                f"{v.change:+.3g} ({v.change_bands:.2g})" if math.isfinite(v.change) else "-"
            )
            cells.append(v.verdict)
            lines.append("| " + " | ".join(cells) + " |")
        lines += [
            "",
            "| deck | particle-steps | wall s | complete | warnings |",
            "|---|---|---|---|---|",
        ]
        for r in [AS_GIVEN, *(r.name for r in self.rungs)]:
            steps, wall = self.cost(r)
            found = [c for c in self.costs if c.rung == r]
            complete = " / ".join(
                f"{c.complete}" + (f" ({c.failures})" if c.failures else "") for c in found
            )
            warned: Counter = Counter()
            for c in found:
                warned.update(c.warnings)
            shown = ", ".join(f"{w} x{n}" for w, n in warned.most_common()) or "-"
            lines.append(f"| {r} | {_num(steps)} | {_num(wall)} | {complete} | {shown} |")
        lines.append("")
        for m, v in self.verdicts.items():
            if v.reasons:
                lines.append(f"- {m}: {v.verdict}: " + "; ".join(v.reasons))
        lines.append(
            f"\nBands: {BAND_SOURCE}. Qualifies: seed std and |deviation| <= "
            f"{BAND_FRACTION:g} band, change >= {MIN_SENSITIVITY_BANDS:g} bands; (u) "
            "unresolved: |dev| < 2 se; (x) over half a band."
        )
        return "\n".join(lines) + "\n"


def _flag(status: str) -> str:
    return {"unresolved": " (u)", "fail": " (x)", "missing": " (-)"}.get(status, "")


def _num(value: float) -> str:
    return "-" if not math.isfinite(value) else f"{value:.3g}"


def _cost_columns(cost: DeckCost) -> dict[str, Any]:
    return {
        "complete": cost.complete,
        "failures": cost.failures,
        "particle_steps": cost.particle_steps,
        "wall_time_s": cost.wall_time_s,
        "max_overlap_ratio": cost.max_overlap_ratio,
        "warnings": sum(cost.warnings.values()),
    }


def run_qualification(
    source,
    experiment: str | None = None,
    *,
    overrides: list[str] | None = None,
    seeds: int = MIN_SEEDS,
    sets: Sequence[str] = ("low", "high"),
    knobs: Sequence[str] | None = None,
    out: Path | None = None,
    workers: int | None = 1,
    run: bool = True,
    stop: threading.Event | None = None,
    on_progress: Callable[[Progress], None] | None = None,
    handle_signals: bool = False,
    command: str = "",
    write: bool = True,
) -> Qualification:
    """Run (or, with ``run=False``, only read from the ledger) every deck at every set
    with ``seeds`` seeds, judge every measure that has a lab band, write the report."""
    if seeds < MIN_SEEDS:
        raise ConfigError(
            f"--seeds: {seeds} is too few to qualify a deck; give at least {MIN_SEEDS}",
            field="--seeds",
        )
    base = load_workflow(source, overrides)
    label = choose_experiment(base, experiment)
    kind = base.experiment(label).kind
    chosen = parameter_sets(base, list(sets))
    rungs = next_rungs(base, label, choose_knobs(knobs))
    decks = [(AS_GIVEN, None), *((r.name, r) for r in rungs)]
    workflows = {name: rung_workflow(base, rung, label) for name, rung in decks}
    out_dir = Path(out) if out is not None else base.output_dir
    stop = stop or threading.Event()
    reading = threading.Event()
    reading.set()  # a sweep with its stop set plans and reports without running
    rows: dict[tuple[str, str], list[dict]] = {}
    stopped = False
    for name, _ in decks:
        for set_name, values in chosen.items():
            stopped |= run and stop.is_set()
            log.info("qualify %s: %s at %s", label, name, set_name)
            sweep = run_sweep(
                workflows[name],
                out=out_dir,
                points=[values],
                repeats=seeds,
                workers=workers,
                stop=stop if run and not stop.is_set() else reading,
                on_progress=on_progress,
                handle_signals=handle_signals and run,
            )
            stopped |= run and sweep.stopped
            rows[(set_name, name)] = sweep.rows
    add_particle_steps(rows, out_dir)
    units = measure_units(kind)
    values = {key: SeedValues.of(found, units) for key, found in rows.items()}
    verdicts = {
        m: judge_measure(m, LAB_BANDS[m], values, rungs, list(chosen), seeds)
        for m in judged_measures(kind)
    }
    knob_of = {AS_GIVEN: "", **{r.name: r.knob for r in rungs}}
    costs = [
        deck_cost(name, knob_of[name], s, values[(s, name)], _warnings(rows[(s, name)], out_dir))
        for name, _ in decks
        for s in chosen
    ]
    result = Qualification(
        base.name, label, kind, seeds, chosen, rungs, verdicts, costs, out_dir, stopped, command
    )
    if write:
        write_report(result)
    return result


def _warnings(rows: list[dict], out_dir: Path) -> Counter:
    """The warnings the complete runs raised: sentences by kind (``sweep.run_warnings``)."""
    complete = [row["id"] for row in rows if row["status"] == "complete"]
    return Counter({w.kind: w.count for w in count_warnings(out_dir, complete)})


def write_report(result: Qualification) -> list[Path]:
    """qualify.csv, qualify.json, qualify.md and qualify.png under OUT/qualify/<label>/."""
    import json

    directory = result.report_dir
    directory.mkdir(parents=True, exist_ok=True)
    files = [directory / n for n in (QUALIFY_TABLE, QUALIFY_SUMMARY, QUALIFY_MD, QUALIFY_CHART)]
    result.files = files
    result.table().to_csv(files[0], index=False)
    files[1].write_text(json.dumps(result.to_json(), indent=2))
    files[2].write_text(result.markdown())
    plot_qualification(result, files[3])
    return files


def plot_qualification(result: Qualification, path: Path) -> Path:
    """Per judged measure: the seed std of the deck as given and each rung's |deviation|
    (+- se) against the deck's cost (particle-steps, log axis), half a band drawn."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    measures = list(result.verdicts) or ["(none)"]
    fig, axes = plt.subplots(1, len(measures), figsize=(4.8 * len(measures), 3.9), squeeze=False)
    markers = dict(zip(result.sets, "o^sD", strict=False))
    for ax, m in zip(axes[0], measures, strict=True):
        v = result.verdicts.get(m)
        if v is None:
            ax.set_visible(False)
            continue
        given_steps, _ = result.cost(AS_GIVEN)
        plotted = False
        for s, marker in markers.items():
            if math.isfinite(given_steps) and math.isfinite(v.spread[s].std):
                ax.plot(
                    [given_steps],
                    [v.spread[s].std],
                    marker,
                    color="black",
                    mfc="none",
                    label=f"seed std ({s})",
                )
                plotted = True
            for check in (c for c in v.checks if c.set == s):
                steps, _ = result.cost(check.rung)
                if math.isfinite(check.deviation) and math.isfinite(steps):
                    ax.errorbar(
                        [steps],
                        [abs(check.deviation)],
                        yerr=[check.se],
                        fmt=marker,
                        color=_colour(check.status),
                        capsize=3,
                    )
                    ax.annotate(
                        check.knob,
                        (steps, abs(check.deviation)),
                        fontsize=7,
                        xytext=(3, 3),
                        textcoords="offset points",
                    )
                    plotted = True
        limits = [BAND_FRACTION * b for b in v.band_at.values() if math.isfinite(b)]
        if limits:
            ax.axhline(max(limits), color="tab:red", ls="--", label="half a band")
            ax.axhline(max(limits) / BAND_FRACTION, color="tab:red", ls=":", label="band")
        if plotted:
            ax.set_xscale("log")
            low, high = ax.get_xlim()
            ax.set_xlim(min(low, given_steps / 1.6), max(high, given_steps * 1.6))
            ax.set_ylim(bottom=0.0)
        else:
            ax.text(0.5, 0.5, "nothing measured yet", ha="center", transform=ax.transAxes)
        ax.set_xlabel("cost [particle-steps]")
        ax.set_ylabel(f"{m}: seed std, |deviation|")
        ax.set_title(f"{m} ({v.band.shown()}): {v.verdict}", fontsize=9)
        ax.legend(fontsize=7)
    fig.suptitle(
        f"{result.experiment}: scatter and deviation against cost "
        "(green pass, red fail, orange unresolved)",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _colour(status: str) -> str:
    return {"pass": "tab:green", "fail": "tab:red", "unresolved": "tab:orange"}.get(status, "grey")
