"""Every registered experiment's default smoke fidelity on one runtime axis (issue 8).

Runs each workflows/<kind>_smoke.yaml that exists once (seed as given) through the sweep,
into a shared ledger, so runs already there (from bench/seed_spread.py, or an earlier
call) are read, not run. Draws bench/out/smoke_runtimes.png (log time axis) and writes
bench/out/smoke_runtimes.json with wall time, particles and particle-steps per run.

    python bench/smoke_runtimes.py [--out /tmp/demcal-bench/smoke]
"""

from __future__ import annotations

import argparse

from ladder_bench import BENCH_OUT, REPO, SCRATCH, markdown, write_json


def atoms(log_path) -> int | None:
    """The largest atom count of any run in an engine log."""
    import re

    found = re.findall(r"for \d+ steps with (\d+) atoms", log_path.read_text(errors="replace"))
    return max(map(int, found)) if found else None


def main() -> None:
    from pathlib import Path

    from orchestrator.experiments import REGISTRY
    from orchestrator.fidelity.plots import plot_runtime_overview
    from orchestrator.io.enginelog import read_particle_steps
    from orchestrator.layout import LOG_NAME
    from orchestrator.sweep.launcher import run_sweep

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(SCRATCH / "smoke"), help="the sweep ledger")
    args = parser.parse_args()
    out = Path(args.out)
    entries = []
    for kind in REGISTRY:
        workflow = REPO / "workflows" / f"{kind}_smoke.yaml"
        if not workflow.exists():
            entries.append({"label": kind, "status": "no smoke workflow"})
            continue
        report = run_sweep(workflow, out=out, points=[{}], repeats=1, workers=1)
        for row in report.rows:
            log = out / row["run_dir"] / LOG_NAME
            entry = {
                "label": row["label"] if row["label"] == kind else f"{kind}: {row['label']}",
                "status": row["status"],
                "wall_time_s": row["wall_time_s"],
                "loop_time_s": row["loop_time_s"],
                "particles": atoms(log) if log.exists() else None,
                "particle_steps": read_particle_steps(log) if log.exists() else None,
            }
            if row["status"] != "complete":
                entry["note"] = row["failure_kind"]
            entries.append(entry)
    plot_runtime_overview(entries, BENCH_OUT / "smoke_runtimes.png")
    write_json("smoke_runtimes", entries)
    print(markdown(entries, ["label", "status", "wall_time_s", "particles", "particle_steps"]))


if __name__ == "__main__":
    main()
