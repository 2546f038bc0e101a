"""Direct shear, a translational (Jenike-type) shear box (chapter Table 1.2, §1.5.6).

Three or more square cells stand side by side, one per normal stress, filled from the
same insertion seed so their samples start alike. Each cell is a lower half (floor, four
walls and a flange around its rim) and a fixed upper half (four walls and a flange at
its bottom; the flanges keep particles in where the halves no longer overlap). After
the fill settles, whatever stands above the sample's height is struck off (STRIKE_MARGIN)
and a lid (a servo mesh) consolidates each sample to its normal stress;
then the lower halves move at a constant speed while the lids hold their load and are
free to rise (dilatancy). Stresses are taken on the lower half: the shear stress is its
horizontal force, the normal stress its vertical force less the weight of the particles
below the shear plane (so lid load lost to, or added by, the upper walls is counted as it
really reaches the plane), both over
the nominal area. The upper half's flange presses on and rubs against lower-half
particles where the halves no longer overlap; that force bypasses the shear plane, so it
is measured on its own mesh and taken off. The peak of each cell is the stress state
(shear and normal stress at one displacement) of largest mobilised friction, the
residual the mean state over the last third of the travel (measures/shear.py: the plane's
normal stress grows during the shear, so a peak shear stress over the mean normal stress
misreads the angle). The yield locus is the straight line through the peak states; for
contacts without a cohesion model it passes through the origin (a free intercept
through three noisy cells tripled the angle's seed scatter, measured), and
``cohesion_pa`` is the intercept of the free line (the apparent cohesion, 0 within the
scatter for a cohesionless bed).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from pydantic import Field

from orchestrator.experiments.base import Experiment, Geometry, Scene, across_warnings, steps
from orchestrator.experiments.meshes import box_sides, plate, rectangular_frame, stl_text
from orchestrator.experiments.sizing import (
    clearance,
    fill_time,
    insertion_region,
    particles_for,
    settled_solid,
    velocity_bound,
    wall_top,
)
from orchestrator.io.series import read_series
from orchestrator.measures.shear import shear_test, yield_locus

SERIES_FILE = "shear.txt"
LOWER_FILE = "lower_{}.stl"
LID_FILE = "lid_{}.stl"
LOWER_FLANGE_FILE = "lower_flange_{}.stl"
UPPER_FLANGE_FILE = "upper_flange_{}.stl"
UPPER_FILE = "upper.stl"
#: Shortest consolidation before the settle check: the lids start a tenth of a radius
#: above the bed and compress it by well under a millimetre at servo_speed.
CONSOLIDATE_MIN_S = 0.05
#: Window of the moving average under the peak, as a share of the shear travel (0.05,
#: 0.1 and 0.2 gave the same seed scatter, measured; the wider one is less biased upward).
SMOOTHING_FRACTION = 0.1
#: Gap between the two halves, in particle radii (no particle fits through it).
HALF_GAP_RADII = 0.2
#: The cells are poured with this many times the particles a BED_PACKING bed of the
#: sample's height holds, and struck off at that height after they settle (as a lab levels
#: its specimen): a narrow cell packs looser than BED_PACKING, and rougher particles
#: looser still, so without the surplus the 8 d smoke cell stood 1.1x (sliding 0.2) to
#: 1.3x (0.9) its height (measured) and the shear plane lay below its middle.
STRIKE_MARGIN = 1.35


class DirectShearGeometry(Geometry):
    #: Defaults: the calibration candidate's cell (workflows/direct_shear.yaml). A cell
    #: much taller than a third of its width loads the plane through the fixed upper
    #: walls (bench/README.md, "Grades of every experiment").
    width_diameters: float = Field(14.0, ge=4.0, le=60.0, description="cell side / diameter")
    height_diameters: float = Field(
        6.0,
        ge=4.0,
        le=60.0,
        description="sample height after the strike-off / diameter (half below the plane)",
    )
    normal_stresses: list[float] = Field(
        [1000.0, 2000.0, 3000.0], min_length=3, description="Pa, lid stress, one cell each"
    )
    shear_speed: float = Field(0.05, gt=0, le=1.0, description="m/s, lower half")
    shear_fraction: float = Field(0.15, gt=0, le=0.4, description="shear travel / cell side")
    servo_speed: float = Field(0.05, gt=0, le=1.0, description="m/s, the lids' top speed")
    servo_gain: float = Field(5.0, gt=0, description="proportional gain of the lid servo")
    samples_per_mm: float = Field(20.0, gt=0, description="samples per mm of shear travel")


def _shrunk(rectangle: tuple[float, float, float, float], by: float):
    x_lo, x_hi, y_lo, y_hi = rectangle
    return (x_lo + by, x_hi - by, y_lo + by, y_hi - by)


def cell_layout(spec) -> dict[str, float]:
    """Sizes of one cell (pure; the scene and the measure share it)."""
    g: DirectShearGeometry = spec.geometry
    diameter = 2.0 * spec.material.max_radius
    width = g.width_diameters * diameter
    height = g.height_diameters * diameter
    travel = g.shear_fraction * width
    flange = travel + 2.0 * diameter
    return {
        "width": width,
        "height": height,
        "shear_plane": height / 2.0,
        "travel": travel,
        "flange": flange,
        "pitch": width + 2.0 * flange + 2.0 * diameter,
        "area": width * width,
    }


class DirectShear(Experiment):
    kind = "direct_shear"
    chapter = "§1.5.6 Particle–Particle Sliding Friction, Table 1.2: direct shear tests"
    version = 2
    template = "direct_shear.in.j2"
    Geometry = DirectShearGeometry
    measures: ClassVar[dict[str, str]] = {
        "internal_friction_angle_deg": "deg",
        "cohesion_pa": "Pa",
        "peak_shear_stress_pa": "Pa",
        "normal_stress_pa": "Pa",
        "residual_shear_stress_pa": "Pa",
        "residual_friction_angle_deg": "deg",
        "dilatancy_m": "m",
    }

    def scene(self, spec, dt: float) -> Scene:
        g: DirectShearGeometry = spec.geometry
        c = cell_layout(spec)
        r_max = spec.material.max_radius
        half = c["width"] / 2.0
        solid = settled_solid(c["area"] * c["height"] * STRIKE_MARGIN)
        particles = particles_for(solid, spec.material)
        fill_half = half - clearance(r_max)
        insert_zlo, insert_zhi = insertion_region(0.0, r_max, solid, (2.0 * fill_half) ** 2)
        top = wall_top(insert_zhi, r_max)
        plane = c["shear_plane"]
        gap = HALF_GAP_RADII * r_max
        cells = []
        files = {}
        upper = []
        for k, stress in enumerate(g.normal_stresses):
            y = k * c["pitch"]
            inner = (-half, half, y - half, y + half)
            lower = np.concatenate([plate(*inner, 0.0), box_sides(*inner, 0.0, plane)])
            upper.append(box_sides(*inner, plane + gap, top))
            lid = plate(*_shrunk(inner, 0.1 * r_max), 0.0)
            meshes = {
                LOWER_FILE: lower,
                LOWER_FLANGE_FILE: rectangular_frame(inner, c["flange"], plane),
                UPPER_FLANGE_FILE: rectangular_frame(inner, c["flange"], plane + gap),
                LID_FILE: lid,
            }
            for pattern, triangles in meshes.items():
                name = pattern.format(k + 1)
                files[name] = stl_text(triangles, name.removesuffix(".stl"))
            cells.append(
                {
                    "index": k + 1,
                    "y": y,
                    "ylo": y - fill_half,
                    "yhi": y + fill_half,
                    "yband_lo": y - half - c["flange"],
                    "yband_hi": y + half + c["flange"],
                    "force": stress * c["area"],
                    **{
                        f"{role}_file": pattern.format(k + 1)
                        for role, pattern in (
                            ("lower", LOWER_FILE),
                            ("lower_flange", LOWER_FLANGE_FILE),
                            ("upper_flange", UPPER_FLANGE_FILE),
                            ("lid", LID_FILE),
                        )
                    },
                }
            )
        files[UPPER_FILE] = stl_text(np.concatenate(upper), "upper")
        margin = c["flange"] + 2.0 * r_max
        y_last = (len(g.normal_stresses) - 1) * c["pitch"]
        x_edge = half + margin
        warnings = across_warnings({"width": c["width"], "height": c["height"]}, 2.0 * r_max)
        sample_steps = steps(1e-3 / g.samples_per_mm / g.shear_speed, dt)
        variables: dict[str, Any] = {
            "box": [-x_edge, x_edge, -x_edge, y_last + x_edge, -2.0 * r_max, top + 4 * r_max],
            "skin": r_max,
            "cells": cells,
            "upper_file": UPPER_FILE,
            "series_file": SERIES_FILE,
            "fill_half": fill_half,
            "insert_zlo": insert_zlo,
            "insert_zhi": insert_zhi,
            "particles": particles,
            "fill_min_steps": steps(fill_time(insert_zhi), dt),
            "strike_height": c["height"],
            "consolidate_min_steps": steps(CONSOLIDATE_MIN_S, dt),
            "velocity_bound": velocity_bound(top) + 1.0,
            "lid_clearance": 0.1 * r_max,
            "servo_speed": g.servo_speed,
            "servo_gain": g.servo_gain,
            "shear_plane": plane,
            "shear_speed": g.shear_speed,
            "shear_steps": steps(c["travel"] / g.shear_speed, dt),
            "sample_steps": sample_steps,
            "area": c["area"],
        }
        return Scene(variables=variables, files=files, warnings=warnings)

    def read(self, run_dir: Path) -> dict[str, Any]:
        return read_series(Path(run_dir) / SERIES_FILE)

    def evaluate(self, outputs: dict[str, Any], spec) -> dict[str, Any]:
        g: DirectShearGeometry = spec.geometry
        smoothing = SMOOTHING_FRACTION * cell_layout(spec)["travel"]
        tests = [
            shear_test(
                outputs["shear"],
                outputs[f"tau_{k}"],
                outputs[f"normal_{k}"],
                outputs[f"lid_{k}"],
                smoothing=smoothing,
            )
            for k in range(1, len(g.normal_stresses) + 1)
        ]
        cohesionless = spec.contact.cohesion_model == "none"
        sigma = [t.normal_stress_pa for t in tests]
        peak_tau = [t.peak_shear_stress_pa for t in tests]
        peak = yield_locus(sigma, peak_tau, through_origin=cohesionless)
        residual = yield_locus(
            [t.residual_normal_stress_pa for t in tests],
            [t.residual_shear_stress_pa for t in tests],
            through_origin=cohesionless,
        )
        return {
            "internal_friction_angle_deg": peak.friction_angle_deg,
            "cohesion_pa": yield_locus(sigma, peak_tau).cohesion_pa,
            "peak_shear_stress_pa": peak_tau,
            "normal_stress_pa": sigma,
            "residual_shear_stress_pa": [t.residual_shear_stress_pa for t in tests],
            "residual_friction_angle_deg": residual.friction_angle_deg,
            "dilatancy_m": [t.dilatancy_m for t in tests],
        }
