"""Lifting-cylinder angle of repose (chapter Table 1.2, §1.6.2).

An open cylinder standing on the floor is filled, the bed settles, the cylinder is lifted
slowly so that the material slumps into a heap, the heap settles, and the final frame is
measured. The static angle depends strongly on the lift speed (DESIGN.md engine facts:
18 deg at 0.1 m/s, 23-26 at 0.05, 30-32 at both 0.025 and 0.01 for 2.5 mm particles), so
the default 0.025 m/s is the fastest speed at which the angle has converged.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, ClassVar

from pydantic import Field

from orchestrator.errors import ConfigError
from orchestrator.experiments.base import Experiment, Geometry, Scene, across_warnings, steps
from orchestrator.experiments.meshes import open_cylinder, stl_text
from orchestrator.experiments.sizing import (
    clearance,
    fill_time,
    insert_height,
    settled_volume,
    solid_volume,
    velocity_bound,
    wall_top,
)
from orchestrator.io.dump import read_dump
from orchestrator.io.frame import ParticleFrame
from orchestrator.layout import FINAL_DUMP
from orchestrator.measures.aor import angle_of_repose

MESH_FILE = "cylinder.stl"
#: Frames of the lift's dump series (particles and cylinder, for ParaView): few enough to
#: cost nothing, enough to watch the heap slump.
LIFT_FRAMES = 10


class LiftingCylinderGeometry(Geometry):
    particles: int = Field(2000, ge=50, description="particles inserted")
    diameter: float | None = Field(
        None, gt=0, description="m, inner diameter; default from particles and fill_aspect"
    )
    fill_aspect: float = Field(1.0, gt=0, le=4, description="settled fill height / diameter")
    lift_speed: float = Field(
        0.025, gt=0, le=1.0, description="m/s, speed the cylinder is lifted at"
    )
    lift_margin: float = Field(
        1.2, ge=1.0, le=3.0, description="lift distance / settled fill height"
    )
    floor_extent: float = Field(
        4.0, ge=2.0, le=10.0, description="floor half-width / cylinder radius"
    )


class LiftingCylinder(Experiment):
    kind = "lifting_cylinder"
    chapter = "§1.6.2 Calibration Tests, Table 1.2: lifting cylinder test (static AoR)"
    version = 1
    template = "lifting_cylinder.in.j2"
    Geometry = LiftingCylinderGeometry
    measures: ClassVar[dict[str, str]] = {
        "aor_deg": "deg",
        "aor_std_deg": "deg",
        "heap_height_m": "m",
        "heap_radius_m": "m",
        "heap_formed": "bool",
        "particles": "1",
    }

    def scene(self, spec, dt: float) -> Scene:
        g: LiftingCylinderGeometry = spec.geometry
        r_max = spec.material.max_radius
        solid = solid_volume(g.particles, spec.material)
        bed_volume = settled_volume(solid)
        if g.diameter is None:
            diameter = (4.0 * bed_volume / (math.pi * g.fill_aspect)) ** (1.0 / 3.0)
        else:
            diameter = g.diameter
        radius = diameter / 2.0
        fill_height = bed_volume / (math.pi * radius**2)
        fill_radius = radius - clearance(r_max)
        if fill_radius <= r_max:
            raise_small_rig(diameter, r_max)
        insert_depth = insert_height(solid, math.pi * fill_radius**2)
        insert_zlo = clearance(r_max)
        insert_zhi = insert_zlo + insert_depth
        cylinder_height = wall_top(insert_zhi, r_max)
        lift_distance = g.lift_margin * fill_height + 4.0 * r_max
        half_width = g.floor_extent * radius
        box_top = cylinder_height + lift_distance + 4.0 * r_max
        warnings = across_warnings({"diameter": diameter}, 2.0 * r_max)
        lift_steps = steps(lift_distance / g.lift_speed, dt)
        variables: dict[str, Any] = {
            "box": [
                -half_width - 2 * r_max,
                half_width + 2 * r_max,
                -half_width - 2 * r_max,
                half_width + 2 * r_max,
                -2 * r_max,
                box_top,
            ],
            "skin": r_max,
            "half_width": half_width,
            "mesh_file": MESH_FILE,
            "cylinder_radius": radius,
            "cylinder_height": cylinder_height,
            "fill_radius": fill_radius,
            "insert_zlo": insert_zlo,
            "insert_zhi": insert_zhi,
            "particles": g.particles,
            "fill_min_steps": steps(fill_time(insert_depth), dt),
            "lift_speed": g.lift_speed,
            "lift_distance": lift_distance,
            "lift_steps": lift_steps,
            "lift_frame_steps": max(1, lift_steps // LIFT_FRAMES),
            "velocity_bound": velocity_bound(box_top) + g.lift_speed,
        }
        files = {MESH_FILE: stl_text(open_cylinder(radius, cylinder_height), "cylinder")}
        return Scene(variables=variables, files=files, warnings=warnings)

    def read(self, run_dir: Path) -> ParticleFrame:
        return read_dump(Path(run_dir) / FINAL_DUMP)

    def evaluate(self, outputs: ParticleFrame, spec) -> dict[str, Any]:
        """The heap's angle; ``particles`` counts bodies (a clump's spheres count once)."""
        result = angle_of_repose(outputs)
        clump = spec.material.clump
        spheres_per_body = len(clump.radii) if clump is not None else 1
        return {**result.as_measures(), "particles": len(outputs) // spheres_per_body}


def raise_small_rig(diameter: float, r_max: float) -> None:
    raise ConfigError(
        f"geometry.diameter: {diameter:.4g} m cannot hold particles of radius {r_max:.4g} m; "
        "give a diameter of at least 4 particle diameters",
        field="geometry.diameter",
    )
