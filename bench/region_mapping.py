"""GSMC with and without region mapping, side by side under scatter.

While the verdict is ambiguous GSMC spends half of each batch on the region's undecided
edge (orchestrator/calibrate/acquire.py, ``map_region``). This runs bench/noise.py's
analytic cases for GSMC (budget 30 runs, batches of 2) with mapping on and off,
interleaved case by case, and counts per problem and scatter: the truth inside the
reported region, the truth not excluded, answers truly in band, and ``unique`` verdicts
on the ill-posed problem (whose bands meet along a valley: ``unique`` there is wrong).

    .venv/bin/python bench/region_mapping.py      # ~45 min of one core; resumable
    .venv/bin/python bench/region_mapping.py --chart-only

Writes bench/out/region_mapping.{md,png}; bench/out/region_mapping.jsonl holds every
case as it ends (delete it to start afresh).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

import noise  # noqa: E402
from tables import aligned, markdown  # noqa: E402

#: (problem, scatter as a share of the band), most telling first.
CASES = (
    ("ill_posed", 2.0),
    ("three", 2.0),
    ("ill_posed", 1.0),
    ("crossing", 2.0),
    ("crossing", 0.0),
    ("three", 1.0),
)
SEEDS = (0, 1, 2, 3, 4)
VARIANTS = {"without mapping": False, "with mapping": True}


def run_all(log: Path) -> list[dict]:
    done = [json.loads(line) for line in log.read_text().splitlines()] if log.exists() else []
    seen = {(c["variant"], c["problem"], c["scatter"], c["seed"]) for c in done}
    with log.open("a") as out:
        for name, scatter in CASES:
            for seed in SEEDS:
                for variant, on in VARIANTS.items():
                    if (variant, name, scatter, seed) in seen:
                        continue
                    case = noise.case("gsmc", name, scatter, seed, map_region=on)
                    case["variant"] = variant
                    out.write(json.dumps(case, default=float) + "\n")
                    out.flush()
                    done.append(case)
                    print(variant, name, scatter, seed, case["truth_in_region"], flush=True)
    return done


def summary(cases: list[dict]) -> list[dict]:
    rows = []
    for name, scatter in CASES:
        for variant in VARIANTS:
            mine = [
                c
                for c in cases
                if (c["variant"], c["problem"], c["scatter"]) == (variant, name, scatter)
            ]
            if not mine:
                continue
            rows.append(
                {
                    "problem": name,
                    "scatter": scatter,
                    "variant": variant,
                    "cases": len(mine),
                    "truth_in_region": sum(bool(c["truth_in_region"]) for c in mine),
                    "truth_not_excluded": sum(bool(c["truth_not_excluded"]) for c in mine),
                    "in_band": sum(bool(c["in_band"]) for c in mine),
                    "unique": sum(c["verdict"] == "unique" for c in mine),
                    "runs": float(np.median([c["runs"] for c in mine])),
                    "region_span": float(
                        np.median([max(c["region_spans"].values() or [0.0]) for c in mine])
                    ),
                }
            )
    return rows


def chart(rows: list[dict], path: Path) -> None:
    groups = list(dict.fromkeys((r["problem"], r["scatter"]) for r in rows))
    fig, axis = plt.subplots(figsize=(10, 4), constrained_layout=True)
    width = 0.38
    for k, variant in enumerate(VARIANTS):
        mine = {(r["problem"], r["scatter"]): r for r in rows if r["variant"] == variant}
        at = np.arange(len(groups)) + (k - 0.5) * width
        share = [mine[g]["truth_in_region"] / mine[g]["cases"] if g in mine else 0 for g in groups]
        axis.bar(at, share, width, label=variant, color=f"C{k}")
        for x, g in zip(at, groups, strict=True):
            if g in mine and g[0] == "ill_posed":
                axis.text(x, 0.02, f"{mine[g]['unique']} unique", ha="center", fontsize=7)
    axis.set_xticks(range(len(groups)), [f"{p}\nscatter {s:g} x band" for p, s in groups])
    axis.set_ylabel("share of seeds with the truth in the region")
    axis.set_ylim(0, 1.05)
    axis.set_title("GSMC under scatter: the region holds the truth (5 seeds each)")
    axis.legend()
    fig.savefig(path, dpi=110)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=HERE / "out")
    parser.add_argument("--chart-only", action="store_true")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    log = args.out / "region_mapping.jsonl"
    cases = (
        [json.loads(line) for line in log.read_text().splitlines()]
        if args.chart_only
        else run_all(log)
    )
    rows = summary(cases)
    heads = ["problem", "scatter", "variant", "truth in region", "not excluded", "in band"]
    heads += ["unique", "median runs", "median widest span"]
    body = [
        [
            r["problem"],
            f"{r['scatter']:g}",
            r["variant"],
            f"{r['truth_in_region']}/{r['cases']}",
            f"{r['truth_not_excluded']}/{r['cases']}",
            f"{r['in_band']}/{r['cases']}",
            f"{r['unique']}/{r['cases']}",
            f"{r['runs']:g}",
            f"{r['region_span']:.2f}",
        ]
        for r in rows
    ]
    print(aligned(heads, body))
    (args.out / "region_mapping.md").write_text(markdown(heads, body) + "\n")
    chart(rows, args.out / "region_mapping.png")
    print(f"wrote {args.out}/region_mapping.{{md,png}}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
