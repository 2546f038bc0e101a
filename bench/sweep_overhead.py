"""What the sweep adds to the engine, and how close each deck runs to the raw engine.

Issue 18, item 3. For every deck (a workflow's first run), paired and interleaved over
``--repeats`` rounds, the order of the pair alternating round to round:

  by hand   the deck rendered beforehand (untimed), then ``liggghts`` timed on it alone,
            with the runner's own argv and environment;
  sweep     ``run_sweep`` of that one run into a fresh ledger, timed whole: render,
            engine, measure, ParaView files, ledger.

The overhead of a deck is the mean over rounds of sweep / by hand, with its spread, and
the same with the engine's loop time taken out of both (the time outside the loop, sweep
less by hand, over the hand wall): the loop follows the machine's load, the rest much
less, so the second resolves a few per cent where the first cannot. The goal is at most
1.03. Every round also runs the *raw engine*: a settled bed of
``--bed`` spheres in a box with the same contact model and nothing else (no computes,
no settle checks, no dumps), whose particle-steps per second of loop time is the
ceiling a deck's throughput is compared with (3.5-4 M/s per core measured here before).
A deck's throughput is its log's particle-steps over its engine wall (start-up
included) and over its loop time alone.

With ``--parallel`` the lifting-cylinder smoke deck also runs as a 4-seed sweep with 1
and with 2 workers, interleaved: the throughput a second core buys.

    .venv/bin/python bench/sweep_overhead.py                    # 5 smoke decks, 3 rounds: ~8 min
    .venv/bin/python bench/sweep_overhead.py --decks draw_down_calibration --repeats 3
    .venv/bin/python bench/sweep_overhead.py --chart-only       # redraw from the JSON

Writes bench/out/sweep_overhead.{json,png}. Run it on an idle machine: pairs cancel slow
drifts in load, not a neighbour's burst.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
DECKS = (
    "lifting_cylinder_smoke",
    "rotating_drum_smoke",
    "draw_down_smoke",
    "shear_box_smoke",
    "bulk_density_smoke",
)
OVERHEAD_GOAL = 1.03
BED_STEPS = 4000

#: A settled bed and a timed run of it: the engine doing nothing but contacts.
BED_DECK = """\
atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
region domain block -{half} {half} -{half} {half} -0.005 {top} units box
create_box 2 domain
neighbor {skin} bin
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype 5.0e6 5.0e6
fix m2 all property/global poissonsRatio peratomtype 0.3 0.3
fix m3 all property/global coefficientRestitution peratomtypepair 2 0.5 0.5 0.5 0.5
fix m4 all property/global coefficientFriction peratomtypepair 2 0.5 0.5 0.5 0.5
fix m5 all property/global coefficientRollingFriction peratomtypepair 2 0.3 0.3 0.3 0.3
pair_style gran model hertz tangential history rolling_friction epsd2
pair_coeff * *
timestep {dt}
fix gravity all gravity 9.81 vector 0.0 0.0 -1.0
fix floor all {wall_style} zplane 0.0
fix wx0 all {wall_style} xplane -{wall}
fix wx1 all {wall_style} xplane {wall}
fix wy0 all {wall_style} yplane -{wall}
fix wy1 all {wall_style} yplane {wall}
fix pt1 all particletemplate/sphere 15485863 atom_type 1 density constant 2500 &
    radius constant {radius}
fix pdd all particledistribution/discrete 32452843 1 pt1 1.0
region fill block -{inner} {inner} -{inner} {inner} {radius} {fill_top} units box
fix fill all insert/pack seed 49979687 distributiontemplate pdd insert_every once &
    overlapcheck yes all_in yes particles_in_region {bed} region fill
fix integrate all nve/sphere
thermo 1000
run {settle}
run {steps}
"""


def bed_deck(bed: int, radius: float = 0.0025) -> str:
    """The raw-engine deck: ``bed`` spheres poured loosely into a square box and settled
    for 0.5 s, then run ``BED_STEPS`` more steps (the timed run, its last log line)."""
    width = 2.0 * radius * round((bed / 6.0) ** (1 / 3) * 1.6)
    height = bed * (2 * radius) ** 3 / 0.3 / width**2
    dt = 6.1e-5  # 0.2 of the Rayleigh time of r = 2.5 mm, E = 5e6 Pa
    return BED_DECK.format(
        wall_style="wall/gran model hertz tangential history rolling_friction epsd2 "
        "primitive type 2",
        half=width / 2 + 0.005,
        wall=width / 2,
        inner=width / 2 - radius,
        top=height + 0.05,
        fill_top=height,
        skin=radius,
        dt=dt,
        radius=radius,
        bed=bed,
        settle=round(0.5 / dt),
        steps=BED_STEPS,
    )


def engine_argv_env(deck: Path):
    from orchestrator.inputs.engine import EngineConfig
    from orchestrator.run.engine import command, environment

    config = EngineConfig()
    return command(deck, config), environment(config, os.environ)


def loop_times(log: Path) -> list[tuple[float, int, int]]:
    """(loop time s, steps, atoms) of every ``run`` in a LIGGGHTS log: the raw bed's
    timed run is its last."""
    import re

    pattern = re.compile(
        r"^Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps with (\d+)", re.M
    )
    found = pattern.findall(log.read_text(errors="replace")) if log.exists() else []
    return [(float(t), int(s), int(a)) for t, s, a in found]


def raw_bed(scratch: Path, bed: int) -> dict:
    where = Path(tempfile.mkdtemp(prefix="bed-", dir=scratch))
    deck = where / "deck.in"
    deck.write_text(bed_deck(bed))
    argv, env = engine_argv_env(deck)
    subprocess.run(argv, cwd=where, env=env, capture_output=True, check=True)
    loop, steps, atoms = loop_times(where / "log.liggghts")[-1]
    if atoms < bed:
        raise RuntimeError(f"raw bed holds {atoms} of {bed} spheres: the box is too small")
    return {"atoms": atoms, "steps": steps, "loop_s": loop, "mps": steps * atoms / loop / 1e6}


def workflow_data(deck: str, out: Path) -> dict:
    data = yaml.safe_load((REPO / "workflows" / f"{deck}.yaml").read_text())
    data.pop("design", None)
    data.pop("calibration", None)
    data.pop("stages", None)
    data["experiments"] = data["experiments"][:1]
    data["output"] = str(out)
    return data


def by_hand(deck: str, scratch: Path) -> dict:
    from orchestrator.run.rundir import RunDir
    from orchestrator.sweep.plan import plan
    from orchestrator.workflow.load import load_workflow

    where = Path(tempfile.mkdtemp(prefix="hand-", dir=scratch))
    spec = plan(load_workflow(workflow_data(deck, where)), points=[{}])[0]
    run = RunDir.create(where, spec)
    argv, env = engine_argv_env(run.path / "deck.in")
    with open(run.path / "screen.txt", "wb") as screen:
        start = time.perf_counter()
        subprocess.run(argv, cwd=run.path, env=env, stdout=screen, stderr=screen, check=True)
        wall = time.perf_counter() - start
    return {"wall_s": wall, **engine_work(run.path / "log.liggghts", wall)}


def by_sweep(deck: str, scratch: Path, workers: int = 1, seeds: int = 1) -> dict:
    from orchestrator.sweep.launcher import run_sweep

    where = Path(tempfile.mkdtemp(prefix="sweep-", dir=scratch))
    data = workflow_data(deck, where)
    start = time.perf_counter()
    report = run_sweep(data, out=where, workers=workers, points=[{}], repeats=seeds)
    wall = time.perf_counter() - start
    bad = [r for r in report.rows if r["status"] != "complete"]
    if bad:
        raise RuntimeError(f"{deck}: sweep run {bad[0]['status']}: {bad[0].get('failure_reason')}")
    logs = sorted(where.glob("**/log.liggghts"))
    if len(logs) != 1:
        return {"wall_s": wall, "runs": len(report.rows)}
    engine_s = json.loads((logs[0].parent / "result.json").read_text())["wall_time_s"]
    worker_s = report.rows[0]["wall_time_s"]
    return {
        "wall_s": wall,
        "runs": 1,
        "engine_s": engine_s,
        "after_engine_s": worker_s - engine_s,  # measures, checks, ParaView files
        "launcher_s": wall - worker_s,  # plan, render, ledger
        **engine_work(logs[0], wall),
    }


def engine_work(log: Path, wall: float) -> dict:
    """Particle-steps and loop time of a run's log, read as the runner reads them."""
    from orchestrator.io.enginelog import parse_log, particle_steps

    text = log.read_text(errors="replace")
    steps = particle_steps(text)
    loop = parse_log(text).loop_time_s
    return {
        "particle_steps": steps,
        "loop_s": loop,
        "mps_wall": steps / wall / 1e6,
        "mps_loop": steps / loop / 1e6 if loop else float("nan"),
    }


def measure(args) -> dict:
    rounds: list[dict] = []
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="demcal-overhead-") as tmp:
        scratch = Path(tmp)
        by_sweep(args.decks[0], scratch)  # untimed: the first sweep of a process imports
        for k in range(args.repeats):
            row: dict = {"round": k, "bed": raw_bed(scratch, args.bed), "decks": {}}
            for deck in args.decks:
                first_by_hand = (k + args.decks.index(deck)) % 2 == 0
                pair = {}
                for mode in ("hand", "sweep") if first_by_hand else ("sweep", "hand"):
                    timed = by_hand if mode == "hand" else by_sweep
                    pair[mode] = timed(deck, scratch)
                pair["ratio"] = pair["sweep"]["wall_s"] / pair["hand"]["wall_s"]
                row["decks"][deck] = pair
                print(
                    f"round {k + 1}: {deck}: hand {pair['hand']['wall_s']:.2f} s, sweep "
                    f"{pair['sweep']['wall_s']:.2f} s, ratio {pair['ratio']:.3f}",
                    file=sys.stderr,
                    flush=True,
                )
            if args.parallel:
                order = (1, 2) if k % 2 == 0 else (2, 1)
                row["parallel"] = {
                    str(w): by_sweep("lifting_cylinder_smoke", scratch, w, seeds=4)["wall_s"]
                    for w in order
                }
            rounds.append(row)
    return {
        "rounds": rounds,
        "decks": args.decks,
        "bed": args.bed,
        "load_before": load_before,
        "load_after": os.getloadavg(),
        "cores": os.cpu_count(),
    }


def mean_sd(values: list[float]) -> tuple[float, float]:
    return statistics.fmean(values), statistics.stdev(values) if len(values) > 1 else 0.0


def outside_loop_ratio(pair: dict) -> float:
    """1 + (the sweep's time outside the engine's loop less the hand run's) / hand wall:
    the loop slows and speeds with the machine's load, the rest much less."""
    sweep, hand = pair["sweep"], pair["hand"]
    extra = (sweep["wall_s"] - sweep["loop_s"]) - (hand["wall_s"] - hand["loop_s"])
    return 1.0 + extra / hand["wall_s"]


def summarise(data: dict) -> list[dict]:
    rows = []
    bed = [r["bed"]["mps"] for r in data["rounds"]]
    for deck in data["decks"]:
        pairs = [r["decks"][deck] for r in data["rounds"]]
        ratio = mean_sd([p["ratio"] for p in pairs])
        outside = mean_sd([outside_loop_ratio(p) for p in pairs])
        hand = mean_sd([p["hand"]["wall_s"] for p in pairs])
        rows.append(
            {
                "deck": deck,
                "particle_steps": pairs[0]["hand"]["particle_steps"],
                "hand_s": hand,
                "sweep_s": mean_sd([p["sweep"]["wall_s"] for p in pairs]),
                "ratio": ratio,
                "outside_loop": outside,
                "after_engine_s": statistics.fmean(p["sweep"]["after_engine_s"] for p in pairs),
                "launcher_s": statistics.fmean(p["sweep"]["launcher_s"] for p in pairs),
                "mps_wall": mean_sd([p["hand"]["mps_wall"] for p in pairs]),
                "mps_loop": mean_sd([p["hand"]["mps_loop"] for p in pairs]),
                "of_bed": statistics.fmean(
                    p["hand"]["mps_loop"] / b for p, b in zip(pairs, bed, strict=True)
                ),
            }
        )
    return rows


def table(data: dict, rows: list[dict]) -> str:
    bed = mean_sd([r["bed"]["mps"] for r in data["rounds"]])
    n = len(data["rounds"])
    lines = [
        f"raw engine, settled bed of {data['bed']} spheres: {bed[0]:.2f} +- {bed[1]:.2f} "
        f"M particle-steps/s of loop time ({n} rounds, 1 core)",
        "",
        "| deck | M particle-steps | by hand (s) | sweep (s) | sweep / hand | "
        "same, loop excluded | after engine (s) | launcher (s) | M p-steps/s (wall) | "
        "M p-steps/s (loop) | loop rate / raw bed |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['deck']} | {r['particle_steps'] / 1e6:.1f} | {r['hand_s'][0]:.2f} +- "
            f"{r['hand_s'][1]:.2f} | {r['sweep_s'][0]:.2f} +- {r['sweep_s'][1]:.2f} | "
            f"{r['ratio'][0]:.3f} +- {r['ratio'][1]:.3f} | {r['outside_loop'][0]:.3f} +- "
            f"{r['outside_loop'][1]:.3f} | {r['after_engine_s']:.2f} | "
            f"{r['launcher_s']:.2f} | {r['mps_wall'][0]:.2f} | "
            f"{r['mps_loop'][0]:.2f} | {r['of_bed']:.2f} |"
        )
    worst = max(rows, key=lambda r: r["outside_loop"][0])
    lines.append("")
    lines.append(
        f"overhead goal sweep / hand <= {OVERHEAD_GOAL} (loop excluded): "
        f"{'met' if worst['outside_loop'][0] <= OVERHEAD_GOAL else 'NOT met'} (worst "
        f"{worst['deck']} {worst['outside_loop'][0]:.3f}; mean +- sd over {n} interleaved pairs)"
    )
    par = [r["parallel"] for r in data["rounds"] if "parallel" in r]
    if par:
        gain = mean_sd([p["1"] / p["2"] for p in par])
        lines.append(
            f"2 workers against 1 (4-seed lifting-cylinder sweep, {len(par)} pairs): "
            f"throughput x{gain[0]:.2f} +- {gain[1]:.2f}"
        )
    lines.append(
        f"load average before {data['load_before'][0]:.2f}, after {data['load_after'][0]:.2f} "
        f"({data['cores']} cores)"
    )
    return "\n".join(lines)


def chart(data: dict, rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2))
    names = [r["deck"].replace("_smoke", "").replace("_calibration", " (cal.)") for r in rows]
    for k, deck in enumerate(data["decks"]):
        pairs = [r["decks"][deck] for r in data["rounds"]]
        raw = [p["ratio"] for p in pairs]
        outside = [outside_loop_ratio(p) for p in pairs]
        left.scatter(
            [k - 0.12] * len(raw),
            raw,
            color="tab:gray",
            alpha=0.5,
            s=16,
            label="wall ratio" if k == 0 else None,
        )
        left.scatter(
            [k + 0.12] * len(outside),
            outside,
            color="tab:blue",
            s=20,
            label="loop excluded" if k == 0 else None,
        )
    left.errorbar(
        [k + 0.12 for k in range(len(rows))],
        [r["outside_loop"][0] for r in rows],
        yerr=[r["outside_loop"][1] for r in rows],
        fmt="_",
        color="k",
        capsize=6,
        markersize=16,
    )
    left.axhline(OVERHEAD_GOAL, color="red", ls="--", label=f"goal {OVERHEAD_GOAL}")
    left.axhline(1.0, color="gray", lw=0.8)
    left.set_xticks(range(len(rows)), names, rotation=20)
    left.set_ylabel("wall: sweep / by hand")
    left.set_title(f"sweep overhead ({len(data['rounds'])} interleaved pairs per deck)")
    left.legend()
    bed = statistics.fmean(r["bed"]["mps"] for r in data["rounds"])
    x = range(len(rows))
    right.bar([i - 0.2 for i in x], [r["mps_loop"][0] for r in rows], 0.4, label="loop time")
    right.bar([i + 0.2 for i in x], [r["mps_wall"][0] for r in rows], 0.4, label="engine wall")
    right.axhline(bed, color="k", ls="--", label=f"raw settled bed {bed:.2f}")
    right.set_xticks(list(x), names, rotation=20)
    right.set_ylabel("M particle-steps / s (1 core)")
    right.set_title("engine throughput per deck")
    right.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--decks", nargs="+", default=list(DECKS), help="workflows/<name>.yaml")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--bed", type=int, default=1000, help="spheres in the raw-engine bed")
    parser.add_argument("--parallel", action="store_true", help="also 2 workers against 1")
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "out")
    parser.add_argument("--chart-only", action="store_true", help="redraw from the last JSON")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    saved = args.out / "sweep_overhead.json"
    data = json.loads(saved.read_text()) if args.chart_only else measure(args)
    if not args.chart_only:
        saved.write_text(json.dumps(data, indent=1))
    rows = summarise(data)
    print(table(data, rows))
    chart(data, rows, args.out / "sweep_overhead.png")
    print(f"wrote {saved} and {args.out / 'sweep_overhead.png'}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
