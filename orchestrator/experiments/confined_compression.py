"""Confined uniaxial compression: bulk stiffness (chapter §1.4.4, Table 1.2).

A cylinder standing on the floor is filled and the bed settles; a piston (a disk mesh)
is put on the bed and pressed down at a constant slow speed until the mean stress under
it reaches ``max_stress``, then pulled back at the same speed until it carries no load.
The force on the piston and its travel are printed through both branches; the
constrained modulus is the slope of stress against strain on each branch between
``fit_from`` and ``fit_to`` of the peak stress. The unloading branch is stiffer than the
loading one: loading also rearranges the packing, unloading only relaxes the contacts.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, ClassVar

from pydantic import Field, model_validator

from orchestrator.errors import ConfigError
from orchestrator.experiments.base import Experiment, Geometry, Scene, steps
from orchestrator.experiments.meshes import annulus, stl_text
from orchestrator.experiments.sizing import bed_size, cylinder_bed
from orchestrator.io.series import read_series
from orchestrator.measures.compression import compression_curve

PISTON_FILE = "piston.stl"
SERIES_FILE = "compression.txt"


class ConfinedCompressionGeometry(Geometry):
    diameter_diameters: float = Field(
        12.0, ge=4.0, le=100.0, description="cylinder inner diameter / particle diameter"
    )
    fill_aspect: float = Field(1.0, gt=0.2, le=3.0, description="settled bed height / diameter")
    max_stress: float = Field(10.0e3, gt=0, description="Pa, peak mean stress under the piston")
    piston_speed: float = Field(0.01, gt=0, le=0.5, description="m/s, loading and unloading")
    max_strain: float = Field(0.3, gt=0, lt=0.8, description="loading stops here at the latest")
    fit_from: float = Field(0.3, ge=0.0, lt=1.0, description="of the peak stress")
    fit_to: float = Field(0.9, gt=0.0, le=1.0, description="of the peak stress")
    samples_per_mm: float = Field(50.0, gt=0, description="force samples per mm of travel")

    @model_validator(mode="after")
    def _window(self) -> ConfinedCompressionGeometry:
        if self.fit_from >= self.fit_to:
            raise ConfigError(
                f"geometry.fit_from < fit_to must hold, got fit_from={self.fit_from:g}, "
                f"fit_to={self.fit_to:g}",
                field="geometry.fit_from",
            )
        return self


class ConfinedCompression(Experiment):
    kind = "confined_compression"
    chapter = "§1.4.4 Bulk Stiffness, Table 1.2: confined uniaxial compression test"
    version = 1
    template = "confined_compression.in.j2"
    Geometry = ConfinedCompressionGeometry
    measures: ClassVar[dict[str, str]] = {
        "bulk_stiffness_loading_pa": "Pa",
        "bulk_stiffness_unloading_pa": "Pa",
        "max_strain": "1",
        "max_stress_pa": "Pa",
        "residual_strain": "1",
        "bed_height_m": "m",
    }

    def scene(self, spec, dt: float) -> Scene:
        g: ConfinedCompressionGeometry = spec.geometry
        r_max = spec.material.max_radius
        _, bed_height = bed_size(spec)
        variables, files, warnings = cylinder_bed(spec, dt)
        radius = variables["cylinder_radius"]
        travel_cap = g.max_strain * bed_height
        sample_steps = steps(1e-3 / g.samples_per_mm / g.piston_speed, dt)
        checks = math.ceil(steps(travel_cap / g.piston_speed, dt) / sample_steps)
        variables |= {
            "piston_file": PISTON_FILE,
            "series_file": SERIES_FILE,
            "piston_clearance": 0.1 * r_max,
            "piston_speed": g.piston_speed,
            "piston_area": math.pi * radius**2,
            "max_stress": g.max_stress,
            "sample_steps": sample_steps,
            "check_steps": sample_steps,
            "load_checks": checks,
            "unload_checks": checks,
            "unloaded_stress": 0.01 * g.max_stress,
        }
        # The piston clears the wall by a tenth of a radius: no particle fits past it.
        files[PISTON_FILE] = stl_text(annulus(0.0, radius - 0.1 * r_max, 0.0), "piston")
        return Scene(variables=variables, files=files, warnings=warnings)

    def read(self, run_dir: Path) -> dict[str, Any]:
        return read_series(Path(run_dir) / SERIES_FILE)

    def evaluate(self, outputs: dict[str, Any], spec) -> dict[str, Any]:
        g: ConfinedCompressionGeometry = spec.geometry
        radius = g.diameter_diameters * spec.material.max_radius
        curve = compression_curve(
            outputs["travel"],
            outputs["force"],
            outputs["phase"],
            area=math.pi * radius**2,
            bed_height=float(outputs["bed_height"][0]),
            fit_from=g.fit_from,
            fit_to=g.fit_to,
        )
        return curve.as_measures()
