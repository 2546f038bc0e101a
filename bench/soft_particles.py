"""Very soft particles (issue 8): the largest overlap over radius that each run reports.

The lifting-cylinder smoke deck at Young's modulus 5e6 (the engine's minimum), 2e7 and
1e8 Pa, for two materials: the smoke material (2.5 mm, 2500 kg/m3) and a heavy, large
one (20 mm steel-dense spheres, 7800 kg/m3, lift speed scaled with the size so the run
has the same number of steps). Hertz theory puts the static overlap at
``delta / r ~ (rho g r n / E*)^(2/3)`` for a bed ``n`` particles deep, so the heavy
material overlaps ~8.5 x more and should cross the 5 % ``overlap_too_large`` flag at the
softest setting. Writes bench/out/soft_<material>/ and bench/out/soft_particles.json.

    python bench/soft_particles.py [--seeds 2]
"""

from __future__ import annotations

import argparse

from ladder_bench import markdown, run, rung, smoke_data, write_json

MODULI = (5.0e6, 2.0e7, 1.0e8)
MATERIALS = {
    "smoke": {},
    "heavy": {
        "material__radius": 0.02,
        "material__density": 7800.0,
        "experiment__geometry__lift_speed": 0.2,
    },
}


def ladder(material: dict) -> dict:
    return {
        "rungs": [
            rung(f"E={e:g}", "youngs_modulus", **material, material__youngs_modulus=e)
            for e in MODULI
        ]
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=2)
    args = parser.parse_args()
    results = {}
    for name, material in MATERIALS.items():
        report = run(smoke_data(), f"soft_{name}", args.seeds, **ladder(material))
        rows = [
            {
                "material": name,
                "rung": r["rung"],
                "max_overlap_%": 100 * r["max_overlap_ratio_mean"],
                "overlap_too_large": r["overlap_too_large"],
                "aor_deg": r["aor_deg_mean"],
                "aor_dev": r["aor_deg_deviation"],
                "wall_s": r["wall_time_s_mean"],
            }
            for r in report.table.to_dict("records")
        ]
        results[name] = rows
        print(markdown(rows, list(rows[0])))
    write_json("soft_particles", {"seeds": args.seeds, **results})


if __name__ == "__main__":
    main()
