"""Beverloo benchmark: the discharge test at several orifice sizes, fitted to the Beverloo law.

Runs the discharge experiment (orchestrator/experiments/discharge.py) once per orifice
diameter in one bin, fits ``W = C rho_b sqrt(g) (D0 - k d)^(5/2)`` (C and k), and the
exponent when it is left free (expected near 2.5), prints a table and writes
bench/out/beverloo.png, .json and .csv.

    .venv/bin/python bench/beverloo.py                       # 5, 6, 7, 8 d in an 18 d bin
    .venv/bin/python bench/beverloo.py --orifices 5 6 7 8 9 --bin 22 --fill 12

Orifices that arch are listed with their (zero) rate and left out of the fit. About
20 s of engine time per orifice on one core at the default size; a run whose directory
under bench/out/beverloo_runs/runs already holds a complete result is read, not run again.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from dataclasses import asdict
from pathlib import Path

import numpy as np

from orchestrator.experiments import get_experiment
from orchestrator.layout import RUN_RESULT_NAME
from orchestrator.measures.beverloo import beverloo_rate, fit_beverloo
from orchestrator.run.pipeline import execute
from orchestrator.run.runspec import build_specs
from orchestrator.workflow.load import load_workflow

HERE = Path(__file__).resolve().parent
RADIUS = 0.0025


def workflow(orifices_d, bin_d, fill_d, seed):
    d = 2 * RADIUS
    return {
        "schema_version": 1,
        "name": "beverloo",
        "material": {
            "radius": RADIUS,
            "density": 2500,
            "youngs_modulus": 5.0e6,
            "poisson_ratio": 0.3,
        },
        "contact": {"sliding_friction": 0.5, "rolling_friction": 0.3, "restitution": 0.5},
        "fidelity": {"timestep_fraction": 0.25, "settle_velocity": 0.01},
        "experiments": [
            {
                "kind": "discharge",
                "name": f"orifice_{n:g}d",
                "seed": seed,
                "geometry": {
                    "bin_width": bin_d * d,
                    "fill_height": fill_d * d,
                    "orifice_diameter": n * d,
                },
            }
            for n in orifices_d
        ],
    }


def completed_run(spec, run_dir: Path) -> dict:
    """The result of ``spec`` in ``run_dir``: when a complete run is there, its outputs
    measured again by the current measure code; else the run, now."""
    stored = run_dir / RUN_RESULT_NAME
    if stored.exists():
        result = json.loads(stored.read_text())
        if result.get("status") == "complete":
            result["measures"] = get_experiment(spec.experiment).measure(run_dir, spec)
            return result
    return execute(spec, run_dir).to_json()


def table(rows, fit) -> str:
    lines = [
        f"{'D0 [m]':>8} {'D0/d':>5} {'W [kg/s]':>9} {'W fit':>9} {'resid':>9} "
        f"{'t95 [s]':>8} {'rho_b':>7} {'wall [s]':>8}"
    ]
    fitted = iter(fit.residuals_kg_s) if fit else iter(())
    for row in rows:
        resid = next(fitted) if row["flowed"] and fit else float("nan")
        lines.append(
            f"{row['orifice_m']:8.4f} {row['orifice_d']:5.1f} {row['rate_kg_s']:9.4f} "
            f"{row['rate_kg_s'] - resid:9.4f} {resid:9.2e} {row['discharge_time_s']:8.3f} "
            f"{row['bulk_density_kg_m3']:7.0f} {row['wall_time_s']:8.1f}"
            + ("" if row["flowed"] else "  (arched)")
        )
    return "\n".join(lines)


def chart(rows, fit, bulk_density, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    d = 2 * RADIUS
    flowed = [r for r in rows if r["flowed"]]
    d0 = np.array([r["orifice_m"] for r in flowed])
    w = np.array([r["rate_kg_s"] for r in flowed])
    grid = np.linspace(min(r["orifice_m"] for r in rows) * 0.8, d0.max() * 1.1, 200)
    fig, (ax_w, ax_lin) = plt.subplots(1, 2, figsize=(11, 4.5))
    ax_w.plot(d0 / d, w, "o", label="simulated")
    for r in rows:
        if not r["flowed"]:
            ax_w.plot(r["orifice_d"], 0.0, "x", color="red", label="arched")
    if fit is not None:
        c, k = fit.discharge_coefficient, fit.annulus_k
        ax_w.plot(
            grid / d,
            beverloo_rate(grid, c, k, bulk_density, d),
            label=f"Beverloo C={c:.3f}, k={k:.2f}",
        )
        ax_lin.plot(grid / d, beverloo_rate(grid, c, k, bulk_density, d) ** 0.4, label="fit")
    ax_lin.plot(d0 / d, w**0.4, "o", label="simulated")
    ax_w.set(xlabel="D0 / d", ylabel="W [kg/s]", title="mass flow rate")
    ax_lin.set(xlabel="D0 / d", ylabel="W^(2/5)", title="W^(2/5) is linear in D0")
    for ax in (ax_w, ax_lin):
        ax.grid(True)
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--orifices", type=float, nargs="+", default=[5, 6, 7, 8])
    parser.add_argument("--bin", type=float, default=18, help="bin width, particle diameters")
    parser.add_argument("--fill", type=float, default=12, help="bed height, particle diameters")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", type=Path, default=HERE / "out")
    args = parser.parse_args(argv)
    if len(args.orifices) < 3:
        parser.error("give three or more orifice sizes")
    args.out.mkdir(parents=True, exist_ok=True)
    specs = build_specs(load_workflow(workflow(args.orifices, args.bin, args.fill, args.seed)))
    rows = []
    for size, spec in zip(args.orifices, specs, strict=True):
        result = completed_run(spec, args.out / "beverloo_runs" / "runs" / spec.run_id)
        if result["status"] != "complete":
            print(
                f"orifice {size:g} d failed: {result['failure_kind']}: {result['failure_reason']}"
            )
            return 1
        m = result["measures"]
        rows.append(
            {
                "orifice_d": size,
                "orifice_m": size * 2 * RADIUS,
                "rate_kg_s": m["mass_flow_rate_kg_s"],
                "discharge_time_s": m["discharge_time_s"],
                "bulk_density_kg_m3": m["bulk_density_kg_m3"],
                "flowed": m["flowed"],
                "wall_time_s": result["wall_time_s"],
            }
        )
    flowed = [r for r in rows if r["flowed"]]
    bulk_density = float(np.mean([r["bulk_density_kg_m3"] for r in rows]))
    fit = None
    if len(flowed) >= 3:
        fit = fit_beverloo(
            np.array([r["orifice_m"] for r in flowed]),
            np.array([r["rate_kg_s"] for r in flowed]),
            bulk_density,
            2 * RADIUS,
        )
    print(table(rows, fit))
    print(f"\nbulk density (bed core at opening, mean): {bulk_density:.0f} kg/m3")
    if fit is None:
        print("fewer than three orifices flowed: no fit")
    else:
        print(
            f"Beverloo fit: C = {fit.discharge_coefficient:.3f}, k = {fit.annulus_k:.2f}; "
            f"free exponent n = {fit.free_exponent:.2f} +- {fit.free_exponent_std:.2f} "
            f"(k = {fit.free_annulus_k:.2f})"
        )
        chart(rows, fit, bulk_density, args.out / "beverloo.png")
    summary = {"rows": rows, "bulk_density_kg_m3": bulk_density}
    if fit is not None:
        summary["fit"] = asdict(fit)
    (args.out / "beverloo.json").write_text(json.dumps(summary, indent=2, default=float))
    with open(args.out / "beverloo.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(f"wrote {args.out / 'beverloo.png'}, .json, .csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
