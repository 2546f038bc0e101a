"""Write the STL rig meshes of the registered experiments into meshes/<kind>/, for viewing.

The meshes come from each experiment's own ``scene()`` at its default geometry for
2.5 mm particles (or at the geometry of a workflow given with ``--workflow``), so they are
exactly what a run writes into its run directory; a run never reads this directory.

    python meshes/make_meshes.py                      # every registered experiment
    python meshes/make_meshes.py draw_down discharge  # only these
    python meshes/make_meshes.py --workflow workflows/draw_down_smoke.yaml
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from orchestrator.experiments import REGISTRY, get_experiment
from orchestrator.inputs.derived import timestep
from orchestrator.run.runspec import build_specs
from orchestrator.workflow.load import load_workflow

HERE = Path(__file__).resolve().parent
DEFAULT_MATERIAL = {"radius": 0.0025, "density": 2500, "youngs_modulus": 5e6, "poisson_ratio": 0.3}


def default_workflow(kinds: list[str]):
    return load_workflow(
        {
            "schema_version": 1,
            "name": "meshes",
            "material": DEFAULT_MATERIAL,
            "experiments": [{"kind": kind} for kind in kinds],
        }
    )


def write_meshes(specs, out: Path) -> list[Path]:
    written = []
    for spec in specs:
        scene = get_experiment(spec.experiment).scene(spec, timestep(spec.material, spec.fidelity))
        for name, text in scene.files.items():
            if name.endswith(".stl"):
                path = out / spec.label / name
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_text(text)
                written.append(path)
    return written


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "kinds", nargs="*", help=f"experiment kinds (default: all of {list(REGISTRY)})"
    )
    parser.add_argument(
        "--workflow", type=Path, help="take material and geometry from this workflow"
    )
    parser.add_argument(
        "--out", type=Path, default=HERE, help="output directory (default: meshes/)"
    )
    args = parser.parse_args(argv)
    if args.workflow is not None:
        specs = build_specs(load_workflow(args.workflow))
    else:
        specs = build_specs(default_workflow(args.kinds or list(REGISTRY)))
    for path in write_meshes(specs, args.out):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
