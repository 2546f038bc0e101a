"""Sweep overhead and parallel throughput (a benchmark, not a timed test).

The same N smoke decks (the lifting-cylinder smoke workflow at N rolling-friction
levels) run three ways:

  (a) a plain loop calling ``liggghts`` directly on decks rendered beforehand,
  (b) ``demcal sweep --workers 1`` (render, run, measure, ledger, all included),
  (c) ``demcal sweep --workers 2``.

It prints a table and writes bench/out/sweep_overhead.{png,json}. Goals: (b)/(a) <= 1.03
and throughput (c)/(b) >= 1.8 on two cores. Other users' jobs on the machine skew the
figures; the load average before and after is recorded with them.

    python bench/sweep_overhead.py [--runs 6] [--out bench/out]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
SMOKE = REPO / "workflows" / "lifting_cylinder_smoke.yaml"


def workflow(runs: int, output: Path) -> dict:
    data = yaml.safe_load(SMOKE.read_text())
    data["design"] = {"kind": "full_factorial", "levels": {"rolling_friction": runs}}
    data["output"] = str(output)
    return data


def plain_loop(data: dict, scratch: Path) -> float:
    """(a): render every deck first (untimed), then time liggghts on each in turn."""
    from orchestrator.run.rundir import RunDir
    from orchestrator.sweep.plan import plan
    from orchestrator.workflow.load import load_workflow

    runs = [RunDir.create(scratch, spec) for spec in plan(load_workflow(data))]
    liggghts = shutil.which("liggghts")
    start = time.perf_counter()
    for run in runs:
        subprocess.run(
            [liggghts, "-in", "deck.in", "-log", "log.liggghts", "-echo", "none"],
            cwd=run.path,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            check=True,
        )
    return time.perf_counter() - start


def demcal_sweep(data: dict, scratch: Path, workers: int) -> float:
    """(b), (c): the whole ``demcal sweep`` command, interpreter start-up included."""
    path = scratch / "workflow.yaml"
    path.write_text(yaml.safe_dump(data))
    argv = [sys.executable, "-m", "orchestrator", "sweep", str(path), "--workers", str(workers)]
    start = time.perf_counter()
    subprocess.run(
        argv, cwd=scratch, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True
    )
    return time.perf_counter() - start


def chart(rows: list[dict], ratios: dict[str, float], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
    names = [r["mode"].replace(" ", "\n", 1) for r in rows]
    left.bar(names, [r["wall_s"] for r in rows], color=["#888", "#3a7", "#37a"])
    left.set_ylabel("wall time for all runs (s)")
    left.set_title(f"{rows[0]['runs']} smoke runs")
    for i, r in enumerate(rows):
        left.annotate(f"{r['wall_s']:.1f} s", (i, r["wall_s"]), ha="center", va="bottom")
    labels = ["(b)/(a) overhead", "(c)/(b) throughput"]
    values = [ratios["overhead"], ratios["throughput"]]
    goals = [1.03, 1.8]
    right.bar(labels, values, color=["#3a7", "#37a"])
    for i, (value, goal) in enumerate(zip(values, goals, strict=True)):
        right.hlines(goal, i - 0.4, i + 0.4, colors="red", linestyles="dashed")
        right.annotate(
            f"{value:.3f} (goal {'<=' if i == 0 else '>='} {goal})",
            (i, value),
            ha="center",
            va="bottom",
        )
    right.set_ylabel("ratio")
    right.set_title("demcal sweep vs. a plain loop")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=6)
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "out")
    parser.add_argument("--chart-only", action="store_true", help="redraw from the last JSON")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    if args.chart_only:
        saved = json.loads((args.out / "sweep_overhead.json").read_text())
        chart(saved["rows"], saved["ratios"], args.out / "sweep_overhead.png")
        return 0
    load_before = os.getloadavg()
    rows = []
    with tempfile.TemporaryDirectory(prefix="demcal-bench-") as tmp:
        scratch = Path(tmp)
        for mode, measure in (
            ("(a) plain loop", lambda d: plain_loop(workflow(args.runs, d / "o"), d)),
            ("(b) sweep, 1 worker", lambda d: demcal_sweep(workflow(args.runs, d / "o"), d, 1)),
            ("(c) sweep, 2 workers", lambda d: demcal_sweep(workflow(args.runs, d / "o"), d, 2)),
        ):
            where = scratch / mode[1]
            where.mkdir()
            wall = measure(where)
            rows.append(
                {
                    "mode": mode,
                    "runs": args.runs,
                    "wall_s": wall,
                    "s_per_run": wall / args.runs,
                    "runs_per_min": 60.0 * args.runs / wall,
                }
            )
            print(f"{mode}: {wall:.1f} s", file=sys.stderr)
    ratios = {
        "overhead": rows[1]["wall_s"] / rows[0]["wall_s"],
        "throughput": rows[1]["wall_s"] / rows[2]["wall_s"],
    }
    load_after = os.getloadavg()
    print(f"{'mode':<22} {'runs':>4} {'wall s':>8} {'s/run':>7} {'runs/min':>9}")
    for r in rows:
        print(
            f"{r['mode']:<22} {r['runs']:>4} {r['wall_s']:>8.1f} {r['s_per_run']:>7.2f} "
            f"{r['runs_per_min']:>9.2f}"
        )
    print(f"(b)/(a) overhead ratio   {ratios['overhead']:.3f}  (goal <= 1.03)")
    print(f"(c)/(b) throughput ratio {ratios['throughput']:.3f}  (goal >= 1.8 on 2 cores)")
    print(
        f"load average before {load_before[0]:.2f}, after {load_after[0]:.2f} "
        f"(1 min; {os.cpu_count()} cores; other users' runs share them)"
    )
    (args.out / "sweep_overhead.json").write_text(
        json.dumps(
            {"rows": rows, "ratios": ratios, "load_before": load_before, "load_after": load_after},
            indent=2,
        )
    )
    chart(rows, ratios, args.out / "sweep_overhead.png")
    print(f"chart: {args.out / 'sweep_overhead.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
