"""Particle shape and scale: what a clump buys and what it costs (issue 10; a benchmark).

Chapter §1.5.1.3 offers two ways to model a homogeneous non-spherical material: spheres
with rolling resistance, or simple clumps of three spheres in a pyramid without it. This
runs both through the sweep machinery:

  shape:  the lifting-cylinder angle of repose for spheres (rolling friction 0.3) and
          tri_pyramid clumps (rolling friction 0; overlap 0.5, and a bumpier 0.2) over a
          few sliding frictions, each with two seeds; and a flow test (the discharge bin:
          mass flow rate and discharge time) for both shapes at two sliding frictions.
  scale:  coarse graining (chapter §1.5.2) of the lifting cylinder at two or three factors,
          for spheres with rolling friction: particle count, cost and angle.

Costs are the sweep's wall time per run, the engine's CPU seconds (the sweep's children,
robust to other users' jobs) and the sphere-steps the engine integrated (from its log,
independent of the machine). Writes bench/out/shapes.json, shapes_aor.png (angle and flow
vs sliding friction for both shapes), shapes_cost.png (cost and count vs scale factor) and
shapes_heap_*.png (a side view of one heap per shape), keeps the sweeps' run directories
in bench/out/shapes-runs, and prints a table. About 2.5 min of engine CPU time.

    python bench/shapes.py [--out bench/out] [--seeds 2] [--replot]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import shutil
import sys
import time
from pathlib import Path

import numpy as np
import yaml

from orchestrator.sweep.launcher import run_sweep
from orchestrator.sweep.results import results_frame

REPO = Path(__file__).resolve().parents[1]
LIFTING = REPO / "workflows" / "lifting_cylinder_smoke.yaml"
DISCHARGE = REPO / "workflows" / "discharge_smoke.yaml"
FRICTIONS = (0.3, 0.5, 0.7)
FLOW_FRICTIONS = (0.3, 0.7)
SCALE_FACTORS = (1.0, 1.5, 2.0)
#: The two shape choices of §1.5.1.3.
SHAPES = {
    "spheres + rolling 0.3": {
        "material": {},
        "contact": {"rolling_friction": 0.3, "wall_rolling_friction": 0.3},
    },
    "tri_pyramid, rolling 0": {
        "material": {"shape": "tri_pyramid", "overlap": 0.5},
        "contact": {"rolling_friction": 0.0, "wall_rolling_friction": 0.0},
    },
}
#: A bumpier clump (neighbours overlapping by a fifth of a diameter), lifting cylinder only.
BUMPY = {
    "tri_pyramid overlap 0.2, rolling 0": {
        "material": {"shape": "tri_pyramid", "overlap": 0.2},
        "contact": {"rolling_friction": 0.0, "wall_rolling_friction": 0.0},
    }
}
#: 200 particles (clumps or spheres) poured and lifted at 0.05 m/s.
LIFTING_GEOMETRY = {"particles": 200, "fill_aspect": 0.6, "lift_speed": 0.05}
#: A bin wide enough for both shapes (the clump's extent is 1.58 sphere radii).
DISCHARGE_GEOMETRY = {"bin_width": 0.08, "fill_height": 0.04, "orifice_diameter": 0.04}
SCALE_REFERENCE_PARTICLES = 800
_LOOP = re.compile(r"Loop time of \S+ on \d+ procs for (\d+) steps with (\d+) atoms")


def workflow(base: Path, shape: dict, geometry: dict, levels, seeds: int, fidelity=None):
    data = yaml.safe_load(base.read_text())
    data["material"] |= shape["material"]
    data["contact"] |= shape["contact"]
    data["experiments"][0]["geometry"] = dict(geometry)
    data["experiments"][0].pop("targets", None)
    data["parameters"] = {"sliding_friction": {"low": 0.1, "high": 0.9}}
    data["design"] = {
        "kind": "full_factorial",
        "levels": {"sliding_friction": list(levels)},
        "repeats": seeds,
    }
    if fidelity:
        data["fidelity"] = {**data.get("fidelity", {}), **fidelity}
    return data


def sphere_steps(run_dir: Path) -> int:
    """Sphere-steps the engine integrated: steps x atoms summed over the log's runs."""
    log = run_dir / "log.liggghts"
    text = log.read_text() if log.exists() else ""
    return sum(int(steps) * int(atoms) for steps, atoms in _LOOP.findall(text))


def sweep(name: str, data: dict, root: Path) -> dict:
    """Run one sweep on one worker; its runs with costs, and the engine CPU it took."""
    out = root / name.replace(" ", "_").replace(",", "")
    cpu_before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_utime
    start = time.perf_counter()
    report = run_sweep(data, out=out, workers=1)
    wall = time.perf_counter() - start
    cpu = resource.getrusage(resource.RUSAGE_CHILDREN).ru_utime - cpu_before
    frame = results_frame(out)
    runs = []
    for row in frame.to_dict("records"):
        row = {k: (None if isinstance(v, float) and np.isnan(v) else v) for k, v in row.items()}
        row["sphere_steps"] = sphere_steps(out / "runs" / row["run_id"])
        runs.append(row)
    failed = [r for r in runs if r["status"] != "complete"]
    if failed:
        print(
            f"{name}: {len(failed)} run(s) failed: {failed[0]['failure_reason']}", file=sys.stderr
        )
    return {
        "name": name,
        "runs": runs,
        "sweep_wall_s": wall,
        "engine_cpu_s": cpu,
        "cpu_s_per_run": cpu / max(1, len(runs)),
        "counts": report.counts,
    }


def bodies(row: dict, spheres_per_particle: int) -> float | None:
    """Particles (clumps or spheres) of a run from its sphere counts."""
    if row.get("particles") is not None:
        return row["particles"] / spheres_per_particle
    counted = [
        row.get(k) for k in ("particles_remaining", "particles_falling", "particles_deleted")
    ]
    if any(v is None for v in counted):
        return None
    return sum(counted) / spheres_per_particle


def by_friction(case: dict, measure: str) -> dict[float, list[float]]:
    grouped: dict[float, list[float]] = {}
    for row in case["runs"]:
        if row["status"] == "complete" and row.get(measure) is not None:
            grouped.setdefault(row["sliding_friction"], []).append(float(row[measure]))
    return dict(sorted(grouped.items()))


def summary_rows(cases: list[dict]) -> list[dict]:
    rows = []
    for case in cases:
        spheres = 3 if "tri_pyramid" in case["name"] else 1
        for mu in sorted({r["sliding_friction"] for r in case["runs"]}):
            runs = [r for r in case["runs"] if r["sliding_friction"] == mu]
            done = [r for r in runs if r["status"] == "complete"]
            measure = "aor_deg" if "aor_deg" in runs[0] else "mass_flow_rate_kg_s"
            values = np.array([r[measure] for r in done if r.get(measure) is not None], float)
            rows.append(
                {
                    "case": case["name"],
                    "sliding_friction": mu,
                    "measure": measure,
                    "mean": float(values.mean()) if len(values) else None,
                    "spread": float(values.max() - values.min()) if len(values) > 1 else None,
                    "runs": len(runs),
                    "complete": len(done),
                    "particles": bodies(done[0], spheres) if done else None,
                    "wall_s": float(np.mean([r["wall_time_s"] for r in done])) if done else None,
                    "sphere_steps": float(np.mean([r["sphere_steps"] for r in done]))
                    if done
                    else None,
                    "cpu_s_per_run": case["cpu_s_per_run"],
                }
            )
    return rows


def plot(shape_cases: list[dict], flow_cases: list[dict], scale_cases: list[dict], out: Path):
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    fig, (ax_aor, ax_flow) = plt.subplots(1, 2, figsize=(11, 4.2))
    for case, marker in zip(shape_cases, "os^", strict=False):
        grouped = by_friction(case, "aor_deg")
        mus = list(grouped)
        means = [np.mean(v) for v in grouped.values()]
        lows = [np.mean(v) - np.min(v) for v in grouped.values()]
        highs = [np.max(v) - np.mean(v) for v in grouped.values()]
        ax_aor.errorbar(
            mus, means, yerr=[lows, highs], marker=marker, capsize=4, label=case["name"]
        )
        for mu, values in grouped.items():
            ax_aor.plot([mu] * len(values), values, ".", color="grey", alpha=0.6)
    ax_aor.set(
        xlabel="sliding friction (particle-particle = particle-wall)",
        ylabel="angle of repose [deg]",
        title="lifting cylinder, 200 particles (bars: seed range)",
    )
    ax_aor.set_ylim(bottom=0)
    ax_aor.legend(loc="lower right", fontsize=8)
    for case, marker in zip(flow_cases, "os", strict=False):
        grouped = by_friction(case, "mass_flow_rate_kg_s")
        ax_flow.plot(
            list(grouped), [np.mean(v) for v in grouped.values()], marker=marker, label=case["name"]
        )
    ax_flow.set(
        xlabel="sliding friction",
        ylabel="mass flow rate [kg/s]",
        title="discharge bin, 8 cm, 4 cm orifice",
    )
    ax_flow.legend()
    fig.tight_layout()
    fig.savefig(out / "shapes_aor.png", dpi=90)
    plt.close(fig)

    fig, (ax_cost, ax_aor) = plt.subplots(1, 2, figsize=(11, 4.2))
    factors = [c["factor"] for c in scale_cases]
    cpu = [c["cpu_s_per_run"] for c in scale_cases]
    steps = [np.mean([r["sphere_steps"] for r in c["runs"]]) / 1e6 for c in scale_cases]
    counts = [
        np.mean([r["particles"] for r in c["runs"] if r.get("particles")]) for c in scale_cases
    ]
    ax_cost.plot(factors, cpu, "o-", label="engine CPU s per run")
    ax_cost.plot(factors, steps, "s--", label="sphere-steps / 1e6")
    ax_cost.set(
        xlabel="coarse-graining factor",
        ylabel="cost",
        yscale="log",
        title="cost vs scale factor (lifting cylinder, spheres + rolling)",
    )
    twin = ax_cost.twinx()
    twin.plot(factors, counts, "^:", color="grey", label="particles")
    twin.set(ylabel="particles", yscale="log")
    ax_cost.legend(loc="upper right")
    twin.legend(loc="center right")
    for case in scale_cases:
        values = [r["aor_deg"] for r in case["runs"] if r["status"] == "complete"]
        ax_aor.plot([case["factor"]] * len(values), values, "o", color="C0")
    ax_aor.set(
        xlabel="coarse-graining factor",
        ylabel="angle of repose [deg]",
        title="angle per seed (same rig)",
    )
    fig.tight_layout()
    fig.savefig(out / "shapes_cost.png", dpi=90)
    plt.close(fig)


def heap_views(cases: list[dict], root: Path, out: Path, friction: float = 0.5) -> None:
    """A side view of one final heap per shape at ``friction``, to see what the runs did."""
    from orchestrator.io.dump import read_dump
    from orchestrator.report.views import plot_side_view

    for case in cases:
        done = [r for r in case["runs"] if r["status"] == "complete"]
        run = next((r for r in done if r["sliding_friction"] == friction), None)
        if run is None:
            continue
        folder = root / case["name"].replace(" ", "_").replace(",", "")
        frame = read_dump(folder / "runs" / run["run_id"] / "final.dump")
        name = case["name"].split(",")[0].replace(" ", "_").replace("+", "and")
        title = f"{case['name']}, sliding {friction}: {run['aor_deg']:.1f} deg"
        plot_side_view(frame, out / f"shapes_heap_{name}.png", title=title, slab=0.012)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "out")
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--replot", action="store_true", help="redraw from shapes.json")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    if args.replot:
        saved = json.loads((args.out / "shapes.json").read_text())
        plot(saved["shape"], saved["flow"], saved["scale"], args.out)
        heap_views(saved["shape"], args.out / "shapes-runs", args.out)
        return 0
    load_before = os.getloadavg()
    root = args.out / "shapes-runs"
    shutil.rmtree(root, ignore_errors=True)
    shape_cases = [
        sweep(name, workflow(LIFTING, shape, LIFTING_GEOMETRY, FRICTIONS, args.seeds), root)
        for name, shape in {**SHAPES, **BUMPY}.items()
    ]
    flow_cases = [
        sweep(
            f"discharge {name}",
            workflow(DISCHARGE, shape, DISCHARGE_GEOMETRY, FLOW_FRICTIONS, 1),
            root,
        )
        for name, shape in SHAPES.items()
    ]
    sphere_shape = SHAPES["spheres + rolling 0.3"]
    scale_cases = []
    for factor in SCALE_FACTORS:
        geometry = {**LIFTING_GEOMETRY, "particles": SCALE_REFERENCE_PARTICLES}
        scale = {"particle_scale": {"method": "coarse_graining", "factor": factor}}
        data = workflow(LIFTING, sphere_shape, geometry, (0.5,), args.seeds, scale)
        case = sweep(f"coarse graining x{factor:g}", data, root)
        case["factor"] = factor
        scale_cases.append(case)
    result = {
        "load_average_before": load_before,
        "load_average_after": os.getloadavg(),
        "shape": shape_cases,
        "flow": flow_cases,
        "scale": scale_cases,
        "summary": summary_rows(shape_cases + flow_cases),
    }
    (args.out / "shapes.json").write_text(json.dumps(result, indent=1, default=str))
    plot(shape_cases, flow_cases, scale_cases, args.out)
    heap_views(shape_cases, root, args.out)
    print(
        f"{'case':32} {'mu':>4} {'measure':>20} {'mean':>8} {'spread':>7} {'n':>5} "
        f"{'wall s':>7} {'Msph-st':>8} {'cpu s':>6}"
    )
    for row in result["summary"]:
        mean = "-" if row["mean"] is None else f"{row['mean']:.3g}"
        spread = "-" if row["spread"] is None else f"{row['spread']:.2g}"
        print(
            f"{row['case']:32} {row['sliding_friction']:4.1f} {row['measure']:>20} {mean:>8} "
            f"{spread:>7} {row['particles'] or 0:5.0f} {row['wall_s'] or 0:7.1f} "
            f"{(row['sphere_steps'] or 0) / 1e6:8.2f} {row['cpu_s_per_run']:6.1f}"
        )
    for case in scale_cases:
        angles = [r["aor_deg"] for r in case["runs"] if r["status"] == "complete"]
        counts = [r["particles"] for r in case["runs"] if r.get("particles")]
        steps = np.mean([r["sphere_steps"] for r in case["runs"]]) / 1e6
        print(
            f"coarse graining x{case['factor']:<4g} particles {np.mean(counts):6.0f}  angles "
            f"{', '.join(f'{a:.1f}' for a in angles)}  cpu {case['cpu_s_per_run']:.1f} s/run  "
            f"{steps:.2f} M sphere-steps"
        )
    print(f"load average before {load_before}, after {result['load_average_after']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
