"""A settled bed in an open cylinder standing on the floor, shared by the mechanical tests
that press a tool into it (confined compression, penetration)."""

from __future__ import annotations

import math
from typing import Any

from orchestrator.experiments.base import free_fall_time, particles_across_warning, steps
from orchestrator.experiments.lifting_cylinder import BED_PACKING, INSERT_PACKING
from orchestrator.experiments.meshes import open_cylinder, stl_text
from orchestrator.inputs.derived import GRAVITY, mean_particle_volume

CYLINDER_FILE = "cylinder.stl"


def bed_size(spec) -> tuple[float, float]:
    """Cylinder diameter and settled bed height, m, from a geometry that states them as
    ``diameter_diameters`` (particle diameters) and ``fill_aspect`` (height / diameter)."""
    diameter = spec.geometry.diameter_diameters * 2.0 * spec.material.max_radius
    return diameter, spec.geometry.fill_aspect * diameter


def cylinder_bed(spec, dt: float) -> tuple[dict[str, Any], dict[str, str], list[str]]:
    """Template variables, the cylinder's STL and the particles-across warnings of the bed
    of ``bed_size(spec)`` (at the assumed settled packing)."""
    diameter, bed_height = bed_size(spec)
    r_max = spec.material.max_radius
    radius = diameter / 2.0
    solid_volume = math.pi * radius**2 * bed_height * BED_PACKING
    fill_radius = radius - 1.05 * r_max
    insert_zlo = 1.05 * r_max
    insert_zhi = insert_zlo + solid_volume / INSERT_PACKING / (math.pi * fill_radius**2)
    cylinder_height = insert_zhi + 2.0 * r_max
    outer = radius + 2.0 * r_max
    variables = {
        "box": [-outer, outer, -outer, outer, -2.0 * r_max, cylinder_height + 4.0 * r_max],
        "skin": r_max,
        "cylinder_file": CYLINDER_FILE,
        "cylinder_radius": radius,
        "fill_radius": fill_radius,
        "insert_zlo": insert_zlo,
        "insert_zhi": insert_zhi,
        "particles": math.ceil(solid_volume / mean_particle_volume(spec.material)),
        "fill_min_steps": steps(2.0 * free_fall_time(insert_zhi) + 0.05, dt),
        "velocity_bound": 10.0 * math.sqrt(2.0 * GRAVITY * cylinder_height) + 1.0,
    }
    files = {CYLINDER_FILE: stl_text(open_cylinder(radius, cylinder_height), "cylinder")}
    warnings = [
        w
        for w in (
            particles_across_warning("diameter", diameter, 2.0 * r_max),
            particles_across_warning("bed height", bed_height, 2.0 * r_max),
        )
        if w
    ]
    return variables, files, warnings
