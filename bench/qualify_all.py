"""The grade table of every experiment (issue 18): `demcal qualify` on each one's deck,
then one row per judged measure with its seed scatter, worst deviation, cost, the band it
meets and its verdict (OUT/grades.{md,json,png}).

Each experiment qualifies in its own folder, so a rerun runs only what is missing
(`--only` runs some; `--report-only` tables what the ledgers hold). The tests the gravel
workflow (workflows/staged_gravel.yaml) uses and the direct shear run at its box's low and
high friction corners (the direct shear on its calibration-grade deck,
workflows/direct_shear.yaml); the direct measurements at the ends of their own parameter's
range (the measure is the parameter); the others at their workflow's values. The lifting
cylinder and the draw-down were qualified by the commands in bench/README.md
("Qualification"); their rows are read from ``--prior`` qualify.json files when given.

    .venv/bin/python bench/qualify_all.py [--only drop_test inclined_wall] [--seeds 5]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

from tables import markdown as markdown_table

from orchestrator.api import qualify
from orchestrator.fidelity.qualify import LAB_BANDS

REPO = Path(__file__).resolve().parents[1]
OUT = REPO / "bench" / "out" / "qualify_all"
#: The gravel workflow's friction box, for the smoke workflows whose own box differs.
GRAVEL_BOX = (
    "parameters.sliding_friction.low=0.2",
    "parameters.sliding_friction.high=0.9",
    "parameters.rolling_friction.low=0.05",
    "parameters.rolling_friction.high=0.5",
)
LOW_HIGH = ("low", "high")


@dataclass(frozen=True)
class Grade:
    """One deck to qualify: its workflow, the sets it runs at, and its box overrides."""

    kind: str
    workflow: str
    sets: tuple[str, ...] = ("given",)
    #: ``--set`` overrides, e.g. the gravel box for a smoke workflow whose own differs
    overrides: tuple[str, ...] = ()
    #: the experiment's label, for a workflow with several
    experiment: str | None = None

    @property
    def name(self) -> str:
        return self.experiment or self.kind

    @property
    def path(self) -> Path:
        return REPO / "workflows" / self.workflow


#: Cheapest first, so that a run cut short has the most rows.
GRADES = (
    Grade("drop_test", "drop_test_smoke.yaml", LOW_HIGH, experiment="particle_wall"),
    Grade(
        "drop_test",
        "drop_test_smoke.yaml",
        LOW_HIGH,
        ("parameters.restitution.low=0.1", "parameters.restitution.high=0.95"),
        experiment="particle_particle",
    ),
    Grade("inclined_wall", "inclined_wall_smoke.yaml", LOW_HIGH),
    Grade("bulk_density", "bulk_density_smoke.yaml", LOW_HIGH, GRAVEL_BOX),
    Grade("confined_compression", "confined_compression_smoke.yaml", LOW_HIGH),
    Grade("discharge", "discharge_smoke.yaml"),
    Grade("rotating_drum", "rotating_drum_smoke.yaml", LOW_HIGH, GRAVEL_BOX),
    Grade("penetration", "penetration_smoke.yaml"),
    Grade("cone", "cone_smoke.yaml"),
    Grade("shear_box", "shear_box_smoke.yaml"),
    Grade("funnel", "funnel_smoke.yaml", LOW_HIGH, GRAVEL_BOX),
    #: the calibration grade (its box is the gravel's already); bench/README.md has the
    #: smoke deck's row as "before"
    Grade("direct_shear", "direct_shear.yaml", LOW_HIGH),
)


def finite(value) -> bool:
    """A number, not NaN (qualify.json writes NaN as null)."""
    return value is not None and math.isfinite(value)


def band_met(verdict: dict, mean: float, relative: bool) -> float:
    """The band at which this deck's scatter and deviation are each within half of it:
    twice the worst of seed std and |deviation| (plus 2 se where unresolved); relative
    bands as a fraction of the mean."""
    worst = max((s for s in verdict["seed_std"].values() if finite(s)), default=math.nan)
    for d in verdict["deviations"]:
        if not finite(d["deviation"]):
            continue
        size = abs(d["deviation"]) + (2 * d["se"] if d["status"] == "unresolved" else 0.0)
        worst = max(worst, size)
    met = 2 * worst
    return met / abs(mean) if relative and mean else met


def repeats_needed(verdict: dict) -> float:
    """Seeds a calibration must average per set for the mean's scatter to be half the lab
    band at that set: (seed std / half band)^2, rounded up, the worst set (the deviation
    is not averaged away)."""
    needed = [
        (std / (0.5 * verdict["band_at"][s])) ** 2
        for s, std in verdict["seed_std"].items()
        if finite(std) and finite(verdict["band_at"].get(s)) and verdict["band_at"][s] > 0
    ]
    return float(max(1, math.ceil(max(needed)))) if needed else math.nan


def rows_of(data: dict, workflow: str) -> list[dict]:
    """The grade rows of one qualification's qualify.json."""
    costs = [c for c in data["costs"] if c["rung"] == "as given" and c["complete"]]
    steps = [c["particle_steps"] for c in costs if finite(c["particle_steps"])]
    walls = [c["wall_time_s"] for c in costs if finite(c["wall_time_s"])]
    rows = []
    for measure, v in data["verdicts"].items():
        relative = LAB_BANDS[measure].relative
        means = [m for m in v["mean"].values() if finite(m)]
        mean = sum(means) / len(means) if means else math.nan
        worst_rung = max(
            (d for d in v["deviations"] if finite(d["deviation"])),
            key=lambda d: abs(d["deviation"]),
            default=None,
        )
        rows.append(
            {
                "experiment": data["experiment"],
                "workflow": workflow,
                "measure": measure,
                "band": v["band"],
                "sets": list(data["sets"]),
                "mean": mean,
                "seed_std": v["seed_std"],
                "worst_deviation": None
                if worst_rung is None
                else {k: worst_rung[k] for k in ("rung", "set", "deviation", "se", "status")},
                "change_bands": v["change_bands"],
                "band_met": band_met(v, mean, relative),
                "repeats_needed": repeats_needed(v),
                "lab_band": LAB_BANDS[measure].value,
                "relative": relative,
                "particle_steps": sum(steps) / len(steps) if steps else math.nan,
                "wall_s": sum(walls) / len(walls) if walls else math.nan,
                "verdict": v["verdict"],
                "reasons": v["reasons"],
            }
        )
    return rows


def shown(value: float, relative: bool) -> str:
    if not finite(value):
        return "-"
    return f"+-{100 * value:.2g} %" if relative else f"+-{value:.2g}"


def markdown(rows: list[dict]) -> str:
    head = [
        "experiment",
        "deck",
        "cost per run",
        "measure",
        "lab band",
        "seed std",
        "worst deviation",
        "change (bands)",
        "band met",
        "repeats for scatter",
        "verdict",
    ]
    body = []
    for r in rows:
        d = r["worst_deviation"]
        body.append(
            [
                r["experiment"],
                f"`{r['workflow']}`",
                f"{r['particle_steps']:.2g} p-steps, {r['wall_s']:.0f} s",
                r["measure"],
                r["band"],
                " / ".join(f"{s:.3g}" if finite(s) else "-" for s in r["seed_std"].values()),
                "-"
                if d is None
                else f"{d['rung']} ({d['set']}): {d['deviation']:+.3g} +- {d['se']:.2g}"
                + {"unresolved": " (u)", "fail": " (x)"}.get(d["status"], ""),
                f"{r['change_bands']:.1f}" if finite(r["change_bands"]) else "one set",
                shown(r["band_met"], r["relative"]),
                f"{r['repeats_needed']:.0f}" if finite(r["repeats_needed"]) else "-",
                r["verdict"],
            ]
        )
    return markdown_table(head, body)


def plot(rows: list[dict], path: Path) -> Path:
    """Band met over lab band per measure (log axis): at or below 1 the deck qualifies."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    usable = [r for r in rows if finite(r["band_met"])]
    labels = [f"{r['measure']}\n{Path(r['workflow']).stem}" for r in usable]
    ratios = [r["band_met"] / r["lab_band"] for r in usable]
    fig, ax = plt.subplots(figsize=(max(6, 0.55 * len(usable) + 2), 4.5))
    colours = ["tab:green" if r["verdict"] == "qualifies" else "tab:red" for r in usable]
    ax.bar(range(len(usable)), ratios, color=colours)
    ax.axhline(1.0, color="k", lw=1, ls="--", label="lab band (qualifies at or below)")
    ax.set_yscale("log")
    ax.set_xticks(range(len(usable)), labels, rotation=70, ha="right", fontsize=7)
    ax.set_ylabel("band met / lab band")
    ax.set_title("The band each deck's scatter and deviation meet (5 seeds)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--only", nargs="*", default=None, help="experiment kinds to run")
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, default=OUT)
    parser.add_argument("--report-only", action="store_true")
    parser.add_argument(
        "--prior", nargs="*", type=Path, default=[], help="qualify.json files to table too"
    )
    args = parser.parse_args(argv)
    rows: list[dict] = []
    for grade in GRADES:
        folder = args.out / grade.name
        report = folder / "qualify" / grade.name / "qualify.json"
        selected = args.only is None or grade.kind in args.only or grade.name in args.only
        if selected and not args.report_only:
            qualify(
                grade.path,
                grade.experiment,
                overrides=list(grade.overrides),
                seeds=args.seeds,
                sets=list(grade.sets),
                out=folder,
                workers=args.workers,
                command=f"bench/qualify_all.py --only {grade.name}",
            )
        if report.exists():
            rows += rows_of(json.loads(report.read_text()), grade.workflow)
    for prior in args.prior:
        data = json.loads(prior.read_text())
        rows += rows_of(data, Path(data["workflow"]).name)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "grades.json").write_text(json.dumps(rows, indent=1, default=float))
    table = markdown(rows)
    (args.out / "grades.md").write_text(table + "\n")
    if rows:
        plot(rows, args.out / "grades.png")
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
