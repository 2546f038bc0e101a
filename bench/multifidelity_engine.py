"""Multi-fidelity GSMC against single-fidelity GSMC on the real engine (issue 17).

bench/multifidelity_engine.yaml: sliding and rolling friction from a periodic draw-down
slab and a 1000-sphere lifting cylinder (the faithful rung), with a cheap rung of a
half-deep slab and a 300-sphere cylinder. Per calibrator seed, ``MultiFidelityGSMC``
(both rungs) and ``GSMC`` (the faithful rung alone, the same file without
``calibration.fidelities``) run one after the other, their order alternating by seed, to
the same budget in faithful-run equivalents. Each answer is then rerun on the faithful
decks on RERUNS seeds from RERUN_SEED, which no calibration run uses, and judged by
its seed means.

    .venv/bin/python bench/multifidelity_engine.py run --seeds 0 1 2  # ~40 min a seed, 2 cores
    .venv/bin/python bench/multifidelity_engine.py table              # no engine
    .venv/bin/python bench/multifidelity_engine.py seeds              # seeds 1-3 at the answers

Engine work is the particle-steps of every run (read from its engine log), so a loaded
machine changes the wall time, not the comparison. Each round's answer is also scored
against the pooled faithful surface (every faithful run of every calibration and rerun),
which gives the chart of answer error against engine work. Writes
bench/out/multifidelity_engine/{table.md,results.json,multifidelity_engine.png}
(``seeds``: seed_check.md).
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import statistics
import sys
from pathlib import Path

import matplotlib
import numpy as np
import tables
from multifidelity import cost_in_band

from orchestrator.api import calibrate
from orchestrator.calibrate.from_workflow import measure_keys
from orchestrator.calibrate.space import Space
from orchestrator.calibrate.surrogate import Surface
from orchestrator.io.enginelog import read_particle_steps
from orchestrator.layout import CALIBRATION_DIR
from orchestrator.sweep.launcher import run_sweep
from orchestrator.sweep.ledger import Ledger
from orchestrator.workflow.load import load_workflow
from orchestrator.workflow.schema import Workflow

matplotlib.use("Agg")
import matplotlib.pyplot as plt

HERE = Path(__file__).resolve().parent
WORKFLOW = HERE / "multifidelity_engine.yaml"
OUT = HERE / "out" / "multifidelity_engine"
METHODS = ("gsmc_mf", "gsmc")
#: The faithful rung alone: the baseline calibration.
SINGLE = ["calibration.fidelities=[]"]
#: Engine seeds of the answers' reruns (RERUN_SEED, +1, ...); calibrations use 1, 2, ...
#: and the targets 101-105.
RERUN_SEED = 201
RERUNS = 5
TRUTH = {"sliding_friction": 0.55, "rolling_friction": 0.25}


def case_dir(method: str, seed: int) -> Path:
    return OUT / f"{method}_{seed}"


def order(seed: int) -> tuple[str, ...]:
    """Both methods for one calibrator seed, the first alternating by seed."""
    return METHODS if seed % 2 == 0 else METHODS[::-1]


def run_case(method: str, seed: int, workers: int) -> dict:
    """One calibration (resumed from its ledger if started), and its answer's reruns."""
    overrides = [f"calibration.seed={seed}", f"executor.workers={workers}"]
    if method == "gsmc":
        overrides += SINGLE
    out = case_dir(method, seed)
    result = calibrate(WORKFLOW, overrides, out=out).result
    answer = dict(result.parameters)
    rerun = rerun_faithful(answer, out / "rerun", workers)
    return {"method": method, "seed": seed, "answer": answer, "rerun": rerun}


def rerun_faithful(answer: dict[str, float], out: Path, workers: int) -> dict[str, list[float]]:
    """The faithful decks at ``answer`` on RERUNS fresh engine seeds: measure -> values."""
    seeds = [f"experiments.{k}.seed={RERUN_SEED}" for k in range(len(single().experiments))]
    workflow = load_workflow(WORKFLOW, SINGLE + seeds).with_values(answer)
    report = run_sweep(workflow, out=out, points=[{}], repeats=RERUNS, workers=workers)
    values: dict[str, list[float]] = {}
    for config in workflow.experiments:
        for row in report.rows:
            if row["label"] != config.label or row["status"] != "complete":
                continue
            for measure in config.targets:
                values.setdefault(f"{config.label}.{measure}", []).append(
                    float(row["measures"][measure])
                )
    return values


@functools.cache
def single() -> Workflow:
    """The faithful rung alone, as the single-fidelity baseline runs it."""
    return load_workflow(WORKFLOW, SINGLE)


@functools.cache
def cheap_marks() -> tuple[tuple[str, str, object], ...]:
    """(experiment kind, geometry key, value) of each geometry override of the cheap rung:
    a run with one of them is a cheap run."""
    workflow = load_workflow(WORKFLOW)
    marks = []
    for path, value in workflow.calibration.fidelities[0].overrides.items():
        head, index, group, key = ([*path.split("."), "", ""])[:4]
        if head == "experiments" and group == "geometry":
            marks.append((workflow.experiments[int(index)].kind, key, value))
    return tuple(marks)


def engine_work(out: Path) -> dict[str, float]:
    """Particle-steps of every run in ``out``'s ledger, summed per rung (``cheap_marks``
    tell a cheap run)."""
    work: dict[str, float] = {}
    with Ledger.of(out, create=False) as ledger:
        rows = ledger.rows()
    for row in rows:
        run_dir = out / row["run_dir"]
        log = run_dir / "log.liggghts"
        if not log.exists():
            continue
        spec = json.loads((run_dir / "spec.json").read_text())
        geometry = spec.get("geometry", {})
        cheap = any(
            spec["experiment"] == kind and geometry.get(key) == value
            for kind, key, value in cheap_marks()
        )
        level = "cheap" if cheap else "faithful"
        work[level] = work.get(level, 0.0) + read_particle_steps(log)
    return work


def load_case(method: str, seed: int) -> dict | None:
    """A finished case: its saved calibration, reruns and engine work (None if unfinished)."""
    out = case_dir(method, seed)
    saved, rerun = out / CALIBRATION_DIR / "calibration.json", out / "rerun.json"
    if not (saved.exists() and rerun.exists()):
        return None
    return {
        "method": method,
        "seed": seed,
        "calibration": json.loads(saved.read_text()),
        "rerun": json.loads(rerun.read_text())["rerun"],
        "work": engine_work(out),
    }


def faithful_runs(cases: list[dict]) -> tuple[np.ndarray, dict[str, list[float]]]:
    """Every faithful run of every case and rerun: unit-box points and values by measure."""
    first = cases[0]["calibration"]
    names = list(first["targets"])
    points, values = [], {n: [] for n in names}
    for case in cases:
        for obs in case["calibration"]["observations"]:
            if obs.get("failed") or obs.get("level", "faithful") != "faithful":
                continue
            points.append(to_unit(obs["parameters"]))
            for n in names:
                values[n].append(float(obs["measures"][n]))
        answer = to_unit(case["calibration"]["parameters"])
        reruns = {n: case["rerun"][rerun_key(n)] for n in names}
        for k in range(min(len(v) for v in reruns.values())):
            points.append(answer)
            for n in names:
                values[n].append(reruns[n][k])
    return np.array(points), values


def to_unit(params: dict[str, float]) -> np.ndarray:
    """A point in the calibration box of bench/multifidelity_engine.yaml, as unit coordinates."""
    return Space.of(single().parameters).to_unit([params])[0]


@functools.cache
def rerun_key(target: str) -> str:
    """The rerun's ``label.measure`` of a calibration target name (a measure only one
    experiment has is named without its label)."""
    keys = measure_keys(single())
    return next(f"{label}.{measure}" for (label, measure), key in keys.items() if key == target)


def reference_surfaces(cases: list[dict]) -> dict[str, Surface]:
    points, values = faithful_runs(cases)
    return {n: Surface(points, np.array(v)) for n, v in values.items()}


def scored(targets: dict, means: dict[str, float]) -> tuple[float, bool]:
    """The largest miss in band half-widths, and whether every mean is inside its band."""
    worst = max(abs(means[n] - t["value"]) / t["error"] for n, t in targets.items())
    return float(worst), worst <= 1.0


def faithful_set_work(cases: list[dict]) -> float:
    """Mean particle-steps of one faithful set (both decks), from the single-fidelity cases."""
    per = [c["work"]["faithful"] / c["calibration"]["runs"] for c in cases if c["method"] == "gsmc"]
    return statistics.fmean(per)


def summarise(cases: list[dict]) -> tuple[list[dict], dict]:
    surfaces = reference_surfaces(cases)
    unit = faithful_set_work(cases)
    rows = []
    for case in cases:
        cal = case["calibration"]
        targets = cal["targets"]
        means = {n: statistics.fmean(case["rerun"][rerun_key(n)]) for n in targets}
        stds = {n: statistics.stdev(case["rerun"][rerun_key(n)]) for n in targets}
        error, inside = scored(targets, means)
        count = len(case["rerun"][rerun_key(next(iter(targets)))])
        trace = []
        for row in cal["history"]:
            x = np.array(row["answer"])[None]
            predicted = {n: float(s.predict_mean(x)[0][0]) for n, s in surfaces.items()}
            err, ok = scored(targets, predicted)
            spent = row.get("cost", row.get("runs"))
            trace.append({"cost": float(spent), "error": err, "in_band": ok})
        work = sum(case["work"].values())
        rows.append(
            {
                "method": case["method"],
                "seed": case["seed"],
                "verdict": cal["verdict"],
                "answer": cal["parameters"],
                "region": cal["region"]["extent"] if cal.get("region") else None,
                "stop": cal["stop_reason"],
                "runs_per_level": cal.get("runs_per_level") or {"faithful": cal["runs"]},
                "work": case["work"],
                "cost": work / unit,
                "rerun_means": means,
                "rerun_stds": stds,
                "misses": {n: (means[n] - t["value"]) / t["error"] for n, t in targets.items()},
                "miss_se": {n: stds[n] / t["error"] / count**0.5 for n, t in targets.items()},
                "cost_in_band": cost_in_band(trace),
                "rerun_error": error,
                "rerun_in_band": inside,
                "distance": float(np.linalg.norm(to_unit(cal["parameters"]) - to_unit(TRUTH))),
                "trace": trace,
            }
        )
    return rows, {"faithful_set_particle_steps": unit}


def table(rows: list[dict]) -> str:
    heads = [
        "method",
        "seed",
        "verdict",
        "answer (sliding, rolling)",
        "runs (cheap / faithful sets)",
        "engine work, particle-steps",
        "faithful-set equivalents",
        "rerun misses, bands (+- se)",
        "rerun in band",
        "pooled surface: in band from",
    ]
    body = []
    for r in rows:
        body.append(
            [
                r["method"],
                str(r["seed"]),
                r["verdict"],
                ", ".join(f"{v:.3f}" for v in r["answer"].values()),
                " / ".join(str(r["runs_per_level"].get(k, 0)) for k in ("cheap", "faithful")),
                f"{sum(r['work'].values()):.3g}",
                f"{r['cost']:.1f}",
                ", ".join(f"{r['misses'][n]:+.2f} +- {r['miss_se'][n]:.2f}" for n in r["misses"]),
                "yes" if r["rerun_in_band"] else "no",
                "-" if r["cost_in_band"] is None else f"{r['cost_in_band']:.1f}",
            ]
        )
    return tables.markdown(heads, body)


def verdict_lines(rows: list[dict]) -> list[str]:
    """Per method: median cost, answers in band on their reruns, and the ratio asked for."""
    lines, cost = [], {}
    for method in METHODS:
        mine = [r for r in rows if r["method"] == method]
        if not mine:
            continue
        cost[method] = statistics.median(r["cost"] for r in mine)
        entered = [r["cost_in_band"] for r in mine if r["cost_in_band"] is not None]
        lines.append(
            f"{method}: {len(mine)} seeds, median cost {cost[method]:.1f} faithful sets, "
            f"reruns in band {sum(r['rerun_in_band'] for r in mine)}/{len(mine)}, verdicts "
            f"{', '.join(sorted({r['verdict'] for r in mine}))}, median cost from which the "
            f"answer stays in band (pooled surface) "
            + (f"{statistics.median(entered):.1f}" if entered else "-")
        )
    if len(cost) == 2:
        lines.append(
            f"single / MF median cost = {cost['gsmc'] / cost['gsmc_mf']:.2f}x (goal >= 3x)"
        )
    return lines


def chart(rows: list[dict], path: Path) -> None:
    fig, ax = plt.subplots(figsize=(7, 4.5))
    colors = {"gsmc_mf": "tab:blue", "gsmc": "tab:gray"}
    for r in rows:
        cost = [t["cost"] for t in r["trace"]]
        error = [t["error"] for t in r["trace"]]
        label = f"{r['method']} seed {r['seed']}"
        style = ("-", "--", ":", "-.")[r["seed"] % 4]
        ax.plot(cost, error, style, color=colors[r["method"]], label=label)
        ax.plot(cost[-1], r["rerun_error"], "o", color=colors[r["method"]])
    ax.axhline(1.0, color="k", lw=0.6)
    ax.set_ylim(bottom=0)
    ax.set_xlabel("engine work spent, in faithful-set equivalents (particle-steps / mean set)")
    ax.set_ylabel("largest miss, band half-widths (<= 1: in band)")
    ax.set_title(
        "Each round's answer on the pooled faithful surface; dots: its 5-seed rerun at the end",
        fontsize=10,
    )
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


#: Engine seeds of the seed check: the calibrations' own (1) and two more.
CHECK_SEEDS = 3


def seed_check(cases: list[dict], workers: int) -> list[str]:
    """Whether the calibrations' engine seed reads apart from others where they answered:
    the faithful decks at every answer on seeds 1..CHECK_SEEDS, each seed's mean
    deviation from the answer's 5-seed rerun, over the answers, in band half-widths
    (with its standard error). A seed whose effect is shared across nearby sets reads
    off zero; independent draws read zero within their error."""
    targets = cases[0]["calibration"]["targets"]
    points = [c["calibration"]["parameters"] for c in cases]
    report = run_sweep(
        single(), out=OUT / "seed_check", points=points, repeats=CHECK_SEEDS, workers=workers
    )
    deviations: dict[tuple[int, str], list[float]] = {}
    for case, point in zip(cases, points, strict=True):
        for row in report.rows:
            if row["status"] != "complete" or any(
                abs(row["parameters"][k] - v) > 1e-12 for k, v in point.items()
            ):
                continue
            for name, target in targets.items():
                label, measure = rerun_key(name).split(".", 1)
                if row["label"] != label:
                    continue
                value = float(row["measures"][measure])
                if not math.isfinite(value):
                    continue
                rerun = statistics.fmean(case["rerun"][rerun_key(name)])
                deviations.setdefault((row["seed"], name), []).append(
                    (value - rerun) / target["error"]
                )
    lines = []
    for (seed, name), values in sorted(deviations.items()):
        se = statistics.stdev(values) / len(values) ** 0.5 if len(values) > 1 else math.nan
        lines.append(
            f"seed {seed} {name}: mean deviation from the reruns {statistics.fmean(values):+.2f}"
            f" +- {se:.2f} bands over {len(values)} answers"
        )
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="calibrate with both methods per seed, rerun the answers")
    run.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    run.add_argument("--workers", type=int, default=2)
    sub.add_parser("table", help="tabulate and chart the finished cases (no engine)")
    check = sub.add_parser("seeds", help="the calibrations' seed against others at the answers")
    check.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    if args.command == "run":
        for seed in args.seeds:
            for method in order(seed):
                case = run_case(method, seed, args.workers)
                means = {m: round(statistics.fmean(v), 2) for m, v in case["rerun"].items()}
                print(f"{method} seed {seed}: answer {case['answer']}, rerun means {means}")
                (case_dir(method, seed) / "rerun.json").write_text(json.dumps(case, indent=1))
        return 0
    cases = [c for s in range(10) for m in METHODS if (c := load_case(m, s)) is not None]
    if not cases:
        raise SystemExit(f"no finished case under {OUT}")
    if args.command == "seeds":
        text = "\n".join(seed_check(cases, args.workers))
        print(text)
        (OUT / "seed_check.md").write_text(text + "\n")
        return 0
    rows, extra = summarise(cases)
    text = table(rows) + "\n\n" + "\n".join(verdict_lines(rows))
    print(text)
    (OUT / "table.md").write_text(text + "\n")
    (OUT / "results.json").write_text(json.dumps({"cases": rows, **extra}, indent=1))
    chart(rows, OUT / "multifidelity_engine.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
