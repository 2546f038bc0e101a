"""Run specs of one experiment for 2.5 mm glass-like spheres, for scene and measure tests."""

from __future__ import annotations

from orchestrator.run.runspec import RunSpec, build_specs
from orchestrator.workflow.load import load_workflow

MATERIAL = {"radius": 0.0025, "density": 2500, "youngs_modulus": 5e6, "poisson_ratio": 0.3}


def experiment_spec(kind: str, **geometry) -> RunSpec:
    """The spec of a one-experiment workflow of ``kind`` with ``geometry``."""
    workflow = load_workflow(
        {
            "schema_version": 1,
            "name": kind,
            "material": MATERIAL,
            "experiments": [{"kind": kind, "geometry": geometry}],
        }
    )
    return build_specs(workflow)[0]
