"""Calibration efficiency: runs to an answer for five calibrators on the same problems.

Methods: demcal's full factorial (8 x 8) and GSMC, a plain random search, and two peers
installed from PyPI into a separate environment, GrainLearning's iterative Bayesian
filter and ACCES (``coexist``, CMA-ES), driven through their Python APIs by
bench/peers_runner.py with that environment's interpreter. Problems
(bench/problems.py): analytic two-parameter stand-ins for the bulk measures, the
crossing pair, three measures, the crossing pair with scatter, an ill-posed pair and a
region where runs fail.

For each method and problem: the runs until every measure is inside its band at an
evaluated point ("never" within the budget), the runs spent, the unit-box distance of the
method's answer to the hidden truth, whether the answer is truly inside every band, the
distance to the factorial's answer, the wall time and (demcal) the verdict. Prints the
table and writes bench/out/calibration_efficiency.{csv,json,png} (the chart: best
cumulative error of the evaluated points against runs, one panel per problem).

    .venv/bin/python bench/calibration_efficiency.py                 # 3 seeds; ACCES on 1
    .venv/bin/python bench/calibration_efficiency.py --acces-seeds 3 # ACCES on all (slow)
    .venv/bin/python bench/calibration_efficiency.py --no-peers      # demcal and random only
    .venv/bin/python bench/calibration_efficiency.py --chart-only    # redraw from the JSON
    .venv/bin/python bench/calibration_efficiency.py --engine        # LIGGGHTS, ~1.5 h

``--engine`` runs the one problem whose forward model is the engine itself
(bench/engine_forward.py: the rotating drum and periodic draw-down of
bench/engine_problem.yaml, targets the mean of 5 seeds at the hidden truth, every
evaluation a fresh engine seed), one seed, 30 runs per method (``--levels`` sets the
factorial's grid), and writes bench/out/calibration_efficiency_engine.*; every answer is
run at 5 check seeds, and the mean of each measure tells whether it is inside its band.

The peers' environment: see bench/README.md ("Calibration efficiency"). ACCES runs each
evaluation in a new Python process (about 0.4 s of CPU here), which dominates its wall
time on analytic problems; its runs are niced.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import problems
import tables

HERE = Path(__file__).resolve().parent
PEERS_PYTHON = HERE / ".venv-peers" / "bin" / "python"
METHODS = ("factorial", "random", "gsmc", "grainlearning", "acces")
#: The methods that run in demcal's environment (the others in the peers').
DEMCAL_SIDE = ("factorial", "random", "gsmc")
LABELS = {
    "factorial": "factorial (demcal)",
    "random": "random search",
    "gsmc": "GSMC (demcal)",
    "grainlearning": "GrainLearning IBF",
    "acces": "ACCES (CMA-ES)",
}
COLORS = {
    "factorial": "tab:gray",
    "random": "tab:olive",
    "gsmc": "tab:blue",
    "grainlearning": "tab:green",
    "acces": "tab:red",
}
#: One factorial grid spacing in the unit box: an answer this close "matches" it.
MATCH = 1.0 / 7.0
#: Runs of each method but the factorial on the engine problem (~25 s of CPU each; the
#: done-when budget of issue 16).
ENGINE_BUDGET = 30
#: Engine seeds of the engine problem's target: its mean scatters by 1/sqrt(5) of a run.
TARGET_RUNS = 5


# --- demcal's methods and the random baseline (this environment) -------------------------
def demcal_case(
    method: str, problem: problems.Problem, seed: int, budget: int, batch: int, levels: int = 8
):
    from orchestrator.calibrate.factorial import Factorial
    from orchestrator.calibrate.gsmc import GSMC
    from orchestrator.workflow.targets import Target

    targets = {m: Target(value=t, error=problem.errors[m]) for m, t in problem.targets.items()}
    if method == "factorial":
        cal = Factorial(problem.space, targets, levels=levels)
    else:
        cal = GSMC(problem.space, targets, budget=budget, batch=batch, seed=seed)
    rng = np.random.default_rng([seed, 0])
    points = [
        {"params": params, "measures": values, "failed": failed(values)}
        for params, values in problems.drive(cal, problem, rng)
    ]
    result = cal.result()
    return {
        "points": points,
        "answer": result.parameters,
        "answer_kind": "least cumulative error on the surrogates, inside the overlap",
        "verdict": result.verdict,
        "stop": result.stop_reason,
        "spread": {"feasible extent": result.analysis.extents},
    }


def random_case(problem: problems.Problem, seed: int, budget: int):
    rng = np.random.default_rng([seed, 3])
    units = rng.random((budget, len(problems.NAMES)))
    asked = [problems.from_unit(u, problem.space) for u in units]
    points = [
        {"params": params, "measures": values, "failed": failed(values)}
        for params, values in zip(asked, problem.evaluate_many(asked, rng), strict=True)
    ]
    ok = [p for p in points if p["measures"] is not None]
    best = min(ok, key=lambda p: problem.cumulative(p["measures"]))
    return {
        "points": points,
        "answer": best["params"],
        "answer_kind": "best evaluated point",
        "stop": f"budget of {budget} runs spent",
    }


def failed(values) -> str | None:
    return "unstable" if values is None else None


def timed(fn, *args) -> dict:
    start = time.perf_counter()
    case = fn(*args)
    case["wall_s"] = time.perf_counter() - start
    return case


# --- the peers (their own environment) ---------------------------------------------------
def launch_peers(args) -> list[tuple[str, subprocess.Popen, Path]]:
    """Start the peer runners in the background; ACCES split over ``--jobs`` processes."""
    runner = [str(args.peers_python), str(HERE / "peers_runner.py")]
    budget = ["--budget", str(args.budget)]
    groups = [("grainlearning", list(args.problems), args.seeds)]
    acces_seeds = args.seeds[: args.acces_seeds]
    for k in range(args.jobs):
        names = list(args.problems)[k :: args.jobs]
        if names:
            groups.append(("acces", names, acces_seeds))
    started = []
    args.out.mkdir(parents=True, exist_ok=True)
    for k, (method, names, seeds) in enumerate(groups):
        log = args.out / f"calibration_efficiency_{method}_{k}.log"
        cmd = [*runner, method, "--problems", *names, "--seeds", *map(str, seeds), *budget]
        proc = subprocess.Popen(
            ["nice", "-n", "10", *cmd],
            stdout=subprocess.PIPE,
            stderr=log.open("w"),
            text=True,
        )
        started.append((method, proc, log))
    return started


def collect_peers(started) -> tuple[list[dict], dict[str, str]]:
    cases, versions = [], {}
    for method, proc, log in started:
        out, _ = proc.communicate()
        try:
            data = json.loads(out.strip().splitlines()[-1])
        except (json.JSONDecodeError, IndexError):
            tail = " | ".join(log.read_text().strip().splitlines()[-3:])
            versions.setdefault(method, f"runner failed (exit {proc.returncode}): {tail}")
            continue
        versions[method] = data["version"]
        for case in data["cases"]:
            case["method"] = method
            cases.append(case)
    return cases, versions


def peers_unavailable(args) -> str | None:
    if not Path(args.peers_python).is_file():
        return (
            f"{args.peers_python} does not exist: create the peers' environment as "
            "bench/README.md says (python3 -m venv bench/.venv-peers && "
            "bench/.venv-peers/bin/pip install grainlearning coexist)"
        )
    return None


# --- metrics ----------------------------------------------------------------------------
def score(case: dict, problem: problems.Problem, factorial_answer: dict | None) -> dict:
    points = case.get("points", [])
    hits = [i for i, p in enumerate(points) if problem.inside(p["measures"])]
    best, curve = np.inf, []
    for p in points:
        if p["measures"] is not None:
            best = min(best, problem.cumulative(p["measures"]))
        curve.append(best)
    answer = case.get("answer")
    row = {
        "runs_to_band": hits[0] + 1 if hits else None,
        "runs": len(points),
        "failed": sum(1 for p in points if p["measures"] is None),
        "curve": curve,
    }
    if answer:
        clean = case["answer_measures"] if "answer_measures" in case else problem.clean(answer)
        answer_in_band = problem.inside(clean)
        row.update(
            param_error=problems.unit_distance(answer, problems.TRUTH, problem.space),
            to_band_region=0.0 if answer_in_band else problem.distance_to_feasible(answer),
            answer_in_band=answer_in_band,
            answer_error=problem.cumulative(clean) if clean is not None else None,
            vs_factorial=(
                problems.unit_distance(answer, factorial_answer, problem.space)
                if factorial_answer
                else None
            ),
        )
    return row


def run_all(args) -> dict:
    ensure_targets(args.problems)
    peers_started, peer_note = [], peers_unavailable(args)
    if not args.no_peers and peer_note is None:
        peers_started = launch_peers(args)
    cases = []
    for name in args.problems:
        problem = problems.PROBLEMS[name]
        for seed in args.seeds:
            print(f"  {name} seed {seed}: {', '.join(args.methods)}", file=sys.stderr, flush=True)
            fixed = {"problem": name, "seed": seed}
            for method in args.methods:
                if method == "random":
                    done = timed(random_case, problem, seed, args.budget)
                elif method == "factorial":
                    done = timed(demcal_case, "factorial", problem, seed, 0, 1, args.levels)
                else:
                    done = timed(demcal_case, "gsmc", problem, seed, args.budget, args.batch)
                cases.append({"method": method, **fixed, **done})
    versions = {}
    if peers_started:
        print("  waiting for the peers (GrainLearning, ACCES)", file=sys.stderr, flush=True)
        peer_cases, versions = collect_peers(peers_started)
        cases += peer_cases
    elif not args.no_peers:
        versions = dict.fromkeys(("grainlearning", "acces"), f"not run: {peer_note}")
    check_answers(cases)
    return {
        "budget": args.budget,
        "batch": args.batch,
        "seeds": args.seeds,
        "acces_seeds": args.seeds[: args.acces_seeds],
        "truth": problems.TRUTH,
        "versions": versions,
        "cases": cases,
    }


def check_answers(cases: list[dict]) -> None:
    """Run every answer of an engine problem with the check seeds: whether the mean of
    its measures is in band is known only so."""
    for name in dict.fromkeys(c["problem"] for c in cases):
        problem = problems.PROBLEMS[name]
        if not isinstance(problem, problems.EngineProblem):
            continue
        mine = [c for c in cases if c["problem"] == name and c.get("answer")]
        print(f"  {name}: running the {len(mine)} answers", file=sys.stderr, flush=True)
        for case in mine:
            case["answer_runs"] = problem.check_runs(case["answer"])
            case["answer_measures"] = problems.mean_of(case["answer_runs"])


def ensure_targets(names) -> None:
    if "engine" in names and not (problems.ENGINE_DIR / problems.TARGETS_FILE).is_file():
        print(
            f"  engine: making the hidden target ({TARGET_RUNS} seeds at the truth)",
            file=sys.stderr,
        )
        problems.forward("targets", "", "--seeds", str(TARGET_RUNS))


# --- the table ---------------------------------------------------------------------------
def median(values):
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


def summarise(data: dict) -> list[dict]:
    factorial = {
        (c["problem"], c["seed"]): c.get("answer")
        for c in data["cases"]
        if c["method"] == "factorial"
    }
    rows = []
    for name in dict.fromkeys(c["problem"] for c in data["cases"]):
        problem = problems.PROBLEMS[name]
        for method in METHODS:
            cases = [c for c in data["cases"] if c["method"] == method and c["problem"] == name]
            if not cases:
                note = data["versions"].get(method, "")
                if note.startswith(("not run", "runner failed")):
                    rows.append({"problem": name, "method": method, "note": note})
                continue
            broken = [c["error"] for c in cases if c.get("error")]
            scored = [
                score(c, problem, factorial.get((name, c["seed"])))
                for c in cases
                if not c.get("error")
            ]
            row = {"problem": name, "method": method, "seeds": len(cases)}
            if broken:
                row["note"] = f"could not be driven: {broken[0]}"
            if scored:
                to_band = [s["runs_to_band"] for s in scored]
                hits = [r for r in to_band if r is not None]
                # "never" counts as more than the budget when taking the median
                middle = statistics.median([r if r is not None else np.inf for r in to_band])
                row.update(
                    runs_to_band=None if np.isinf(middle) else middle,
                    runs_to_band_range=(min(hits), max(hits)) if hits else None,
                    hits=len(hits),
                    runs=median([s["runs"] for s in scored]),
                    failed=median([s["failed"] for s in scored]),
                    param_error=median([s.get("param_error") for s in scored]),
                    to_band_region=median([s.get("to_band_region") for s in scored]),
                    answer_in_band=sum(bool(s.get("answer_in_band")) for s in scored),
                    vs_factorial=median([s.get("vs_factorial") for s in scored]),
                    wall_s=median([c["wall_s"] for c in cases]),
                    unique=problem.unique,
                )
                verdicts = [c["verdict"] for c in cases if c.get("verdict")]
                if verdicts:
                    row["verdict"] = ", ".join(
                        f"{v}" + (f" x{verdicts.count(v)}" if len(set(verdicts)) > 1 else "")
                        for v in dict.fromkeys(verdicts)
                    )
            rows.append(row)
    return rows


COLUMNS = (
    ("problem", "problem"),
    ("method", "method"),
    ("runs_to_band", "runs to band"),
    ("hits", "hit"),
    ("runs", "runs spent"),
    ("param_error", "param err"),
    ("to_band_region", "to region"),
    ("answer_in_band", "ans in band"),
    ("vs_factorial", "vs factorial"),
    ("wall_s", "wall s"),
    ("verdict", "verdict"),
)


def cell(row: dict, key: str) -> str:
    if "note" in row and key == "runs_to_band" and "runs" not in row:
        return row["note"]
    value = row.get(key)
    seeds = row.get("seeds", 0)
    if key == "method":
        return LABELS[value]
    if key == "runs_to_band":
        if value is None:
            return "never" if "runs" in row else ""
        low, high = row["runs_to_band_range"]
        spread = f" [{low}-{high}]" if seeds > 1 and low != high else ""
        return f"{value:g}{spread}"
    if key in ("hits", "answer_in_band"):
        return f"{value}/{seeds}" if "runs" in row else ""
    if key == "param_error" and value is not None:
        return f"{value:.3f}" + ("" if row["unique"] else " (not unique)")
    if isinstance(value, float):
        return f"{value:.3f}" if key != "wall_s" else f"{value:.1f}"
    return "" if value is None else str(value)


def table(rows: list[dict]) -> str:
    body = [[cell(r, k) for k, _ in COLUMNS] for r in rows]
    heads = [h for _, h in COLUMNS]
    widths = [max(len(h), *(len(b[i]) for b in body)) for i, h in enumerate(heads)]
    widths[2] = min(widths[2], 16)  # a long note may overflow its column
    line = "  ".join(h.ljust(w) for h, w in zip(heads, widths, strict=True))
    out = [line, "-" * len(line)]
    previous = None
    for r, b in zip(rows, body, strict=True):
        if previous is not None and r["problem"] != previous:
            out.append("")
        previous = r["problem"]
        out.append("  ".join(c.ljust(w) for c, w in zip(b, widths, strict=True)).rstrip())
    return "\n".join(out)


def write_csv(rows: list[dict], path: Path) -> None:
    keys = [k for k, _ in COLUMNS] + ["seeds", "failed", "note"]
    never = {"runs_to_band": "never"}
    cells = [
        [r.get(k) if r.get(k) is not None or "runs" not in r else never.get(k) for k in keys]
        for r in rows
    ]
    tables.write_csv(path, keys, cells)


def goals(rows: list[dict]) -> list[str]:
    """The two claims to check, problem by problem, stated whichever way they come out."""
    by = {(r["problem"], r["method"]): r for r in rows}
    lines = []
    for name in dict.fromkeys(r["problem"] for r in rows):
        g, f = by.get((name, "gsmc")), by.get((name, "factorial"))
        if not g or not f or "runs" not in g:
            continue
        third = f["runs"] / 3
        match = g.get("vs_factorial")
        ok = g["runs"] <= third and match is not None and match <= MATCH
        text = (
            f"{name}: GSMC spent {g['runs']:g} runs (a third of the factorial's is {third:.1f}), "
            f"its answer is {match:.3f} from the factorial's (match <= {MATCH:.3f}): "
            f"{'yes' if ok else 'NO'}"
        )
        mine = g["runs_to_band"] if g["runs_to_band"] is not None else np.inf
        for peer in ("grainlearning", "acces"):
            p = by.get((name, peer))
            if not p or "runs" not in p:
                text += f"; vs {peer}: not run"
                continue
            theirs = p["runs_to_band"] if p["runs_to_band"] is not None else np.inf
            verdict = "fewer" if mine < theirs else ("as many" if mine == theirs else "MORE")
            text += f"; {verdict} runs to band than {peer} ({cell(g, 'runs_to_band')} vs "
            text += f"{cell(p, 'runs_to_band')})"
        lines.append(text)
    return lines


SHORT = {"sliding_friction": "s", "rolling_friction": "r"}


def fmt(values: dict) -> str:
    def one(v):
        return f"{v[0]:.2f}..{v[1]:.2f}" if isinstance(v, list | tuple) else f"{v:.3g}"

    return " ".join(f"{SHORT.get(k, k)}={one(v)}" for k, v in values.items())


SPREAD_PROBLEMS = ("noisy", "ill_posed", "engine")


def spreads(data: dict, names=SPREAD_PROBLEMS) -> list[str]:
    """What each method answered on the problems where a single point says least, and
    how it reported its uncertainty there."""
    lines = [f"truth: {fmt(problems.TRUTH)} (on ill_posed one point of a valley)"]
    for name in names:
        for c in data["cases"]:
            if c["problem"] != name or c.get("error") or c["method"] == "random":
                continue
            parts = [f"answer {fmt(c['answer'])}"]
            if c.get("verdict"):
                parts.append(c["verdict"])
            parts += [f"{k} {fmt(v)}" for k, v in c.get("spread", {}).items()]
            parts.append(f"stop: {c['stop']}")
            lines.append(f"{name} seed {c['seed']} {LABELS[c['method']]}: " + "; ".join(parts))
    return lines


# --- the chart ---------------------------------------------------------------------------
def chart(data: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    names = list(dict.fromkeys(c["problem"] for c in data["cases"]))
    ncols = min(3, len(names) + 1)
    nrows = -(-(len(names) + 1) // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(5 * ncols, 4.4 * nrows), squeeze=False)
    floor = 1e-3
    budget = max(len(c.get("points", [])) for c in data["cases"])
    for ax, name in zip(axes.flat, names, strict=False):
        problem = problems.PROBLEMS[name]
        for method in METHODS:
            cases = [
                c
                for c in data["cases"]
                if c["method"] == method and c["problem"] == name and not c.get("error")
            ]
            if not cases:
                continue
            curves, spent = [], 0
            for c in cases:
                s = score(c, problem, None)
                # a method that stopped keeps its best: the seeds' median never rises
                values = np.maximum(np.array(s["curve"][:budget], dtype=float), floor)
                curve = np.full(budget, values[-1] if len(values) else np.nan)
                curve[: len(values)] = values
                curves.append(curve)
                spent = max(spent, len(values))
                if s.get("answer_error") is not None:
                    ax.plot(
                        s["runs"],
                        max(s["answer_error"], floor),
                        marker="*",
                        markersize=11,
                        color=COLORS[method],
                        markeredgecolor="black",
                        markeredgewidth=0.5,
                        linestyle="none",
                        zorder=5,
                    )
            curves = np.array(curves)[:, :spent]  # drawn as far as the longest seed went
            runs = np.arange(1, spent + 1)
            curves = np.where(np.isinf(curves), np.nan, curves)  # before a complete run
            with warnings.catch_warnings():  # all NaN before the first complete run
                warnings.simplefilter("ignore", RuntimeWarning)
                mid = np.nanmedian(curves, axis=0)
                low, high = np.nanmin(curves, axis=0), np.nanmax(curves, axis=0)
            label = LABELS[method] + (
                "\n(one batch; curve in grid order)" if method == "factorial" else ""
            )
            ax.step(runs, mid, where="post", color=COLORS[method], lw=1.8, label=label)
            if len(curves) > 1:
                ax.fill_between(
                    runs,
                    low,
                    high,
                    step="post",
                    color=COLORS[method],
                    alpha=0.12,
                    lw=0,
                )
        ax.axhline(1.0, color="black", lw=0.8, ls="--")
        ax.set_yscale("log")
        ax.set_ylim(floor * 0.7, None)
        ax.set_xlim(0, budget + 2)
        ax.set_title(f"{name}: {problem.description}", fontsize=10)
        ax.set_xlabel("runs")
        ax.set_ylabel("best cumulative error so far")
        ax.grid(True, which="major", alpha=0.3)
    legend_ax = axes.flat[len(names)]
    legend_ax.axis("off")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    star = plt.Line2D(
        [], [], marker="*", color="gray", markeredgecolor="black", linestyle="none", markersize=11
    )
    edge = plt.Line2D([], [], color="black", lw=0.8, ls="--")
    legend_ax.legend(
        [*handles, star, edge],
        [
            *labels,
            "the method's answer: the mean of its\n5 check seeds (analytic: without noise)",
            "error 1: one measure at its band edge",
        ],
        loc="center",
        fontsize=10,
        frameon=False,
        title=(
            f"median over seeds {data['seeds']} (ACCES: {data['acces_seeds']}),\n"
            "shade = range; cumulative error = sum ((y - t) / e)^2,\nfloored at 1e-3"
        ),
    )
    for ax in list(axes.flat)[len(names) + 1 :]:
        ax.axis("off")
    fig.suptitle("Calibration efficiency: best cumulative error of the evaluated points", y=0.995)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", nargs="+", default=list(problems.ANALYTIC))
    parser.add_argument("--engine", action="store_true", help="the LIGGGHTS problem only")
    parser.add_argument("--seeds", nargs="+", type=int, help="default 0 1 2 (--engine: 0)")
    parser.add_argument("--acces-seeds", type=int, help="how many of --seeds (default 1, all)")
    parser.add_argument("--budget", type=int, help="runs (default 64; --engine: 24)")
    parser.add_argument("--batch", type=int, default=2, help="GSMC proposals per round")
    parser.add_argument("--jobs", type=int, default=2, help="ACCES runner processes")
    parser.add_argument("--peers-python", type=Path, default=PEERS_PYTHON)
    parser.add_argument("--no-peers", action="store_true")
    parser.add_argument(
        "--methods",
        nargs="*",
        choices=DEMCAL_SIDE,
        default=list(DEMCAL_SIDE),
        help="the methods run in this environment (default all; none: the peers alone, "
        "written to <stem>_peers.*)",
    )
    parser.add_argument("--levels", type=int, default=8, help="factorial levels per parameter")
    parser.add_argument("--chart-only", action="store_true")
    parser.add_argument("--out", type=Path, default=HERE / "out")
    args = parser.parse_args(argv)
    if args.engine:
        args.problems = ["engine"]
    args.seeds = args.seeds or ([0] if args.engine else [0, 1, 2])
    args.acces_seeds = args.acces_seeds or (len(args.seeds) if args.engine else 1)
    args.budget = args.budget or (ENGINE_BUDGET if args.engine else 64)
    unknown = [p for p in args.problems if p not in problems.PROBLEMS]
    if unknown:
        parser.error(f"unknown problem(s) {unknown}; known: {', '.join(problems.PROBLEMS)}")
    args.out.mkdir(parents=True, exist_ok=True)
    stem = args.out / ("calibration_efficiency" + ("_engine" if args.engine else ""))
    if not args.methods:
        stem = stem.with_name(stem.name + "_peers")
    if args.chart_only:
        data = json.loads(stem.with_suffix(".json").read_text())
    else:
        data = run_all(args)
        stem.with_suffix(".json").write_text(json.dumps(data, indent=1))
    rows = summarise(data)
    print(table(rows))
    for method, note in data["versions"].items():
        print(f"{LABELS[method]}: {note}")
    print()
    print("\n".join(goals(rows)))
    print()
    print("\n".join(spreads(data, [n for n in SPREAD_PROBLEMS if n in args.problems])), flush=True)
    write_csv(rows, stem.with_suffix(".csv"))
    chart(data, stem.with_suffix(".png"))
    print(f"wrote {stem}.csv, .json and .png", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
