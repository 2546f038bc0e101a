"""The staged gravel calibration, end to end, against a truth its own decks made (issue 18).

``targets`` runs every experiment of workflows/staged_gravel.yaml at TRUTH with engine
seeds no calibration run uses (TARGET_SEED on) and writes each targeted measure's mean
and seed spread to OUT/targets.json: those means are the targets the workflow commits.
``check`` reads a finished ``demcal calibrate workflows/staged_gravel.yaml`` output and
tables, per stage, the answer, the region, whether the truth is inside it, the verdict
and the wall time (OUT/staged_gravel.{md,json}).

    .venv/bin/python bench/staged_gravel.py targets --seeds 5
    .venv/bin/demcal calibrate workflows/staged_gravel.yaml --out runs/staged-gravel
    .venv/bin/python bench/staged_gravel.py check runs/staged-gravel
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

from tables import aligned

from orchestrator.api import analyse
from orchestrator.sweep.launcher import run_sweep
from orchestrator.workflow.load import load_workflow

REPO = Path(__file__).resolve().parents[1]
WORKFLOW = REPO / "workflows" / "staged_gravel.yaml"
OUT = REPO / "bench" / "out" / "staged_gravel"
#: The material the targets were made with (workflows/staged_gravel.yaml documents it).
TRUTH = {
    "density": 2500.0,
    "wall_restitution": 0.5,
    "wall_sliding_friction": 0.45,
    "sliding_friction": 0.55,
    "rolling_friction": 0.25,
}
#: Engine seeds of the target runs (TARGET_SEED, +1, ...); calibration runs use 1, 2, ...
TARGET_SEED = 101


def targets(seeds: int, out: Path, workers: int) -> dict:
    """Each targeted measure's mean and seed std at TRUTH, over ``seeds`` engine seeds."""
    base = load_workflow(WORKFLOW)
    overrides = [f"experiments.{k}.seed={TARGET_SEED}" for k in range(len(base.experiments))]
    workflow = load_workflow(WORKFLOW, overrides).with_values(TRUTH)
    report = run_sweep(workflow, out=out / "runs", points=[{}], repeats=seeds, workers=workers)
    data: dict = {"truth": TRUTH, "seeds": [TARGET_SEED + k for k in range(seeds)], "targets": {}}
    for config in workflow.experiments:
        rows = [r for r in report.rows if r["label"] == config.label]
        failed = [r for r in rows if r["status"] != "complete"]
        if failed:
            raise SystemExit(f"{config.label}: target runs failed: {failed}")
        for measure in config.targets:
            values = [float(r["measures"][measure]) for r in rows]
            data["targets"][f"{config.label}.{measure}"] = {
                "mean": statistics.fmean(values),
                "std": statistics.stdev(values) if len(values) > 1 else 0.0,
                "values": values,
                "wall_s": [r["wall_time_s"] for r in rows],
            }
    out.mkdir(parents=True, exist_ok=True)
    (out / "targets.json").write_text(json.dumps(data, indent=1))
    return data


def _region(stage: dict, assign: dict[str, str]) -> tuple[dict, bool | None]:
    """A stage's region per parameter and whether TRUTH is inside it (None: nothing was
    calibrated). GSMC's region: its extents, and its own in-band test at the truth (the
    region is no box). A density or direct stage: the values its target's band allows
    (bulk density is proportional to particle density at a fixed packing; a direct
    measurement is the parameter). ``assign``: the stage's parameter -> measure."""
    details = stage["details"]
    truth = {p: TRUTH[p] for p in stage["values"]}
    if stage["method"] in ("gsmc", "factorial"):
        region = analyse(Path(stage["out_dir"])).result.region
        return dict(region.extents), region.contains(truth)
    if stage["method"] == "density":
        solution = details["solution"]
        share = solution["error"] / solution["target"]
        rho = solution["density"]
        bounds = {"density": (rho * (1 - share), rho * (1 + share))}
    elif stage["method"] == "direct":
        bands = {}
        for check in details["checks"].values():
            bands.update(check.get("targets", {}))
        errors = {p: bands[measure]["error"] for p, measure in assign.items()}
        bounds = {p: (v - errors[p], v + errors[p]) for p, v in stage["values"].items()}
    else:
        return {}, None
    return bounds, all(lo <= truth[p] <= hi for p, (lo, hi) in bounds.items())


def check(out_dir: Path) -> dict:
    summary = json.loads((out_dir / "stages.json").read_text())
    assigns = {s.name: s.assign for s in load_workflow(WORKFLOW).stages}
    rows = []
    for stage in summary["stages"]:
        region, inside = _region(stage, assigns[stage["name"]])
        rows.append(
            {
                "stage": stage["name"],
                "method": stage["method"],
                "verdict": stage["verdict"],
                "answer": stage["values"],
                "truth": {p: TRUTH[p] for p in stage["values"]},
                "region": region,
                "truth_inside": inside,
                "wall_s": stage.get("wall_s"),
                "checks": {
                    label: {m: c["within"] for m, c in check.get("targets", {}).items()}
                    for label, check in stage["details"].get("checks", {}).items()
                },
            }
        )
    data = {"out": str(out_dir), "stopped_at": summary["stopped_at"], "stages": rows}
    (out_dir / "staged_gravel.json").write_text(json.dumps(data, indent=1, default=float))
    table = aligned(
        ["stage", "method", "verdict", "answer (truth)", "region", "truth in", "wall s"],
        [
            [
                r["stage"],
                r["method"],
                r["verdict"],
                ", ".join(f"{p} {v:.4g} ({r['truth'][p]:g})" for p, v in r["answer"].items())
                or "-",
                "; ".join(f"{p} {lo:.4g}-{hi:.4g}" for p, (lo, hi) in r["region"].items()) or "-",
                "-" if r["truth_inside"] is None else ("yes" if r["truth_inside"] else "NO"),
                f"{r['wall_s']:.0f}" if r.get("wall_s") is not None else "-",
            ]
            for r in rows
        ],
    )
    (out_dir / "staged_gravel.md").write_text(table + "\n")
    print(table)
    return data


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    make = sub.add_parser("targets", help="run the decks at TRUTH, write targets.json")
    make.add_argument("--seeds", type=int, default=5)
    make.add_argument("--workers", type=int, default=2)
    make.add_argument("--out", type=Path, default=OUT)
    judge = sub.add_parser("check", help="table a finished staged calibration against TRUTH")
    judge.add_argument("out_dir", type=Path)
    args = parser.parse_args(argv)
    if args.command == "targets":
        data = targets(args.seeds, args.out, args.workers)
        for key, t in data["targets"].items():
            print(f"{key}: {t['mean']:.5g} +- {t['std']:.3g} (seeds {data['seeds']})")
    else:
        check(args.out_dir)
    return 0


if __name__ == "__main__":
    sys.exit(main())
