"""Penetration test (chapter Table 1.2 and §1.8: a cone-tipped rod pushed into a bed).

A bed settles in an open cylinder; a rod with a conical tip starts with its tip at the
top of the bed and is pushed down along the axis at a constant speed to ``depth_fraction``
of the bed height. The vertical force on the rod is printed against the tip depth (the
force-depth curve); the measures are the force at stated depths (averaged over half a
particle diameter around each, single contacts make the curve jagged), the force at the
deepest of them as one number a target or a qualification can judge, and the slope of a
straight line through the whole curve.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from pydantic import Field

from orchestrator.experiments.base import Experiment, Geometry, Scene, across_warnings, steps
from orchestrator.experiments.meshes import cone, open_cylinder, stl_text, translated
from orchestrator.experiments.sizing import bed_size, cylinder_bed
from orchestrator.io.series import read_series
from orchestrator.measures.penetration import penetration_curve

ROD_FILE = "rod.stl"
SERIES_FILE = "penetration.txt"


class PenetrationGeometry(Geometry):
    diameter_diameters: float = Field(
        14.0, ge=6.0, le=100.0, description="cylinder inner diameter / particle diameter"
    )
    fill_aspect: float = Field(0.7, gt=0.2, le=3.0, description="settled bed height / diameter")
    rod_diameters: float = Field(
        4.0, ge=1.0, le=30.0, description="rod diameter / particle diameter"
    )
    cone_angle_deg: float = Field(60.0, ge=20.0, le=150.0, description="apex angle of the tip")
    speed: float = Field(0.05, gt=0, le=1.0, description="m/s, speed the rod is pushed in at")
    depth_fraction: float = Field(0.6, gt=0, le=0.9, description="final tip depth / bed height")
    report_fractions: list[float] = Field(
        [0.25, 0.5, 0.75, 1.0], min_length=1, description="stated depths / final depth"
    )
    samples_per_mm: float = Field(10.0, gt=0, description="force samples per mm of travel")


class Penetration(Experiment):
    kind = "penetration"
    chapter = "§1.8 Outlook on the Calibration of Cohesive Materials, Table 1.2: penetration test"
    version = 2
    template = "penetration.in.j2"
    Geometry = PenetrationGeometry
    measures: ClassVar[dict[str, str]] = {
        "penetration_force_n": "N",
        "penetration_depth_m": "m",
        "force_at_final_depth_n": "N",
        "max_force_n": "N",
        "force_gradient_n_m": "N/m",
    }

    def scene(self, spec, dt: float) -> Scene:
        g: PenetrationGeometry = spec.geometry
        r_max = spec.material.max_radius
        _, bed_height = bed_size(spec)
        variables, files, warnings = cylinder_bed(spec, dt)
        rod_radius = g.rod_diameters * r_max
        tip_height = rod_radius / math.tan(math.radians(g.cone_angle_deg / 2.0))
        depth = g.depth_fraction * bed_height
        shaft = depth + 4.0 * r_max
        rod = np.concatenate(
            [
                cone(rod_radius, 0.0, tip_height),
                translated(open_cylinder(rod_radius, shaft), (0.0, 0.0, tip_height)),
            ]
        )
        files[ROD_FILE] = stl_text(rod, "rod")
        warnings += across_warnings({"rod diameter": 2.0 * rod_radius}, 2.0 * r_max)
        sample_steps = steps(1e-3 / g.samples_per_mm / g.speed, dt)
        rod_top = tip_height + shaft
        box = variables["box"]
        box[5] = max(box[5], variables["insert_zhi"] + rod_top + 4.0 * r_max)
        variables |= {
            "box": box,
            "rod_file": ROD_FILE,
            "series_file": SERIES_FILE,
            "rod_clearance": 0.1 * r_max,
            "speed": g.speed,
            "push_steps": steps(depth / g.speed, dt),
            "sample_steps": sample_steps,
        }
        return Scene(variables=variables, files=files, warnings=warnings)

    def read(self, run_dir: Path) -> dict[str, Any]:
        return read_series(Path(run_dir) / SERIES_FILE)

    def evaluate(self, outputs: dict[str, Any], spec) -> dict[str, Any]:
        g: PenetrationGeometry = spec.geometry
        _, bed_height = bed_size(spec)
        depths = [f * g.depth_fraction * bed_height for f in g.report_fractions]
        curve = penetration_curve(
            outputs["depth"], outputs["force"], depths, window=spec.material.max_radius
        )
        return {
            "penetration_force_n": curve.forces_n,
            "penetration_depth_m": depths,
            "force_at_final_depth_n": curve.forces_n[-1],
            "max_force_n": curve.max_force_n,
            "force_gradient_n_m": curve.gradient_n_m,
        }
