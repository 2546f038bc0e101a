"""Multi-fidelity GSMC against single-fidelity GSMC on an analytic two-level problem.

The faithful deck is bench/problems.py's crossing problem (aor + mass) with every run
scattered by one band (``--problem three_parameter``: restitution as a third parameter,
a rebound height as a third measure; ``MF_PROBLEMS``); the cheap deck (bench/mf_surface.py's
``cheap``) is flatter (0.75 of the response about the box centre), shifted by 2 bands
x (0.5 + sliding friction in the unit box), scattered by 1.5 bands, and 20x cheaper. 5 seeds each:
``MultiFidelityGSMC`` (levels smoke/faithful, costs 1/20) against ``GSMC`` on the
faithful deck alone, both at confidence 0.9 and the same precision, batches of 2.

Per case: total cost to the stop (faithful-run equivalents), the answer's unit-box
distance to the truth, whether the truth is inside the region, whether the answer is
truly in the faithful bands (noise-free), the verdict; and per round the noise-free
cumulative error of the current answer against the cost so far (the chart), with the
cost at which the answer first is, and stays, inside the bands.

    .venv/bin/python bench/multifidelity.py                 # ~15-25 min on 2 processes
    .venv/bin/python bench/multifidelity.py --precision 1.0 # a looser stop
    .venv/bin/python bench/multifidelity.py --chart-only

Writes bench/out/multifidelity.{json,csv,png} (``multifidelity_<problem>.*`` for another
problem); the .jsonl beside them holds every case as it ends, so an interrupted run
resumes (delete it to start afresh).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from collections.abc import Callable, Mapping
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import mf_surface as models
import numpy as np
import problems
import tables

HERE = Path(__file__).resolve().parent
SEEDS = (0, 1, 2, 3, 4)
LEVELS = ("smoke", "faithful")
COSTS = (1.0, 20.0)
#: Runs of the single-fidelity GSMC, faithful-run equivalents of the MF one, per problem:
#: above what either needs, so that neither stops on it.
BUDGETS = {"crossing": 40, "three_parameter": 80}
METHODS = ("gsmc_mf", "gsmc")
COLORS = {"gsmc_mf": "tab:blue", "gsmc": "tab:gray"}


@dataclass(frozen=True)
class MFProblem:
    """A faithful deck and a cheap one over a parameter box; the targets are the faithful
    measures at ``truth``, with bands ``errors``."""

    name: str
    space: Mapping[str, tuple[float, float]]
    truth: Mapping[str, float]
    errors: Mapping[str, float]
    faithful: Callable[[str, Mapping[str, float]], float]
    cheap: Callable[[str, Mapping[str, float]], float]

    @property
    def targets(self) -> dict[str, float]:
        return {m: self.faithful(m, self.truth) for m in self.errors}

    def clean(self, params: Mapping[str, float]) -> dict[str, float]:
        return {m: self.faithful(m, params) for m in self.errors}

    def cumulative(self, values: Mapping[str, float]) -> float:
        return float(sum(((values[m] - t) / self.errors[m]) ** 2 for m, t in self.targets.items()))

    def inside(self, values: Mapping[str, float]) -> bool:
        return all(abs(values[m] - t) <= self.errors[m] for m, t in self.targets.items())

    def to_unit(self, params: Mapping[str, float]) -> np.ndarray:
        return np.array([(params[n] - lo) / (hi - lo) for n, (lo, hi) in self.space.items()])

    def from_unit(self, unit) -> dict[str, float]:
        return {
            n: lo + float(u) * (hi - lo)
            for (n, (lo, hi)), u in zip(self.space.items(), unit, strict=True)
        }

    def distance(self, params: Mapping[str, float]) -> float:
        return float(np.linalg.norm(self.to_unit(params) - self.to_unit(self.truth)))


#: A third parameter (restitution) and a third measure that answers mostly to it (a
#: rebound height); the crossing pair gains a slight restitution term. Three parameters:
#: GSMC's own start and the shape it must learn grow, the discrepancy stays as simple.
SPACE_3 = {**problems.SPACE, "restitution": (0.1, 0.9)}
TRUTH_3 = {**problems.TRUTH, "restitution": 0.45}
ERRORS_3 = {**problems.CROSSING, "rebound_m": 0.004}
CENTRE_3 = {n: 0.5 * (lo + hi) for n, (lo, hi) in SPACE_3.items()}


def faithful_3(name: str, params: Mapping[str, float]) -> float:
    s, e = params["sliding_friction"], params["restitution"]
    if name == "aor_deg":
        return problems.measure(name, params) - 3.0 * e
    if name == "mass_kg":
        return problems.measure(name, params) + 0.5 * e
    return 0.02 + 0.08 * e * e - 0.01 * s


def cheap_3(name: str, params: Mapping[str, float]) -> float:
    """As bench/mf_surface.py's ``cheap``: flattened to CHEAP_SLOPE about the box centre,
    shifted by CHEAP_SHIFT bands x (0.5 + sliding friction in the unit box)."""
    centre = faithful_3(name, CENTRE_3)
    lo, hi = SPACE_3["sliding_friction"]
    sliding = (params["sliding_friction"] - lo) / (hi - lo)
    flat = centre + models.CHEAP_SLOPE * (faithful_3(name, params) - centre)
    return flat + models.CHEAP_SHIFT * ERRORS_3[name] * (0.5 + sliding)


MF_PROBLEMS = {
    "crossing": MFProblem(
        "crossing",
        problems.SPACE,
        problems.TRUTH,
        dict(problems.CROSSING),
        models.faithful,
        models.cheap,
    ),
    "three_parameter": MFProblem(
        "three_parameter", SPACE_3, TRUTH_3, ERRORS_3, faithful_3, cheap_3
    ),
}


def evaluate(problem: MFProblem, level: str, params, rng, faithful_scatter: float) -> dict:
    model, scatter = (
        (problem.cheap, models.CHEAP_SCATTER)
        if level == "smoke"
        else (problem.faithful, faithful_scatter)
    )
    return {
        m: model(m, params) + scatter * e * float(rng.normal()) for m, e in problem.errors.items()
    }


def case(
    method: str,
    seed: int,
    precision: float,
    faithful_scatter: float = 1.0,
    problem_name: str = "crossing",
) -> dict:
    from orchestrator.calibrate.gsmc import GSMC
    from orchestrator.calibrate.gsmc_mf import MultiFidelityGSMC
    from orchestrator.workflow.targets import Target

    PROBLEM = MF_PROBLEMS[problem_name]
    targets = {m: Target(value=t, error=PROBLEM.errors[m]) for m, t in PROBLEM.targets.items()}
    common = {"batch": 2, "seed": seed, "confidence": 0.9, "precision": precision}
    if method == "gsmc_mf":
        cal = MultiFidelityGSMC(
            PROBLEM.space,
            targets,
            levels=LEVELS,
            costs=COSTS,
            budget_cost=BUDGETS[problem_name],
            **common,
        )
    else:
        cal = GSMC(PROBLEM.space, targets, budget=BUDGETS[problem_name], **common)
    rng = np.random.default_rng([seed, 23])
    start = time.perf_counter()
    while not cal.done:
        asked = cal.ask()
        if not asked:
            break
        levels = cal.asked_levels if method == "gsmc_mf" else ["faithful"] * len(asked)
        for params, level in zip(asked, levels, strict=True):
            values = evaluate(PROBLEM, level, params, rng, faithful_scatter)
            if method == "gsmc_mf":
                cal.tell(params, values, level=level)
            else:
                cal.tell(params, values)
    result = cal.result()
    answer = result.parameters
    cost = result.extra["cost"] if method == "gsmc_mf" else float(result.runs)
    trace = []
    for row in cal.history:
        params = PROBLEM.from_unit(row["answer"])
        clean = PROBLEM.clean(params)
        trace.append(
            {
                "cost": row["cost"] if method == "gsmc_mf" else float(row["runs"]),
                "error": PROBLEM.cumulative(clean),
                "in_band": PROBLEM.inside(clean),
                "p": row["p_in_band"],
            }
        )
    clean = PROBLEM.clean(answer)
    trace.append(
        {
            "cost": cost,
            "error": PROBLEM.cumulative(clean),
            "in_band": PROBLEM.inside(clean),
            "p": result.probability,
        }
    )
    return {
        "problem": problem_name,
        "method": method,
        "seed": seed,
        "precision": precision,
        "faithful_scatter": faithful_scatter,
        "cost": cost,
        "runs_per_level": result.extra.get("runs_per_level", {"faithful": result.runs}),
        "rho": result.extra.get("rho"),
        "answer": answer,
        "distance": PROBLEM.distance(answer),
        "truth_in_region": result.region.contains(PROBLEM.truth),
        "probability": result.probability,
        "in_band": PROBLEM.inside(clean),
        "verdict": result.verdict,
        "stop": result.stop_reason,
        "cost_in_band": cost_in_band(trace),
        "trace": trace,
        "wall_s": time.perf_counter() - start,
    }


def cost_in_band(trace: list[dict]) -> float | None:
    """The cost from which the current answer is, and stays, inside the bands."""
    since = None
    for row in trace:
        if not row["in_band"]:
            since = None
        elif since is None:
            since = row["cost"]
    return since


def run_all(args, log: Path) -> list[dict]:
    done = [json.loads(line) for line in log.read_text().splitlines()] if log.exists() else []
    seen = {(c["method"], c["seed"], c["precision"], _scatter(c), _problem(c)) for c in done}
    jobs = [
        (method, seed, precision, scatter, args.problem)
        for scatter in args.faithful_scatter
        for precision in args.precision
        for seed in args.seeds
        for method in METHODS
        if (method, seed, precision, scatter, args.problem) not in seen
    ]
    out = list(done)
    with (
        ProcessPoolExecutor(args.jobs, initializer=os.nice, initargs=(10,)) as pool,
        log.open("a") as sink,
    ):
        futures = [pool.submit(case, *job) for job in jobs]
        for k, future in enumerate(futures):
            c = future.result()
            out.append(c)
            sink.write(json.dumps(c) + "\n")
            sink.flush()
            print(
                f"  [{k + 1}/{len(futures)}] {c['method']} seed {c['seed']} precision "
                f"{c['precision']:g} faithful scatter {_scatter(c):g}: cost {c['cost']:.1f} "
                f"d={c['distance']:.3f} "
                f"in_band={c['in_band']} {c['verdict']} ({c['wall_s']:.0f} s)",
                file=sys.stderr,
                flush=True,
            )
    return out


def _problem(case: dict) -> str:
    """The problem of a case (crossing before the option existed)."""
    return case.get("problem", "crossing")


def _scatter(case: dict) -> float:
    """The faithful deck's scatter of a case, in bands (1 before the option existed)."""
    return case.get("faithful_scatter", 1.0)


def summarise(cases: list[dict]) -> list[dict]:
    rows = []
    for precision, scatter in dict.fromkeys((c["precision"], _scatter(c)) for c in cases):
        for method in METHODS:
            mine = [
                c
                for c in cases
                if c["method"] == method and (c["precision"], _scatter(c)) == (precision, scatter)
            ]
            if not mine:
                continue
            in_band_costs = [c["cost_in_band"] for c in mine if c["cost_in_band"] is not None]
            levels = {}
            for c in mine:
                for name, n in c["runs_per_level"].items():
                    levels.setdefault(name, []).append(n)
            rows.append(
                {
                    "precision": precision,
                    "faithful_scatter": scatter,
                    "method": method,
                    "seeds": len(mine),
                    "cost": statistics.median(c["cost"] for c in mine),
                    "cost_max": max(c["cost"] for c in mine),
                    "runs": ", ".join(f"{n} {statistics.median(v):g}" for n, v in levels.items()),
                    "distance": statistics.median(c["distance"] for c in mine),
                    "distance_max": max(c["distance"] for c in mine),
                    "truth_in_region": sum(c["truth_in_region"] for c in mine),
                    "in_band": sum(c["in_band"] for c in mine),
                    "cost_in_band": statistics.median(in_band_costs) if in_band_costs else None,
                    "verdicts": ", ".join(
                        f"{v} x{[c['verdict'] for c in mine].count(v)}"
                        for v in dict.fromkeys(c["verdict"] for c in mine)
                    ),
                    "rho": _rho(mine),
                }
            )
    return rows


def _rho(cases: list[dict]) -> str:
    values = {}
    for c in cases:
        for name, rhos in (c["rho"] or {}).items():
            values.setdefault(name, []).append(rhos[0])
    return ", ".join(f"{n} {statistics.median(v):.2f}" for n, v in values.items()) or "-"


def table(rows: list[dict]) -> str:
    heads = (
        "faithful scatter",
        "precision",
        "method",
        "cost to stop [max]",
        "runs (median)",
        "median dist [max]",
        "truth in region",
        "answer in band",
        "cost to stay in band",
        "verdicts",
        "rho (median)",
    )
    body = []
    for r in rows:
        n = r["seeds"]
        body.append(
            (
                f"{r['faithful_scatter']:g}",
                f"{r['precision']:g}",
                r["method"],
                f"{r['cost']:.1f} [{r['cost_max']:.1f}]",
                r["runs"],
                f"{r['distance']:.3f} [{r['distance_max']:.3f}]",
                f"{r['truth_in_region']}/{n}",
                f"{r['in_band']}/{n}",
                "-" if r["cost_in_band"] is None else f"{r['cost_in_band']:.1f}",
                r["verdicts"],
                r["rho"],
            )
        )
    return tables.aligned(heads, body)


def goals(rows: list[dict]) -> list[str]:
    lines = []
    for key in dict.fromkeys((r["precision"], r["faithful_scatter"]) for r in rows):
        precision, scatter = key
        by = {r["method"]: r for r in rows if (r["precision"], r["faithful_scatter"]) == key}
        if set(by) != set(METHODS):
            continue
        mf, single = by["gsmc_mf"], by["gsmc"]
        ratio = single["cost"] / mf["cost"]
        same = mf["verdicts"] == single["verdicts"]
        ok = ratio >= 3.0 and mf["in_band"] == mf["seeds"] and same
        lines.append(
            f"precision {precision:g}, faithful scatter {scatter:g}: single / MF median cost "
            f"to stop = {single['cost']:.1f} / "
            f"{mf['cost']:.1f} = {ratio:.2f}x (goal >= 3x), MF answers in band "
            f"{mf['in_band']}/{mf['seeds']}, verdicts {mf['verdicts']} vs {single['verdicts']}: "
            f"{'yes' if ok else 'NO'}"
        )
        if mf["cost_in_band"] and single["cost_in_band"]:
            lines.append(
                f"precision {precision:g}, faithful scatter {scatter:g}: median cost until the "
                f"answer stays in band: single "
                f"{single['cost_in_band']:.1f}, MF {mf['cost_in_band']:.1f} "
                f"({single['cost_in_band'] / mf['cost_in_band']:.2f}x)"
            )
    return lines


def write_csv(cases: list[dict], path: Path) -> None:
    keys = [
        "faithful_scatter",
        "precision",
        "method",
        "seed",
        "cost",
        "distance",
        "truth_in_region",
    ]
    keys += ["probability", "in_band", "cost_in_band", "verdict", "wall_s"]
    rows = [
        [
            *({**c, "faithful_scatter": _scatter(c)}[k] for k in keys),
            json.dumps(c["runs_per_level"]),
        ]
        for c in cases
    ]
    tables.write_csv(path, [*keys, "runs_per_level"], rows)


def chart(cases: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    precisions = list(dict.fromkeys((c["precision"], _scatter(c)) for c in cases))
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8))
    ax = axes[0]
    for method in METHODS:
        for k, c in enumerate(c for c in cases if c["method"] == method):
            if (c["precision"], _scatter(c)) != precisions[0]:
                continue
            cost = [row["cost"] for row in c["trace"]]
            error = [max(row["error"], 1e-3) for row in c["trace"]]
            ax.step(
                cost,
                error,
                where="post",
                color=COLORS[method],
                alpha=0.7,
                label=method if k == 0 else None,
            )
            ax.plot(cost[-1], error[-1], "o", color=COLORS[method], ms=4)
    ax.axhline(1.0, color="black", ls="--", lw=0.8)
    ax.set(
        yscale="log",
        xlabel="cumulative cost (faithful-run equivalents)",
        ylabel="noise-free cumulative error of the current answer",
        title=f"answer error against cost (precision {precisions[0][0]:g}, faithful "
        f"scatter {precisions[0][1]:g})\ndots: stops; dashed: error 1",
    )
    ax.legend()
    ax = axes[1]
    for method in METHODS:
        mine = [c for c in cases if c["method"] == method]
        ax.scatter(
            [c["cost"] for c in mine],
            [max(c["distance"], 1e-3) for c in mine],
            color=COLORS[method],
            marker="o",
            label=method,
        )
        for c in mine:
            ax.annotate(
                f"p{c['precision']:g} s{_scatter(c):g}",
                (c["cost"], max(c["distance"], 1e-3)),
                xytext=(3, 3),
                textcoords="offset points",
                fontsize=6,
            )
    ax.set(
        yscale="log",
        xlabel="cost to stop (faithful-run equivalents)",
        ylabel="answer distance to the truth (unit box)",
        title="where each calibration stopped",
    )
    ax.legend()
    fig.suptitle(
        f"{_problem(cases[0])}: multi-fidelity GSMC (smoke: 1/20 the cost, biased,\n"
        f"scatter 1.5 bands) vs GSMC on the faithful deck alone; {len(cases)} cases "
        "(s: faithful scatter in bands)"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", nargs="+", type=int, default=list(SEEDS))
    parser.add_argument("--precision", nargs="+", type=float, default=[0.25])
    parser.add_argument("--faithful-scatter", nargs="+", type=float, default=[1.0], help="in bands")
    parser.add_argument("--problem", choices=sorted(MF_PROBLEMS), default="crossing")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--chart-only", action="store_true")
    parser.add_argument("--out", type=Path, default=HERE / "out")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    stem = args.out / (
        "multifidelity" if args.problem == "crossing" else f"multifidelity_{args.problem}"
    )
    if args.chart_only:
        cases = json.loads(stem.with_suffix(".json").read_text())["cases"]
    else:
        cases = run_all(args, stem.with_suffix(".jsonl"))
        cases = [
            c
            for c in cases
            if c["precision"] in args.precision
            and _problem(c) == args.problem
            and c["seed"] in args.seeds
            and _scatter(c) in args.faithful_scatter
        ]
        stem.with_suffix(".json").write_text(json.dumps({"cases": cases}, indent=1))
    rows = summarise(cases)
    print(table(rows))
    print()
    print("\n".join(goals(rows)))
    write_csv(cases, stem.with_suffix(".csv"))
    chart(cases, stem.with_suffix(".png"))
    print(f"wrote {stem}.json, .csv and .png", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
