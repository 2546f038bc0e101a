"""Time-step stability (issue 8): the lifting cylinder at 0.1, 0.2, 0.35, 0.5, 1 and 2 x the
Rayleigh time, twice:

- ``shipped``: as demcal ships (``fidelity.max_timestep_fraction`` 0.35): what is refused
  before a deck is written, and what the rest measure;
- ``unguarded``: with the guard raised to 2.5 x (the deck's ``fix check/timestep/gran``
  uses the same bound), to see what LIGGGHTS itself does at each step and how the runner
  classifies it (engine_error / lost_atoms / unstable);
- ``nocheck``: the unguarded decks with the ``fix check/timestep/gran`` line removed, run
  by the engine module directly, to see what the runner's own classification (speed
  bound, lost atoms, non-finite thermo) catches without the engine's check.

The most faithful rung is 0.1 x. Writes bench/out/timestep_<mode>/ and
bench/out/timestep.json (with each failed run's kind and reason).

    python bench/timestep.py [--seeds 2] [--particles 300]
"""

from __future__ import annotations

import argparse

from ladder_bench import SCRATCH, markdown, run, rung, smoke_data, write_json

FRACTIONS = (0.1, 0.2, 0.35, 0.5, 1.0, 2.0)
GUARD = {"shipped": 0.35, "unguarded": 2.5}


def ladder(guard: float) -> dict:
    fid = "experiment__fidelity__"
    return {
        "rungs": [
            rung(
                f"dt={f:g}",
                "timestep_fraction",
                reference=f == FRACTIONS[0],
                **{f"{fid}timestep_fraction": f, f"{fid}max_timestep_fraction": guard},
            )
            for f in FRACTIONS
        ]
    }


def failures(report) -> dict[str, list[dict]]:
    """Each rung's failed runs: kind and reason, from the ledger."""
    from orchestrator.sweep.ledger import Ledger

    with Ledger.of(report.out_dir, create=False) as ledger:
        rows = {row["run_dir"]: row for row in ledger.rows()}
    found = {}
    for name, dirs in report.runs.items():
        found[name] = [
            {"kind": rows[d]["failure_kind"], "reason": (rows[d]["failure_reason"] or "")[:300]}
            for d in dirs
            if rows[d]["status"] == "failed"
        ]
    return found


def without_check(data: dict, fraction: float, seed: int, scratch) -> dict:
    """Render the unguarded deck, drop the engine's time-step check, run and classify."""
    from orchestrator.errors import SimulationError
    from orchestrator.run.deck import render
    from orchestrator.run.engine import run_engine
    from orchestrator.run.runspec import build_specs
    from orchestrator.workflow.load import load_workflow

    fid = "experiments.0.fidelity"
    wf = load_workflow(
        data,
        [f"{fid}.timestep_fraction={fraction}", f"{fid}.max_timestep_fraction=2.5"],
    )
    (spec,) = build_specs(wf, seed=seed)
    rendered = render(spec, scratch / f"dt{fraction}_seed{seed}")
    text = rendered.deck.read_text()
    rendered.deck.write_text(
        "\n".join(line for line in text.splitlines() if "check/timestep/gran" not in line)
    )
    try:
        result = run_engine(rendered.deck, spec.engine)
    except SimulationError as exc:
        return {"rung": f"dt={fraction:g}", "seed": seed, "kind": exc.kind, "reason": exc.reason}
    return {
        "rung": f"dt={fraction:g}",
        "seed": seed,
        "kind": "complete",
        "reason": f"wall {result.wall_time_s:.1f} s, atoms {result.summary.atoms}",
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--particles", type=int, default=300)
    args = parser.parse_args()
    data = smoke_data()
    data["experiments"][0]["geometry"]["particles"] = args.particles
    results = {}
    for mode, guard in GUARD.items():
        report = run(data, f"timestep_{mode}", args.seeds, **ladder(guard))
        failed = failures(report)
        rows = []
        for r in report.table.to_dict("records"):
            kinds = sorted({f["kind"] for f in failed[r["rung"]]})
            rows.append(
                {
                    "rung": r["rung"],
                    "complete": f"{r['complete']}/{r['seeds']}",
                    "failed as": ", ".join(kinds),
                    "wall_s": r["wall_time_s_mean"],
                    "aor_deg": r["aor_deg_mean"],
                    "aor_dev": r["aor_deg_deviation"],
                    "max_overlap": r.get("max_overlap_ratio_mean"),
                }
            )
        results[mode] = {"rows": rows, "failures": failed}
        print(f"\n{mode} (guard {guard:g} x Rayleigh):")
        print(markdown(rows, list(rows[0])))
        for name, fails in failed.items():
            for f in fails[:1]:
                print(f"  {name}: {f['kind']}: {f['reason'][:160]}")
    scratch = SCRATCH / "timestep_nocheck"
    nocheck = [
        without_check(data, f, seed, scratch)
        for f in FRACTIONS[2:]
        for seed in range(1, args.seeds + 1)
    ]
    print("\nnocheck (guard 2.5, no fix check/timestep/gran):")
    print(markdown(nocheck, list(nocheck[0])))
    results["nocheck"] = nocheck
    write_json("timestep", {"seeds": args.seeds, "particles": args.particles, **results})


if __name__ == "__main__":
    main()
