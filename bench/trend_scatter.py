"""Paired-seed scatter of every smoke trend test (issue 20, item 3).

Each trend of tests/smoke/ (measure A at setting x1 against x2) runs at both settings
with the same engine seeds 1..N (the smoke workflows' seed is 1, so seed 1 is the run
the test has always made). Per measure: the paired differences x2 - x1 (or the ratio,
for the trends a test asserts as a ratio), their mean, standard deviation and standard
error, and the margin a test may assert at n seeds: mean - 3 SE(n). Runs are cached in
a ledger per trend and setting (default /tmp/demcal-bench/trends), so a second call
only prints. Writes bench/out/trend_scatter.json.

    python bench/trend_scatter.py [--seeds 5] [--trends shear_box lifting_cylinder]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time

from ladder_bench import BENCH_OUT, REPO, SCRATCH

RUNNING = ("rolling_friction", (0.1, 0.4), ["sliding_friction=0.5"])
HEAVY = ["material.radius=0.02", "material.density=7800", "experiments.0.geometry.lift_speed=0.2"]
AS_SPHERES = [
    "material.shape=sphere",
    "material.overlap=null",
    "contact.rolling_friction=0",
    "contact.wall_rolling_friction=0",
]
SJKR = ["contact.cohesion_model=sjkr", "contact.cohesion_energy_density=1e5"]

#: name -> (workflow, {setting label: overrides}, {measure: "diff" | "ratio"}); the
#: difference or ratio is always the second setting against the first.
TRENDS: dict[str, tuple[str, dict[str, list[str]], dict[str, str]]] = {
    "shear_box": (
        "shear_box",
        {
            "rf0.1": ["rolling_friction=0.1", *RUNNING[2]],
            "rf0.4": ["rolling_friction=0.4", *RUNNING[2]],
        },
        {"shear_angle_deg": "diff", "mass_remaining_kg": "ratio"},
    ),
    "lifting_cylinder": (
        "lifting_cylinder",
        {
            "rf0.1": ["rolling_friction=0.1", *RUNNING[2]],
            "rf0.4": ["rolling_friction=0.4", *RUNNING[2]],
        },
        {"aor_deg": "diff"},
    ),
    "draw_down": (
        "draw_down",
        {
            "rf0.1": ["rolling_friction=0.1", *RUNNING[2]],
            "rf0.4": ["rolling_friction=0.4", *RUNNING[2]],
        },
        {"aor_lower_deg": "diff", "shear_angle_upper_deg": "diff", "mass_upper_kg": "ratio"},
    ),
    "funnel": (
        "funnel",
        {
            "rf0.1": ["rolling_friction=0.1", *RUNNING[2]],
            "rf0.4": ["rolling_friction=0.4", *RUNNING[2]],
        },
        {"aor_deg": "diff"},
    ),
    "cone": (
        "cone",
        {
            "rf0.1": ["rolling_friction=0.1", *RUNNING[2]],
            "rf0.4": ["rolling_friction=0.4", *RUNNING[2]],
        },
        {"drained_aor_deg": "diff", "mass_remaining_kg": "ratio"},
    ),
    "rotating_drum": (
        "rotating_drum",
        {"mu0.2": ["sliding_friction=0.2"], "mu0.7": ["sliding_friction=0.7"]},
        {"dynamic_aor_deg": "diff"},
    ),
    "bulk_density": (
        "bulk_density",
        {"mu0.7": ["sliding_friction=0.7"], "mu0.2": ["sliding_friction=0.2"]},
        {"core_packing_fraction": "diff", "packing_fraction": "diff", "bulk_density_kg_m3": "diff"},
    ),
    "direct_shear": (
        "direct_shear",
        {"mu0.2": ["sliding_friction=0.2"], "mu0.7": ["sliding_friction=0.7"]},
        {"internal_friction_angle_deg": "diff"},
    ),
    "direct_shear_sjkr": (
        "direct_shear",
        {"mu0.2": ["sliding_friction=0.2"], "mu0.2+sjkr": ["sliding_friction=0.2", *SJKR]},
        {"cohesion_pa": "diff"},
    ),
    "discharge": (
        "discharge",
        {
            "d0.04": ["experiments.0.geometry.orifice_diameter=0.04"],
            "d0.03": ["experiments.0.geometry.orifice_diameter=0.03"],
        },
        {"mass_flow_rate_kg_s": "ratio", "discharge_time_s": "diff", "mass_remaining_kg": "diff"},
    ),
    "confined_compression": (
        "confined_compression",
        {"E5e6": ["youngs_modulus=5e6"], "E2e7": ["youngs_modulus=2e7"]},
        {
            "bulk_stiffness_loading_pa": "ratio",
            "bulk_stiffness_unloading_pa": "ratio",
            "max_strain": "diff",
        },
    ),
    "shapes": (
        "tri_pyramid",
        {"spheres": AS_SPHERES, "clumps": []},
        {"aor_deg": "diff"},
    ),
    "periodic_depth": (
        "draw_down",
        {"periodic": ["fidelity.periodic_depth=true"], "walled": []},
        {"shear_angle_upper_deg": "diff"},
    ),
    "stability": (
        "lifting_cylinder",
        {
            "E1e8": [*HEAVY, "material.youngs_modulus=1e8"],
            "E5e6": [*HEAVY, "material.youngs_modulus=5e6"],
        },
        {"max_overlap_ratio": "ratio"},
    ),
}


def run_setting(kind: str, overrides: list[str], seeds: int, out) -> list[dict]:
    """The ledger rows of ``seeds`` repeats (seeds 1..n) of one setting, in seed order."""
    from orchestrator.sweep.launcher import run_sweep

    workflow = REPO / "workflows" / f"{kind}_smoke.yaml"
    report = run_sweep(workflow, overrides, out=out, points=[{}], repeats=seeds, workers=1)
    return sorted(report.rows, key=lambda row: row["seed"])


def summary(values: list[float], seeds: int) -> dict:
    mean = statistics.fmean(values)
    sd = statistics.stdev(values) if len(values) > 1 else math.nan
    se = sd / math.sqrt(len(values))
    return {
        "values": values,
        "mean": mean,
        "sd": sd,
        "se": se,
        "mean_minus_3se": mean - 3 * se,
        "n": len(values),
    }


def trend(name: str, seeds: int, root) -> dict:
    kind, settings, measures = TRENDS[name]
    by_setting = {}
    for label, overrides in settings.items():
        out = root / name / label
        start = time.monotonic()
        rows = run_setting(kind, overrides, seeds, out)
        per_seed = {}
        for row in rows:
            per_seed[row["seed"]] = row
        by_setting[label] = {
            "rows": per_seed,
            "wall_s": time.monotonic() - start,
            "run_wall_s": [row["wall_time_s"] for row in rows if row.get("wall_time_s")],
        }
    first, second = list(settings)
    common = sorted(set(by_setting[first]["rows"]) & set(by_setting[second]["rows"]))
    result = {"kind": kind, "settings": settings, "measures": {}, "failed": []}
    for label in settings:
        for seed, row in by_setting[label]["rows"].items():
            if row["status"] != "complete":
                result["failed"].append([label, seed, row.get("failure_kind")])
        result.setdefault("run_wall_s", {})[label] = by_setting[label]["run_wall_s"]
    for measure, how in measures.items():
        pairs = []
        raw = {first: [], second: []}
        for seed in common:
            a, b = (by_setting[label]["rows"][seed] for label in (first, second))
            if a["status"] != "complete" or b["status"] != "complete":
                continue
            x, y = a["measures"][measure], b["measures"][measure]
            if not (math.isfinite(x) and math.isfinite(y)):
                result["failed"].append(["non-finite", seed, measure, x, y])
                continue
            raw[first].append(x)
            raw[second].append(y)
            pairs.append(y / x if how == "ratio" else y - x)
        result["measures"][measure] = {"how": how, **summary(pairs, seeds), "raw": raw}
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--trends", nargs="+", default=list(TRENDS))
    parser.add_argument("--out", default=str(SCRATCH / "trends"))
    args = parser.parse_args()
    from pathlib import Path

    root = Path(args.out)
    target = BENCH_OUT / "trend_scatter.json"
    results = json.loads(target.read_text()) if target.exists() else {}
    for name in args.trends:
        results[name] = trend(name, args.seeds, root)
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(json.dumps(results, indent=1, default=str))
        for measure, s in results[name]["measures"].items():
            print(
                f"{name:22s} {measure:30s} {s['how']:5s} {s['mean']:.4g} +- sd {s['sd']:.3g}"
                f" se {s['se']:.3g} (n {s['n']}) -> margin <= {s['mean_minus_3se']:.4g}"
                f"  values {[round(v, 4) for v in s['values']]}",
                flush=True,
            )
        walls = results[name]["run_wall_s"]
        print(f"{name:22s} run wall s {json.dumps(walls)} failed {results[name]['failed']}")


if __name__ == "__main__":
    main()
