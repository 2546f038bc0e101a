"""The engine forward model of the calibration benchmarks (demcal's Python).

One evaluation is one parameter set run through demcal's sweep on the two decks of
bench/engine_problem.yaml (a 500-sphere rotating drum and an ~1800-sphere periodic
draw-down slab), merged into the three calibration measures. Every calibrator of the
benchmark, the peers' included (their environment calls this script), goes through
here, so all of them see the same engine and ledger. A point may carry an engine
``seed`` (default 1): the benchmark's callers draw one per evaluation, so that a point
asked twice is a fresh draw of the engine's scatter, as on a user's machine, and a
rerun of the benchmark finds its runs cached. Calls take a blocking lock, so concurrent
callers (ACCES starts a process per evaluation) queue instead of oversubscribing.

    .venv/bin/python bench/engine_forward.py targets            # the hidden target, once
    echo '[{"sliding_friction": 0.5, "rolling_friction": 0.2, "seed": 7}]' \\
        | .venv/bin/python bench/engine_forward.py evaluate     # -> JSON list, null = failed

``targets`` runs the decks at problems.TRUTH with engine seeds that no evaluation uses
(TARGET_SEED on) and writes their mean and spread to bench/out/engine/targets.json.
"""

from __future__ import annotations

import argparse
import contextlib
import fcntl
import json
import math
import statistics
import sys
from collections.abc import Iterator
from pathlib import Path

import problems

from orchestrator.calibrate.base import FLOW_MEASURE
from orchestrator.calibrate.loop import tell_rows
from orchestrator.sweep.launcher import run_sweep
from orchestrator.workflow.load import load_workflow
from orchestrator.workflow.schema import Workflow

WORKFLOW = problems.REPO / "bench" / "engine_problem.yaml"
#: Engine seeds of the target runs (TARGET_SEED, +1, ...); no evaluation draws them.
TARGET_SEED = problems.TARGET_SEED
WORKERS = 2


def workflow(seed: int | None = None) -> Workflow:
    overrides = [f"executor.workers={WORKERS}"]
    base = load_workflow(WORKFLOW)
    space = {p: (r.low, r.high) for p, r in base.parameters.items()}
    if space != problems.ENGINE_SPACE:
        raise SystemExit(f"{WORKFLOW} parameters {space} != problems.ENGINE_SPACE")
    if seed is not None:
        overrides += [f"experiments.{k}.seed={seed}" for k in range(len(base.experiments))]
    return load_workflow(WORKFLOW, overrides)


class Recorder:
    """Stands in for a calibrator: collects what ``tell_rows`` tells, per point."""

    def __init__(self) -> None:
        self.told: list[tuple[dict, dict | None]] = []

    def tell(self, params, measures=None, *, failed=None) -> None:
        self.told.append((dict(params), None if failed else dict(measures)))


def usable(measures: dict | None) -> dict | None:
    """The targeted measures, or None for a failed run or a draw-down that arched."""
    if measures is None or measures.get(FLOW_MEASURE) is False:
        return None
    values = {m: float(measures[m]) for m in problems.PROBLEMS["engine"].errors}
    return None if any(math.isnan(v) for v in values.values()) else values


@contextlib.contextmanager
def queued(out: Path) -> Iterator[None]:
    out.mkdir(parents=True, exist_ok=True)
    with open(out / ".forward.lock", "a+") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def run(wf: Workflow, points: list[dict], repeats: int = 1) -> list[tuple[dict, dict | None]]:
    """(params, measures or None) of every point and repeat, in the order told."""
    with queued(problems.ENGINE_DIR):
        report = run_sweep(wf, out=problems.ENGINE_DIR, points=points, repeats=repeats)
    recorder = Recorder()
    tell_rows(recorder, wf, points, {r["id"]: r for r in report.rows}, repeats)
    return recorder.told


def evaluate(points: list[dict]) -> list[dict | None]:
    """The measures of every point, each at its own engine seed (default 1)."""
    seeds = [int(p.get("seed", 1)) for p in points]
    params = [{n: float(p[n]) for n in problems.NAMES} for p in points]
    told: dict[tuple, dict | None] = {}
    for seed in dict.fromkeys(seeds):
        group = [q for q, s in zip(params, seeds, strict=True) if s == seed]
        for p, m in run(workflow(seed), group):
            told[(seed, *sorted(p.items()))] = m
    return [usable(told.get((s, *sorted(p.items())))) for p, s in zip(params, seeds, strict=True)]


def targets(seeds: int) -> dict:
    told = run(workflow(TARGET_SEED), [dict(problems.TRUTH)], repeats=seeds)
    values = [usable(m) for _, m in told]
    if len(values) < seeds or any(v is None for v in values):
        raise SystemExit(f"a target run at {problems.TRUTH} failed or arched: {values}")
    names = problems.PROBLEMS["engine"].errors
    data = {
        "truth": problems.TRUTH,
        "seeds": [TARGET_SEED + k for k in range(seeds)],
        "mean": {m: statistics.fmean(v[m] for v in values) for m in names},
        "spread": {m: statistics.stdev(v[m] for v in values) for m in names},
        "runs": values,
    }
    (problems.ENGINE_DIR / problems.TARGETS_FILE).write_text(json.dumps(data, indent=1))
    return data


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("command", choices=("evaluate", "targets"))
    parser.add_argument("--seeds", type=int, default=3, help="target runs (targets only)")
    args = parser.parse_args(argv)
    out = targets(args.seeds) if args.command == "targets" else evaluate(json.load(sys.stdin))
    json.dump(out, sys.stdout)
    print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
