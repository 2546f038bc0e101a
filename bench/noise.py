"""Calibration under the engine's scatter: GSMC against the factorial at the same budget.

The analytic problems of bench/problems.py with every run scattered by a normal draw
of 0, 0.5, 1 and 2 times each band's half-width, 5 seeds each. GSMC (budget 30 runs,
batches of 2, its own stop) against a 6 x 5 full factorial (30 runs), both judged by
demcal's analysis. Per case: the unit-box distance of the answer to the hidden truth,
whether the truth lies inside the reported region, the runs spent, the reported
probability that the answer is in every band, and whether it truly is (noise-free
measures at the answer). The probability is calibrated when answers reported at
>= 0.9 are truly in band at least 85 % of the time.

With ``--peers`` GrainLearning and ACCES run too, at the same budget and scatter, in
their own environment (bench/.venv-peers, set up as bench/README.md's "Calibration
efficiency" says) through bench/peers_runner.py. They report no region and no
probability; their answers are scored by distance and by whether they are truly in band.

    .venv/bin/python bench/noise.py                      # ~10-20 min on 2 processes
    .venv/bin/python bench/noise.py --peers --scatter 0 1   # with GrainLearning and ACCES
    .venv/bin/python bench/noise.py --chart-only         # redraw from the JSON
    .venv/bin/python bench/noise.py --problems crossing --scatter 1 --seeds 0 1

Writes bench/out/noise.{json,csv,png}; bench/out/noise.jsonl holds every case as it ends,
so an interrupted run resumes where it stopped (delete it to start afresh).
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import statistics
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np
import problems
import tables

HERE = Path(__file__).resolve().parent
PROBLEMS = ("crossing", "three", "failing", "ill_posed")
SCATTER = (0.0, 0.5, 1.0, 2.0)
SEEDS = (0, 1, 2, 3, 4)
BUDGET = 30
LEVELS = {"sliding_friction": 6, "rolling_friction": 5}  # 30 runs, as GSMC's budget
METHODS = ("gsmc", "factorial")
PEERS = ("grainlearning", "acces")
PEERS_PYTHON = HERE / ".venv-peers" / "bin" / "python"
COLORS = {
    "gsmc": "tab:blue",
    "factorial": "tab:gray",
    "grainlearning": "tab:green",
    "acces": "tab:red",
}
CONFIDENT = 0.9


def case(
    method: str, name: str, scatter: float, seed: int, budget: int = BUDGET, **options
) -> dict:
    """One calibration of one problem, told the scattered runs; ``options`` go to GSMC."""
    from orchestrator.calibrate.analysis import EXCLUDE_Z
    from orchestrator.calibrate.factorial import Factorial
    from orchestrator.calibrate.gsmc import GSMC
    from orchestrator.workflow.targets import Target

    problem = replace(problems.PROBLEMS[name], noise=scatter)
    targets = {m: Target(value=t, error=problem.errors[m]) for m, t in problem.targets.items()}
    if method == "gsmc":
        cal = GSMC(problem.space, targets, budget=budget, batch=2, seed=seed, **options)
    else:
        cal = Factorial(problem.space, targets, levels=LEVELS, seed=seed)
    rng = np.random.default_rng([seed, 11, int(scatter * 100)])
    start = time.perf_counter()
    problems.drive(cal, problem, rng)
    result = cal.result()
    answer = result.parameters
    to_band = [
        row["runs"]
        for row in result.extra.get("history", [])
        if problem.inside(problem.clean(problems.from_unit(row["answer"], problem.space)))
    ]
    analysis = result.analysis
    return {
        "method": method,
        "problem": name,
        "scatter": scatter,
        "seed": seed,
        "runs": result.runs,
        "failed": result.failed,
        "answer": answer,
        "distance": problems.unit_distance(answer, problems.TRUTH, problem.space),
        "to_band_region": problem.distance_to_feasible(answer),
        "truth_in_region": result.region.contains(problems.TRUTH),
        "truth_not_excluded": bool(
            analysis.region.inband.probe(
                problems.to_unit(problems.TRUTH, problem.space)[None]
            ).plausible(z=EXCLUDE_Z)[0]
        ),
        "region_spans": analysis.region.spans(),
        "probability": result.probability,
        "in_band": problem.inside(problem.clean(answer)),
        # the runs told when the loop's answer first had every noise-free measure in band
        "runs_to_band": to_band[0] if to_band else None,
        "verdict": result.verdict,
        "stop": result.stop_reason,
        "spread": {k: v["std"] for k, v in result.extra["seed_spread"].items()},
        "advice": result.analysis.advice,
        "wall_s": time.perf_counter() - start,
        "unique": problem.unique,
    }


def peer_cases(method: str, names: list[str], scatter: float, seeds: list[int]) -> list[dict]:
    """One peer on ``names`` at one scatter, in its own environment, scored as demcal's
    cases are (it reports no region and no probability: those fields are None)."""
    cmd = [str(PEERS_PYTHON), str(HERE / "peers_runner.py"), method, "--problems", *names]
    cmd += ["--seeds", *map(str, seeds), "--budget", str(BUDGET), "--scatter", str(scatter)]
    done = subprocess.run(["nice", "-n", "10", *cmd], capture_output=True, text=True, check=False)
    lines = done.stdout.strip().splitlines()
    if done.returncode != 0 or not lines:
        raise RuntimeError(f"{method} runner failed: {done.stderr.strip()[-600:]}")
    out = []
    for c in json.loads(lines[-1])["cases"]:
        problem = problems.problem_named(c["problem"], scatter)
        answer = c.get("answer")
        points = c.get("points", [])
        out.append(
            {
                "method": method,
                "problem": c["problem"],
                "scatter": scatter,
                "seed": c["seed"],
                "runs": len(points),
                "failed": sum(1 for q in points if q["measures"] is None),
                "answer": answer,
                "distance": problems.unit_distance(answer, problems.TRUTH, problem.space)
                if answer
                else float("nan"),
                "truth_in_region": None,
                "probability": None,
                "in_band": bool(answer) and problem.inside(problem.clean(answer)),
                "verdict": "-",
                "stop": c.get("stop", c.get("error", "")),
                "wall_s": c["wall_s"],
                "unique": problem.unique,
            }
        )
    return out


def run_all(args, log: Path) -> list[dict]:
    """Every case not yet in ``log`` (one JSON line a case, appended as each ends, so an
    interrupted run resumes); the scatter equal to the band and none come first."""
    done = [json.loads(line) for line in log.read_text().splitlines()] if log.exists() else []
    seen = {(c["method"], c["problem"], c["scatter"], c["seed"]) for c in done}
    order = sorted(args.scatter, key=lambda s: (s not in (1.0, 0.0), s))
    jobs = [
        (method, name, scatter, seed)
        for scatter in order
        for name in args.problems
        for seed in args.seeds
        for method in METHODS
        if (method, name, scatter, seed) not in seen
    ]
    peer_jobs = []
    for method in PEERS if args.peers else ():
        for scatter in order:
            names = [
                n
                for n in args.problems
                if any((method, n, scatter, seed) not in seen for seed in args.seeds)
            ]
            if names:
                peer_jobs.append((method, names, scatter))
    out = list(done)
    with (
        ProcessPoolExecutor(args.jobs, initializer=os.nice, initargs=(10,)) as pool,
        log.open("a") as sink,
    ):
        futures = [pool.submit(case, *job) for job in jobs]
        futures += [pool.submit(peer_cases, m, n, s, args.seeds) for m, n, s in peer_jobs]
        for k, future in enumerate(futures):
            for c in future.result() if k >= len(jobs) else [future.result()]:
                out.append(c)
                sink.write(json.dumps(c) + "\n")
                sink.flush()
                p = "-" if c["probability"] is None else f"{c['probability']:.2f}"
                print(
                    f"  [{k + 1}/{len(futures)}] {c['problem']} x{c['scatter']:g} seed "
                    f"{c['seed']} {c['method']}: d={c['distance']:.3f} P={p} "
                    f"in_band={c['in_band']} runs={c['runs']}",
                    file=sys.stderr,
                    flush=True,
                )
    return out


def summarise(cases: list[dict]) -> list[dict]:
    rows = []
    keys = dict.fromkeys((c["problem"], c["scatter"], c["method"]) for c in cases)
    for name, scatter, method in keys:
        mine = [
            c for c in cases if (c["problem"], c["scatter"], c["method"]) == (name, scatter, method)
        ]
        d = [c["distance"] for c in mine]
        rows.append(
            {
                "problem": name,
                "scatter": scatter,
                "method": method,
                "seeds": len(mine),
                "distance": statistics.median(d),
                "distance_max": max(d),
                "truth_in_region": _count(c["truth_in_region"] for c in mine),
                "in_band": sum(c["in_band"] for c in mine),
                "runs": statistics.median(c["runs"] for c in mine),
                "runs_max": max(c["runs"] for c in mine),
                "probability": _median(c["probability"] for c in mine),
                "verdicts": ", ".join(
                    f"{v} x{[c['verdict'] for c in mine].count(v)}"
                    for v in dict.fromkeys(c["verdict"] for c in mine)
                ),
                "unique": mine[0]["unique"],
            }
        )
    return rows


def _count(flags) -> int | None:
    flags = [f for f in flags if f is not None]
    return sum(flags) if flags else None


def _median(values) -> float | None:
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


def reliability(cases: list[dict], method: str | None = None) -> list[tuple[str, int, float]]:
    """(probability bin, answers, share truly in band) over the cases."""
    bins = [(0.0, 0.5), (0.5, 0.9), (0.9, 1.01)]
    out = []
    for low, high in bins:
        chosen = [
            c
            for c in cases
            if c["probability"] is not None
            and low <= c["probability"] < high
            and (method is None or c["method"] == method)
        ]
        share = sum(c["in_band"] for c in chosen) / len(chosen) if chosen else float("nan")
        out.append((f"{low:.1f}-{min(high, 1.0):.1f}", len(chosen), share))
    return out


def table(rows: list[dict]) -> str:
    heads = (
        "problem",
        "scatter/band",
        "method",
        "median dist [max]",
        "truth in region",
        "answer in band",
        "runs [max]",
        "median P",
        "verdicts",
    )
    body = []
    for r in rows:
        n = r["seeds"]
        note = "" if r["unique"] else " (valley)"
        body.append(
            (
                r["problem"],
                f"{r['scatter']:g}",
                r["method"],
                f"{r['distance']:.3f} [{r['distance_max']:.3f}]{note}",
                "-" if r["truth_in_region"] is None else f"{r['truth_in_region']}/{n}",
                f"{r['in_band']}/{n}",
                f"{r['runs']:g} [{r['runs_max']}]",
                "-" if r["probability"] is None else f"{r['probability']:.2f}",
                r["verdicts"],
            )
        )
    return tables.aligned(heads, body)


def goals(cases: list[dict]) -> list[str]:
    """The issue's done-when targets, stated whichever way they come out."""
    lines = []
    gsmc = [c for c in cases if c["method"] == "gsmc"]
    for name in dict.fromkeys(c["problem"] for c in gsmc):
        at1 = [c for c in gsmc if c["problem"] == name and c["scatter"] == 1.0]
        if at1 and problems.PROBLEMS[name].unique:
            med = statistics.median(c["distance"] for c in at1)
            inside = sum(c["truth_in_region"] for c in at1)
            most = max(c["runs"] for c in at1)
            ok = med <= 0.03 and inside == len(at1) and most <= 30
            lines.append(
                f"{name}, scatter = band: median distance {med:.3f} (<= 0.03), truth in "
                f"region {inside}/{len(at1)}, at most {most} runs (<= 30): "
                f"{'yes' if ok else 'NO'}"
            )
        at0 = [c for c in gsmc if c["problem"] == name and c["scatter"] == 0.0]
        if at0:
            reached = [c.get("runs_to_band") or c["runs"] for c in at0]
            inband = sum(c["in_band"] and r <= 12 for c, r in zip(at0, reached, strict=True))
            lines.append(
                f"{name}, no scatter: answer in band within 12 runs on {inband}/{len(at0)} "
                f"seeds (in band at {sorted(reached)} runs, stopped at "
                f"{sorted(c['runs'] for c in at0)}): {'yes' if inband == len(at0) else 'NO'}"
            )
    confident = [c for c in gsmc if c["probability"] >= CONFIDENT]
    if confident:
        share = sum(c["in_band"] for c in confident) / len(confident)
        lines.append(
            f"calibration (gsmc): {len(confident)} answers reported at P >= {CONFIDENT}, "
            f"{100 * share:.0f} % truly in band (>= 85 %): {'yes' if share >= 0.85 else 'NO'}"
        )
    return lines


def write_csv(cases: list[dict], path: Path) -> None:
    keys = [
        "problem",
        "scatter",
        "method",
        "seed",
        "runs",
        "failed",
        "distance",
        "truth_in_region",
        "probability",
        "in_band",
        "verdict",
        "wall_s",
    ]
    tables.write_csv(path, keys, [[c[k] for k in keys] for c in cases])


def chart(cases: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    names = list(dict.fromkeys(c["problem"] for c in cases))
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.8))
    colors = COLORS
    methods = [m for m in (*METHODS, *PEERS) if any(c["method"] == m for c in cases)]
    markers = dict(zip(names, "osD^v", strict=False))
    ax = axes[0]
    for k, method in enumerate(methods):
        for name in names:
            mine = [c for c in cases if c["method"] == method and c["problem"] == name]
            x = np.array([c["scatter"] for c in mine]) + (k - 1.5) * 0.06
            ax.scatter(
                x,
                [max(c["distance"], 1e-3) for c in mine],
                color=colors[method],
                marker=markers[name],
                alpha=0.6,
                s=22,
                label=f"{method}, {name}",
            )
    ax.axhline(0.03, color="black", ls="--", lw=0.8)
    ax.set(
        yscale="log",
        xlabel="scatter / band half-width",
        ylabel="answer distance to the truth (unit box)",
        title="answer error (dashed: 0.03 target)",
    )
    ax.legend(fontsize=7, ncol=2)
    ax = axes[1]
    for k, method in enumerate(methods):
        for name in names:
            mine = [c for c in cases if c["method"] == method and c["problem"] == name]
            x = np.array([c["scatter"] for c in mine]) + (k - 1.5) * 0.06
            ax.scatter(x, [c["runs"] for c in mine], color=colors[method], marker=markers[name])
    ax.set(xlabel="scatter / band half-width", ylabel="runs spent", title="runs spent")
    ax.axhline(12, color="black", ls=":", lw=0.8)
    ax = axes[2]
    for method in METHODS:
        mine = [c for c in cases if c["method"] == method]
        if not mine:
            continue
        p = np.array([c["probability"] for c in mine])
        hit = np.array([c["in_band"] for c in mine], dtype=float)
        edges = np.array([0.0, 0.25, 0.5, 0.75, 0.9, 1.0001])
        centres, rates, counts = [], [], []
        for lo, hi in itertools.pairwise(edges):
            sel = (p >= lo) & (p < hi)
            if sel.any():
                centres.append(p[sel].mean())
                rates.append(hit[sel].mean())
                counts.append(int(sel.sum()))
        ax.plot(centres, rates, "o-", color=colors[method], label=method)
        for x, y, n in zip(centres, rates, counts, strict=True):
            ax.annotate(str(n), (x, y), xytext=(3, -10), textcoords="offset points", fontsize=7)
    ax.plot([0, 1], [0, 1], color="black", lw=0.8, ls="--")
    ax.axhline(0.85, color="tab:red", lw=0.8, ls=":")
    ax.set(
        xlim=(-0.02, 1.02),
        ylim=(-0.02, 1.02),
        xlabel="reported P(answer in every band)",
        ylabel="share truly in band",
        title="calibration of the probability (numbers: answers)",
    )
    ax.legend(fontsize=8)
    fig.suptitle(
        f"Calibration under scatter: {len(cases)} cases, problems {', '.join(names)}, "
        f"GSMC (budget {BUDGET}) vs factorial 6x5"
        + (" and the peers at the same budget" if set(PEERS) & set(methods) else "")
    )
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", nargs="+", default=list(PROBLEMS))
    parser.add_argument("--scatter", nargs="+", type=float, default=list(SCATTER))
    parser.add_argument("--seeds", nargs="+", type=int, default=list(SEEDS))
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--chart-only", action="store_true")
    parser.add_argument("--peers", action="store_true", help="GrainLearning and ACCES too")
    parser.add_argument("--out", type=Path, default=HERE / "out")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    if args.peers and not PEERS_PYTHON.is_file():
        parser.error(f"--peers needs {PEERS_PYTHON} (bench/README.md, Calibration efficiency)")
    stem = args.out / "noise"
    if args.chart_only:
        cases = json.loads(stem.with_suffix(".json").read_text())["cases"]
    else:
        cases = run_all(args, stem.with_suffix(".jsonl"))
        wanted = {(n, s) for n in args.problems for s in args.scatter}
        cases = [c for c in cases if (c["problem"], c["scatter"]) in wanted]
        stem.with_suffix(".json").write_text(json.dumps({"cases": cases}, indent=1))
    print(table(summarise(cases)))
    print()
    for method in (*METHODS, None):
        label = method or "both"
        cells = ", ".join(
            f"P {b}: {n} answers, {100 * s:.0f} % in band" if n else f"P {b}: none"
            for b, n, s in reliability(cases, method)
        )
        print(f"reliability ({label}): {cells}")
    print()
    print("\n".join(goals(cases)))
    write_csv(cases, stem.with_suffix(".csv"))
    chart(cases, stem.with_suffix(".png"))
    print(f"wrote {stem}.json, .csv and .png", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
