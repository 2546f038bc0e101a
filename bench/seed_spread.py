"""Seed-to-seed spread of every measure at a fixed parameter set (issue 8).

Each experiment's smoke workflow (workflows/<kind>_smoke.yaml) at its own values, with
``--seeds`` engine seeds (default 5), through the sweep (cached in a ledger). For every
numeric measure: mean, standard deviation, coefficient of variation, range. This is the
noise the GP surfaces must carry and the factorial bands must be widened by, and the
floor under any fidelity tolerance. Writes bench/out/seed_spread.json.

    python bench/seed_spread.py [--seeds 5] [--kinds lifting_cylinder rotating_drum]
"""

from __future__ import annotations

import argparse
import math

import numpy as np
from ladder_bench import REPO, SCRATCH, markdown, write_json

DEFAULT_KINDS = ("lifting_cylinder", "rotating_drum")


def spread(kind: str, seeds: int, out) -> list[dict]:
    from orchestrator.sweep.launcher import run_sweep

    workflow = REPO / "workflows" / f"{kind}_smoke.yaml"
    report = run_sweep(workflow, out=out, points=[{}], repeats=seeds, workers=1)
    rows = []
    for label in dict.fromkeys(r["label"] for r in report.rows):
        runs = [r for r in report.rows if r["label"] == label]
        complete = [r for r in runs if r["status"] == "complete"]
        measures = dict.fromkeys(m for r in complete for m in r["measures"])
        for m in measures:
            values = [r["measures"][m] for r in complete]
            if not all(isinstance(v, int | float) for v in values):
                continue
            v = np.asarray(values, dtype=float)
            mean, std = float(v.mean()), float(v.std(ddof=1)) if len(v) > 1 else math.nan
            rows.append(
                {
                    "experiment": label,
                    "measure": m,
                    "runs": f"{len(complete)}/{len(runs)}",
                    "mean": mean,
                    "std": std,
                    "cv_%": 100 * std / abs(mean) if mean else math.nan,
                    "min": float(v.min()),
                    "max": float(v.max()),
                    "wall_s": float(np.mean([r["wall_time_s"] for r in complete])),
                }
            )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--kinds", nargs="+", default=list(DEFAULT_KINDS))
    parser.add_argument("--out", default=str(SCRATCH / "smoke"), help="the sweep ledger")
    args = parser.parse_args()
    results = {}
    for kind in args.kinds:
        results[kind] = spread(kind, args.seeds, args.out)
        print(markdown(results[kind], list(results[kind][0])) if results[kind] else kind)
    write_json("seed_spread", {"seeds": args.seeds, **results})


if __name__ == "__main__":
    main()
