"""Seed scatter of the direct shear's friction angles, re-measured from the stored shear
curves of finished runs (no engine): each ledger's complete runs grouped by deck (cell
size, Young's modulus, time-step fraction) and friction corner, measured with the
current estimator (orchestrator/measures/shear.py) and, for comparison, with the one it
replaced (peak shear stress over the mean normal stress, free Mohr-Coulomb intercept).
Also the particles per cell, the cost per run (wall time, particle-steps from the engine
log), the largest overlap, and the plane's normal stress over the lid's at the end.

    .venv/bin/python bench/direct_shear_scatter.py LEDGER_DIR [LEDGER_DIR ...]

where LEDGER_DIR holds ledger.sqlite and runs/ (a `demcal qualify --out` folder).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sqlite3
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
from tables import markdown

from orchestrator.experiments.direct_shear import DirectShear, DirectShearGeometry
from orchestrator.inputs.contact import Contact
from orchestrator.inputs.material import Material
from orchestrator.io.series import read_series
from orchestrator.measures.shear import yield_locus

MEASURED = ("phi", "residual", "phi_old", "residual_old")
LOOP = re.compile(r"Loop time of \S+ on \d+ procs for (\d+) steps with (\d+) atoms")


def particle_steps(log: Path) -> float:
    """Sum over the engine's runs of steps x atoms, from log.liggghts."""
    return float(sum(int(s) * int(n) for s, n in LOOP.findall(log.read_text())))


def old_estimate(outputs: dict, cells: int, smoothing: int) -> tuple[float, float]:
    """The replaced estimator: smoothed peak shear stress and last-quarter mean over the
    mean normal stress after the first tenth of the travel, free intercept."""
    s = outputs["shear"]
    travel = s[-1] - s[0]
    loaded, tail = s >= s[0] + 0.1 * travel, s >= s[-1] - 0.25 * travel
    sigma = [outputs[f"normal_{k}"][loaded].mean() for k in range(1, cells + 1)]
    window = np.ones(smoothing) / smoothing
    peak = [np.convolve(outputs[f"tau_{k}"], window, "valid").max() for k in range(1, cells + 1)]
    residual = [outputs[f"tau_{k}"][tail].mean() for k in range(1, cells + 1)]
    return (
        yield_locus(sigma, peak).friction_angle_deg,
        yield_locus(sigma, residual).friction_angle_deg,
    )


def runs_of(folder: Path) -> list[dict]:
    db = sqlite3.connect(folder / "ledger.sqlite")
    rows = db.execute("select id, seed, wall_time_s, measures from runs where status='complete'")
    found = []
    for run_id, seed, wall, measures in rows:
        run_dir = folder / "runs" / run_id
        spec = json.loads((run_dir / "spec.json").read_text())
        if spec["experiment"] != "direct_shear":
            continue
        g = DirectShearGeometry.model_validate(spec["geometry"])
        view = SimpleNamespace(
            geometry=g,
            material=Material.model_validate(spec["material"]),
            contact=Contact.model_validate(spec["contact"]),
        )
        outputs = read_series(run_dir / "shear.txt")
        new = DirectShear().evaluate(outputs, view)
        cells = len(g.normal_stresses)
        n = len(outputs["shear"])
        old = old_estimate(outputs, cells, max(1, round(0.05 * n)))
        end = [outputs[f"normal_{k}"][-n // 10 :].mean() for k in range(1, cells + 1)]
        travel = g.shear_fraction * g.width_diameters * 2 * view.material.max_radius
        particles = int(LOOP.findall((run_dir / "log.liggghts").read_text())[-1][1])
        found.append(
            {
                "deck": (
                    f"{g.width_diameters:g}x{g.height_diameters:g} d, "
                    f"E {spec['material']['youngs_modulus']:.0e}, "
                    f"dt {spec['fidelity']['timestep_fraction']:g}, "
                    f"travel {1e3 * travel:.0f} mm"
                ),
                "corner": (
                    spec["contact"]["sliding_friction"],
                    spec["contact"]["rolling_friction"],
                ),
                "seed": seed,
                "per_cell": particles // cells,
                "phi": new["internal_friction_angle_deg"],
                "residual": new["residual_friction_angle_deg"],
                "phi_old": old[0],
                "residual_old": old[1],
                "wall_s": wall,
                "particle_steps": particle_steps(run_dir / "log.liggghts"),
                "overlap": json.loads(measures).get("max_overlap_ratio", math.nan),
                "load_ratio": float(np.mean(np.array(end) / np.array(g.normal_stresses))),
            }
        )
    return found


def std(values) -> float:
    return float(np.std(values, ddof=1)) if len(values) > 1 else math.nan


def table(runs: list[dict]) -> tuple[str, list[dict]]:
    groups: dict[tuple, list[dict]] = {}
    for r in runs:
        groups.setdefault((r["deck"], r["corner"]), []).append(r)
    rows, body = [], []
    for (deck, corner), rs in sorted(groups.items()):
        row = {
            "deck": deck,
            "corner": corner,
            "seeds": len(rs),
            "per_cell": rs[0]["per_cell"],
            **{
                f"{m}_{k}": f(r[m] for r in rs)
                for m in ("phi", "residual", "phi_old", "residual_old")
                for k, f in (
                    ("mean", lambda v: float(np.mean(list(v)))),
                    ("std", lambda v: std(list(v))),
                )
            },
            "wall_s": float(np.mean([r["wall_s"] for r in rs])),
            "particle_steps": float(np.mean([r["particle_steps"] for r in rs])),
            "overlap_max": max(r["overlap"] for r in rs),
            "load_ratio": float(np.mean([r["load_ratio"] for r in rs])),
        }
        rows.append(row)
        body.append(
            [
                deck,
                f"{corner[0]:g} / {corner[1]:g}",
                str(row["seeds"]),
                str(row["per_cell"]),
                f"{row['phi_mean']:.1f} +- {row['phi_std']:.2f}",
                f"{row['residual_mean']:.1f} +- {row['residual_std']:.2f}",
                f"{row['phi_old_mean']:.1f} +- {row['phi_old_std']:.2f}",
                f"{row['residual_old_mean']:.1f} +- {row['residual_old_std']:.2f}",
                f"{row['wall_s']:.0f} s, {row['particle_steps']:.2g}",
                f"{100 * row['overlap_max']:.1f} %",
                f"{row['load_ratio']:.2f}",
            ]
        )
    head = [
        "deck",
        "sliding / rolling",
        "seeds",
        "particles a cell",
        "phi (deg)",
        "residual (deg)",
        "phi, old estimator",
        "residual, old estimator",
        "cost a run",
        "max overlap",
        "plane / lid stress at end",
    ]
    return markdown(head, body), rows


def plot(rows: list[dict], path: Path) -> Path:
    """Seed std of both angles against particles a cell, log-log: one line per deck
    family (the deck less its width) and corner, with the half-band line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    families: dict[tuple, list[dict]] = {}
    for r in rows:
        family = r["deck"].split(", ", 1)[1].rsplit(", travel", 1)[0]
        height = r["deck"].split(" d,")[0].split("x")[1]
        families.setdefault((f"{height} d tall, {family}", r["corner"]), []).append(r)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for ax, measure in zip(axes, ("phi", "residual"), strict=True):
        for (family, corner), rs in sorted(families.items()):
            rs = sorted(rs, key=lambda r: r["per_cell"])
            ax.loglog(
                [r["per_cell"] for r in rs],
                [r[f"{measure}_std"] for r in rs],
                "-o" if corner[0] < 0.5 else "--s",
                label=f"{family}; sliding/rolling {corner[0]:g}/{corner[1]:g}",
            )
        ax.axhline(0.75, color="k", lw=1, ls=":", label="half the +-1.5 deg band")
        ax.set_xlabel("particles a cell (after the strike-off)")
        ax.set_title({"phi": "internal friction angle", "residual": "residual angle"}[measure])
    axes[0].set_ylabel("seed std, 5 seeds (deg)")
    axes[1].legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("folders", nargs="+", type=Path)
    parser.add_argument("--json", type=Path, default=None)
    parser.add_argument("--plot", type=Path, default=None)
    args = parser.parse_args(argv)
    runs = [r for folder in args.folders for r in runs_of(folder)]
    text, rows = table(runs)
    print(text)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1, default=str))
    if args.plot:
        plot(rows, args.plot)
    return 0


if __name__ == "__main__":
    sys.exit(main())
