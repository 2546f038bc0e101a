"""A small lifting-cylinder workflow for sweep tests, as a mapping (no repo files read)."""

from __future__ import annotations

import copy
from pathlib import Path

import yaml

BASE = {
    "schema_version": 1,
    "name": "sweep-test",
    "engine": {"executable": "liggghts", "timeout_s": 120},
    "material": {
        "radius": 0.0025,
        "density": 2500.0,
        "youngs_modulus": 5.0e6,
        "poisson_ratio": 0.3,
    },
    "contact": {"sliding_friction": 0.5, "rolling_friction": 0.3},
    "fidelity": {"timestep_fraction": 0.2, "settle_max_time_s": 1.0},
    "parameters": {
        "sliding_friction": {"low": 0.3, "high": 0.6},
        "rolling_friction": {"low": 0.1, "high": 0.4},
    },
    "design": {
        "kind": "full_factorial",
        "levels": {"sliding_friction": 2, "rolling_friction": 2},
    },
    "experiments": [{"kind": "lifting_cylinder", "geometry": {"particles": 150}}],
}


def workflow_data(**changes) -> dict:
    """A copy of BASE with top-level keys replaced (``None`` removes a key)."""
    data = copy.deepcopy(BASE)
    for key, value in changes.items():
        if value is None:
            data.pop(key, None)
        else:
            data[key] = value
    return data


def write_workflow(directory: Path, name: str = "sweep.yaml", **changes) -> Path:
    path = Path(directory) / name
    path.write_text(yaml.safe_dump(workflow_data(**changes), sort_keys=False))
    return path


def calibration_workflow(
    directory: Path, engine: Path, calibration: dict, target: dict | None = None
) -> Path:
    """A calibration of rolling friction (0.1-0.4) on the 150-particle cylinder, run by
    ``engine`` (the stand-in of tests/fake_engine.py), against ``target`` for aor_deg."""
    return write_workflow(
        directory,
        "calibrate.yaml",
        engine={"executable": str(engine), "timeout_s": 20},
        parameters={"rolling_friction": {"low": 0.1, "high": 0.4}},
        experiments=[
            {
                "kind": "lifting_cylinder",
                "geometry": {"particles": 150},
                "targets": {"aor_deg": target or {"value": 30.0, "error": 60.0}},
            }
        ],
        calibration=calibration,
        design=None,
    )
