"""The length-scale prior of the response surfaces, chosen on real engine runs.

The staged gravel run's friction stage (tests/unit/calibrate/data/staged_gravel_friction_
runs.csv: 55 complete runs, 39 of them repeats of two sets near its answer, and the
truth's five independent replicates) is refitted per measure with each candidate prior on
the length scales, and scored two ways, side by side in one run:

- z at the truth: the surface's mean there against the replicates' mean, in combined
  standard errors (the replicates are runs no fit has seen);
- leave-one-set-out: every distinct set's runs predicted by a surface fitted to the
  others, as the mean log predictive density per run (higher is better).

    .venv/bin/python bench/surface_prior.py     # table, out/surface_prior.{md,json,png}
    .venv/bin/python bench/surface_prior.py --chart-only
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd
from scipy.stats import norm

matplotlib.use("Agg")
import matplotlib.pyplot as plt

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

from tables import aligned, markdown  # noqa: E402

from orchestrator.calibrate.surrogate import (  # noqa: E402
    LENGTH_SCALE_PRIOR,
    Surface,
    noise_floor,
)

RUNS = HERE.parent / "tests" / "unit" / "calibrate" / "data" / "staged_gravel_friction_runs.csv"
BOX = {"sliding_friction": (0.2, 0.9), "rolling_friction": (0.05, 0.5)}
#: name -> (median, log-sd) of the length scales; None fits them by maximum likelihood.
PRIORS = {
    "maximum likelihood": None,
    "median 0.5, log-sd 0.7": (0.5, 0.7),
    "median 1, log-sd 0.7": (1.0, 0.7),
    "median 1, log-sd 1": (1.0, 1.0),
    "median 2, log-sd 0.7": (2.0, 0.7),
}


def load(path: Path) -> tuple[np.ndarray, np.ndarray, pd.DataFrame]:
    """Unit-cube points, the truth mask and the table."""
    table = pd.read_csv(path, comment="#")
    low, high = (np.array([BOX[n][k] for n in BOX]) for k in (0, 1))
    unit = (table[list(BOX)].to_numpy() - low) / (high - low)
    return unit, (table["kind"] == "truth").to_numpy(), table


def pooled_floor(sets: np.ndarray, values: np.ndarray) -> float:
    """The noise floor a calibration would give the surface: from the pooled repeats."""
    spread = pd.Series(values).groupby(sets).agg(["var", "count"]).dropna()
    dof = int((spread["count"] - 1).sum())
    return noise_floor(np.sqrt(float((spread["var"] * (spread["count"] - 1)).sum()) / dof), dof)


def score(unit, values, sets, truth_at, replicates, prior) -> dict:
    floor = pooled_floor(sets, values)
    surface = Surface(unit, values, min_noise_std=floor, length_scale_prior=prior)
    mean, std = surface.predict_mean(truth_at[None])
    standard_error = replicates.std(ddof=1) / np.sqrt(len(replicates))
    densities = []
    for held in np.unique(sets):
        out = sets == held
        fit = Surface(unit[~out], values[~out], min_noise_std=floor, length_scale_prior=prior)
        m, s = fit.predict(unit[out][:1])
        densities += list(norm.logpdf(values[out], m[0], s[0]))
    return {
        "truth_mean": float(mean[0]),
        "truth_std": float(std[0]),
        "replicates": float(replicates.mean()),
        "z": float((mean[0] - replicates.mean()) / np.hypot(std[0], standard_error)),
        "length_scales": surface.model.kernel_.k1.k2.length_scale.tolist(),
        "lpd": float(np.mean(densities)),
    }


def chart(rows: list[dict], path: Path) -> None:
    """z at the truth (bars, the +-2 band shaded) and the held-out density (dots)."""
    measures = list(dict.fromkeys(r["measure"] for r in rows))
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    width = 0.8 / len(PRIORS)
    for k, label in enumerate(PRIORS):
        mine = [r for r in rows if r["prior"] == label]
        at = np.arange(len(measures)) + (k - (len(PRIORS) - 1) / 2) * width
        left.bar(at, [r["z"] for r in mine], width, label=label, color=f"C{k}")
        right.plot(at, [r["lpd"] for r in mine], "o", label=label, color=f"C{k}")
    left.axhspan(-2, 2, color="0.9", zorder=0)
    left.axhline(0, color="k", lw=0.6)
    left.set_title("surface at the truth - its replicates (combined SE)")
    right.set_title("held-out runs: mean log predictive density (higher is better)")
    for axis in (left, right):
        axis.set_xticks(range(len(measures)), measures)
    left.legend(fontsize=7)
    fig.savefig(path, dpi=110)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=Path, default=RUNS)
    parser.add_argument("--out", type=Path, default=HERE / "out")
    parser.add_argument("--chart-only", action="store_true", help="redraw from the json")
    args = parser.parse_args(argv)
    saved = args.out / "surface_prior.json"
    if args.chart_only:
        chart(json.loads(saved.read_text()), args.out / "surface_prior.png")
        return 0
    unit, truth, table = load(args.runs)
    measures = [c for c in table.columns if c not in ("kind", *BOX)]
    sets = np.array([f"{a:.6f},{b:.6f}" for a, b in unit[~truth]])
    rows = []
    for name in measures:
        for label, prior in PRIORS.items():
            result = score(
                unit[~truth],
                table.loc[~truth, name].to_numpy(),
                sets,
                unit[truth][0],
                table.loc[truth, name].to_numpy(),
                prior,
            )
            rows.append({"measure": name, "prior": label, **result})
    heads = ["measure", "prior", "at the truth", "replicates", "z", "length scales", "LOSO lpd"]
    body = [
        [
            r["measure"],
            r["prior"] + (" (used)" if PRIORS[r["prior"]] == LENGTH_SCALE_PRIOR else ""),
            f"{r['truth_mean']:.1f} +- {r['truth_std']:.1f}",
            f"{r['replicates']:.1f}",
            f"{r['z']:+.1f}",
            ", ".join(f"{v:.2g}" for v in r["length_scales"]),
            f"{r['lpd']:.3f}",
        ]
        for r in rows
    ]
    print(aligned(heads, body))
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "surface_prior.md").write_text(markdown(heads, body) + "\n")
    saved.write_text(json.dumps(rows, indent=1))
    chart(rows, args.out / "surface_prior.png")
    print(f"wrote {args.out}/surface_prior.{{md,json,png}}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
