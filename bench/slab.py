"""Walled slab against periodic slab for the plane tests (fidelity.periodic_depth).

The draw-down and shear-box smoke workflows (workflows/<kind>_smoke.yaml) model a thin
slice of the rig across its depth. Walled: frictional front and back plane walls, whose
friction the angles carry. Periodic: the same depth as a periodic slice of an endless
rig, no walls. Each runs at the workflow's values with ``--seeds`` engine seeds through
the sweep (cached in a ledger under /tmp/demcal-bench/slab). Per experiment and variant:
mean and seed spread (sample standard deviation) of every measure, particles,
particle-steps (the engine's work, free of machine load) and wall time.
Writes bench/out/slab.json and the chart bench/out/slab.png.

    python bench/slab.py [--seeds 3] [--workers 2] [--kinds draw_down shear_box]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
from ladder_bench import BENCH_OUT, REPO, SCRATCH, markdown, write_json

DEFAULT_KINDS = ("draw_down", "shear_box")
VARIANTS = {"walled": [], "periodic": ["fidelity.periodic_depth=true"]}
#: The measures the chart shows, per experiment (the angles walls act on).
CHARTED = {
    "draw_down": ("shear_angle_upper_deg", "aor_lower_deg"),
    "shear_box": ("shear_angle_deg",),
}


def engine_cost(run_dir: Path) -> tuple[int, int]:
    """Particles inserted and particle-steps integrated, from the run's engine log."""
    from orchestrator.io.enginelog import parse_log, read_particle_steps
    from orchestrator.layout import LOG_NAME

    log = run_dir / LOG_NAME
    return parse_log(log.read_text()).inserted, read_particle_steps(log)


def variant_runs(kind: str, variant: str, seeds: int, workers: int, ledger: Path) -> list[dict]:
    """The ledger rows of ``seeds`` runs of one experiment's smoke workflow in one variant."""
    from orchestrator.sweep.launcher import run_sweep

    workflow = REPO / "workflows" / f"{kind}_smoke.yaml"
    report = run_sweep(
        workflow, VARIANTS[variant], out=ledger, points=[{}], repeats=seeds, workers=workers
    )
    return report.rows


def summary(kind: str, variant: str, rows: list[dict], ledger: Path) -> dict:
    """Mean and seed spread of every numeric measure, wall time and particle count."""
    complete = [r for r in rows if r["status"] == "complete"]
    costs = np.array([engine_cost(ledger / r["run_dir"]) for r in complete], dtype=float)
    result = {
        "experiment": kind,
        "variant": variant,
        "runs": f"{len(complete)}/{len(rows)}",
        "particles": float(costs[:, 0].mean()),
        "particle_steps": float(costs[:, 1].mean()),
        "wall_s": float(np.mean([r["wall_time_s"] for r in complete])),
    }
    for name in dict.fromkeys(m for r in complete for m in r["measures"]):
        values = [r["measures"][name] for r in complete]
        if isinstance(values[0], bool) or not all(isinstance(v, int | float) for v in values):
            continue
        v = np.asarray(values, dtype=float)
        result[name] = float(v.mean())
        result[f"{name}_spread"] = float(v.std(ddof=1)) if len(v) > 1 else math.nan
        result[f"{name}_seeds"] = [float(x) for x in v]
    return result


def chart(results: list[dict], path: Path) -> Path:
    """Angles (mean with the seed spread as error bar, each seed a dot) and wall time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [(kind, m) for kind in CHARTED for m in CHARTED[kind]]
    panels = [(k, m) for k, m in panels if any(r["experiment"] == k for r in results)]
    fig, axes = plt.subplots(1, len(panels) + 1, figsize=(3.2 * (len(panels) + 1), 3.6))
    colours = {"walled": "tab:blue", "periodic": "tab:orange"}
    for ax, (kind, measure) in zip(axes, panels, strict=False):
        for k, variant in enumerate(VARIANTS):
            (r,) = [r for r in results if r["experiment"] == kind and r["variant"] == variant]
            ax.errorbar(
                k,
                r[measure],
                yerr=r[f"{measure}_spread"],
                fmt="s",
                ms=8,
                capsize=6,
                color=colours[variant],
            )
            seeds = r[f"{measure}_seeds"]
            ax.plot([k + 0.15] * len(seeds), seeds, "k.", alpha=0.6)
        ax.set_xticks(range(len(VARIANTS)), list(VARIANTS))
        ax.set_xlim(-0.5, len(VARIANTS) - 0.5)
        ax.set_title(f"{kind}\n{measure}", fontsize=9)
        ax.set_ylabel("deg")
    ax = axes[-1]
    labels = [f"{r['experiment']}\n{r['variant']}" for r in results]
    ax.bar(
        range(len(results)),
        [r["wall_s"] for r in results],
        color=[colours[r["variant"]] for r in results],
    )
    ax.set_xticks(range(len(results)), labels, fontsize=7, rotation=30, ha="right")
    ax.set_title("wall time per run", fontsize=9)
    ax.set_ylabel("s")
    fig.suptitle("walled slab vs periodic slab (mean, seed spread, seeds)", fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--kinds", nargs="+", default=list(DEFAULT_KINDS))
    parser.add_argument("--out", default=str(SCRATCH / "slab"), help="the sweep ledgers")
    args = parser.parse_args()
    out = Path(args.out)
    results = []
    for kind in args.kinds:
        for variant in VARIANTS:
            ledger = out / f"{kind}_{variant}"
            rows = variant_runs(kind, variant, args.seeds, args.workers, ledger)
            results.append(summary(kind, variant, rows, ledger))
    columns = ["experiment", "variant", "runs", "particles", "particle_steps", "wall_s"]
    for kind in args.kinds:
        kind_rows = [r for r in results if r["experiment"] == kind]
        masses = [m for m in kind_rows[0] if m.startswith("mass_") and m.endswith("_kg")]
        shown = [*CHARTED.get(kind, ()), *masses]
        print(markdown(kind_rows, columns + [c for m in shown for c in (m, f"{m}_spread")]))
        print()
    write_json("slab", {"seeds": args.seeds, "results": results})
    print(chart(results, BENCH_OUT / "slab.png"))


if __name__ == "__main__":
    main()
