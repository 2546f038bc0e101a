"""Settling by criterion against settling for a fixed time (issue 8), lifting cylinder.

The settle macro stops a phase once the RMS translational velocity is below
``fidelity.settle_velocity`` (checked every ``settle_check_interval_s``), capped by
``settle_max_time_s``. A fixed-time settle is forced with a threshold no run reaches
(1e-9 m/s) and the cap set to the fixed time, so both phases (the filled bed before the
lift and the heap after it) run exactly that long. Four rungs, the fixed 1 s one as the
reference; every rung with the same seeds:

    criterion_0.005   settle_velocity 0.005 m/s (the default)
    criterion_0.002   settle_velocity 0.002 m/s
    fixed_0.5s        settle for 0.5 s
    fixed_1s          settle for 1 s (reference)

Writes bench/out/settle/ (table, charts) and bench/out/settle.json (with the simulated
settle time of every phase of every run, from the DEMCAL_SETTLED markers).

    python bench/settle.py [--seeds 5]
"""

from __future__ import annotations

import argparse
import re

from ladder_bench import markdown, run, run_dirs, rung, smoke_data, write_json

NEVER = 1e-9
PHASE = re.compile(r"phase=(\w+) time=(\S+)")


def ladder() -> dict:
    fid = "experiment__fidelity__"
    return {
        "rungs": [
            rung("criterion_0.005", "settle", **{f"{fid}settle_velocity": 0.005}),
            rung("criterion_0.002", "settle", **{f"{fid}settle_velocity": 0.002}),
            rung(
                "fixed_0.5s",
                "settle",
                **{f"{fid}settle_velocity": NEVER, f"{fid}settle_max_time_s": 0.5},
            ),
            rung(
                "fixed_1s",
                "settle",
                reference=True,
                **{f"{fid}settle_velocity": NEVER, f"{fid}settle_max_time_s": 1.0},
            ),
        ]
    }


def phase_times(run_dir) -> dict[str, float]:
    """Simulated time at which each settle phase ended (settled or capped)."""
    from orchestrator.io.enginelog import parse_log
    from orchestrator.layout import LOG_NAME

    summary = parse_log((run_dir / LOG_NAME).read_text())
    ended = {}
    for marker in ("DEMCAL_SETTLED", "DEMCAL_NOT_SETTLED"):
        for text in summary.marker_text(marker):
            if m := PHASE.search(text):
                ended[m.group(1)] = float(m.group(2))
    return {**ended, "total": summary.sim_time}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    args = parser.parse_args()
    report = run(smoke_data(), "settle", args.seeds, **ladder())
    table = report.table.set_index("rung")
    rows = []
    for name in table.index:
        times = [phase_times(d) for d in run_dirs(report, name)]
        r = table.loc[name]
        rows.append(
            {
                "rung": name,
                "wall_s": r["wall_time_s_mean"],
                "particle_steps": r["particle_steps_mean"],
                "sim_time_s": sum(t["total"] for t in times) / len(times),
                "fill_settled_at_s": sum(t.get("fill", 0) for t in times) / len(times),
                "aor_deg": r["aor_deg_mean"],
                "aor_std": r["aor_deg_std"],
                "aor_dev": r["aor_deg_deviation"],
                "aor_dev_se": r["aor_deg_deviation_se"],
                "heap_height_mm": 1e3 * r["heap_height_m_mean"],
                "heap_height_dev_mm": 1e3 * r["heap_height_m_deviation"],
                "phases": times,
            }
        )
    write_json("settle", {"seeds": args.seeds, "rows": rows, "summary": report.to_json()})
    columns = [c for c in rows[0] if c != "phases"]
    print(markdown(rows, columns))
    print(report.describe())


if __name__ == "__main__":
    main()
