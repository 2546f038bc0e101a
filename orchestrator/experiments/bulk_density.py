"""Bulk density of a filled container (chapter §1.5.3, Table 1.1).

A square box of known volume is filled by pouring, the bed settles, everything above the
rim is struck off (particles whose centre lies above it are deleted), the rest settles
again and is weighed. Since the packing fraction barely depends on the particle density,
the particle density that reproduces a measured bulk density follows from one or two
runs (``orchestrator.calibrate.density``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

from pydantic import Field

from orchestrator.errors import ConfigError
from orchestrator.experiments.base import Experiment, Geometry, Scene, across_warnings, steps
from orchestrator.experiments.sizing import (
    clearance,
    fill_time,
    insertion_region,
    particles_for,
    settled_solid,
    solid_volume,
    velocity_bound,
)
from orchestrator.io.dump import read_dump
from orchestrator.io.frame import ParticleFrame
from orchestrator.layout import FINAL_DUMP
from orchestrator.measures.density import Box, container_fill, core_packing_fraction, inset

FILLED_DUMP = "filled.dump"


class BulkDensityGeometry(Geometry):
    width: float | None = Field(
        None,
        gt=0,
        description="m, inner side of the square container; default from width_diameters",
    )
    width_diameters: float = Field(12.0, ge=2.0, le=100.0, description="width / particle diameter")
    height: float | None = Field(
        None, gt=0, description="m, rim height above the floor; default from height_diameters"
    )
    height_diameters: float = Field(10.0, ge=2.0, le=100.0, description="height / diameter")
    overfill: float = Field(
        1.3, ge=1.05, le=3.0, description="poured bulk volume / container volume"
    )
    core_margin_diameters: float = Field(
        2.0, ge=0.0, le=10.0, description="wall, floor and top margin of the sampling box"
    )


@dataclass(frozen=True)
class BulkDensityRig:
    width: float
    height: float
    particles: int

    @property
    def container(self) -> Box:
        half = self.width / 2.0
        return (-half, half, -half, half, 0.0, self.height)


def rig(spec) -> BulkDensityRig:
    """Container size and particle count of ``spec`` (pure; scene and evaluate share it)."""
    g: BulkDensityGeometry = spec.geometry
    diameter = 2.0 * spec.material.max_radius
    width = g.width if g.width is not None else g.width_diameters * diameter
    height = g.height if g.height is not None else g.height_diameters * diameter
    bulk_volume = g.overfill * width * width * height
    particles = particles_for(settled_solid(bulk_volume), spec.material)
    return BulkDensityRig(width=width, height=height, particles=particles)


class BulkDensity(Experiment):
    kind = "bulk_density"
    chapter = "§1.4.1 Bulk Density and Porosity, §1.5.3 Particle Density, Table 1.1"
    version = 1
    template = "bulk_density.in.j2"
    Geometry = BulkDensityGeometry
    measures: ClassVar[dict[str, str]] = {
        "bulk_density_kg_m3": "kg/m3",
        "packing_fraction": "1",
        "core_packing_fraction": "1",
        "mass_kg": "kg",
        "particles": "1",
        "particles_inserted": "1",
        "particles_struck": "1",
    }

    def scene(self, spec, dt: float) -> Scene:
        r = rig(spec)
        r_max = spec.material.max_radius
        diameter = 2.0 * r_max
        half = r.width / 2.0
        fill_half = half - clearance(r_max)
        if fill_half <= r_max:
            raise ConfigError(
                f"geometry.width: {r.width:.4g} m cannot hold particles of radius {r_max:.4g} m; "
                "give a width of at least 4 particle diameters",
                field="geometry.width",
            )
        solid = solid_volume(r.particles, spec.material)
        insert_zlo, insert_zhi = insertion_region(0.0, r_max, solid, (2.0 * fill_half) ** 2)
        box_top = max(insert_zhi, r.height) + 4.0 * r_max
        warnings = across_warnings({"width": r.width, "height": r.height}, diameter)
        outer = half + 2 * r_max
        variables: dict[str, Any] = {
            "box": [-outer, outer, -outer, outer, -2 * r_max, box_top],
            "skin": r_max,
            "half_width": half,
            "rim_height": r.height,
            "fill_half": fill_half,
            "insert_zlo": insert_zlo,
            "insert_zhi": insert_zhi,
            "particles": r.particles,
            "fill_min_steps": steps(fill_time(insert_zhi), dt),
            "velocity_bound": velocity_bound(box_top),
            "filled_dump": FILLED_DUMP,
        }
        return Scene(variables=variables, warnings=warnings)

    def read(self, run_dir: Path) -> dict[str, ParticleFrame]:
        run_dir = Path(run_dir)
        return {
            "filled": read_dump(run_dir / FILLED_DUMP),
            "final": read_dump(run_dir / FINAL_DUMP),
        }

    def evaluate(self, outputs: dict[str, ParticleFrame], spec) -> dict[str, Any]:
        r = rig(spec)
        g: BulkDensityGeometry = spec.geometry
        final, filled = outputs["final"], outputs["filled"]
        fill = container_fill(final, r.container, density=spec.material.density)
        margin = g.core_margin_diameters * 2.0 * spec.material.max_radius
        core = inset(r.container, margin, margin, margin)
        struck = int((filled.positions[:, 2] > r.height).sum())
        return {
            "bulk_density_kg_m3": fill.bulk_density_kg_m3,
            "packing_fraction": fill.packing_fraction,
            "core_packing_fraction": core_packing_fraction(final, core),
            "mass_kg": fill.mass_kg,
            "particles": fill.particles,
            "particles_inserted": len(filled),
            "particles_struck": struck,
        }
