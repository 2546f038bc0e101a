"""Shear box (ledge, slump) test (chapter Table 1.2).

A box standing on a ledge is filled, the bed settles, the front wall (the gate) is
removed and the material slides out over the edge of the ledge until the rest stands
still. What stays in the box leans against the back wall with a plane failure surface:

- ``shear_angle_deg``: the angle of that surface on its straight part, averaged over
  slices across the depth (orchestrator.measures.slopes);
- ``mass_remaining_kg``: the mass left in the box, an additional calibration measure.

The material that falls off the ledge lands on a catch floor below it and is deleted at
every settle check (the deck prints DEMCAL_DELETE and counts it), so that the mass
balance ``inserted = remaining + falling + deleted`` can be checked.

Coordinates: the back wall is x = 0, the gate x = ``length``, the floor (the ledge) z = 0
over ``0 <= x <= length``, ``|y| <= depth/2``. Defaults scale with the largest particle
diameter d: 30 d long, 15 d deep, a 20 d bed.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from pydantic import Field

from orchestrator.experiments.base import Experiment, Scene, across_warnings, steps
from orchestrator.experiments.meshes import plate, stl_text
from orchestrator.experiments.sizing import (
    SERIES_FILE,
    TALLY_FILE,
    BedLayout,
    FlowRigGeometry,
    bed_layout,
    clearance,
    depth_extent,
    depth_slices,
    drain_time,
    fill_time,
    require,
    scaled,
    velocity_bound,
    wrapped_depth,
)
from orchestrator.io.dump import read_dump
from orchestrator.io.frame import ParticleFrame
from orchestrator.io.series import read_series
from orchestrator.layout import FINAL_DUMP
from orchestrator.measures.masses import Box, tally_regions
from orchestrator.measures.slopes import face_angle

LEDGE_FILE = "ledge.stl"


class ShearBoxGeometry(FlowRigGeometry):
    length: float | None = Field(None, gt=0, description="m, back wall to gate (30 d)")
    depth: float | None = Field(None, gt=0, description="m, box depth along the gate (15 d)")
    fill_height: float | None = Field(None, gt=0, description="m, settled bed height (20 d)")


@dataclass(frozen=True)
class ShearBoxLayout(BedLayout):
    """The rig's sizes (m) derived from the geometry and the particle size."""

    length: float
    depth: float
    catch_z: float
    runout: float

    @property
    def box(self) -> Box:
        return Box((0.0, self.length), self._y, (0.0, self.top))

    @property
    def below_ledge(self) -> Box:
        """Everything under the ledge: falling particles not yet deleted."""
        return Box((0.0, self.length + self.runout), self._y, (self.catch_z, 0.0))

    @property
    def slices(self) -> int:
        return depth_slices(self.depth, self.diameter)

    @property
    def _y(self) -> tuple[float, float]:
        return (-self.depth / 2, self.depth / 2)


def layout(spec) -> ShearBoxLayout:
    g: ShearBoxGeometry = spec.geometry
    r = spec.material.max_radius
    d = 2.0 * r
    length = scaled(g.length, 30.0, d)
    depth = scaled(g.depth, 15.0, d)
    fill_height = scaled(g.fill_height, 20.0, d)
    require(length >= 4 * d, "length", f"{length:.4g} m is below 4 particle diameters")
    require(depth >= 2 * d, "depth", f"{depth:.4g} m holds no particle row; give at least 2 d")
    return ShearBoxLayout(
        **vars(bed_layout(spec.material, (length, depth), fill_height)),
        length=length,
        depth=depth,
        catch_z=-6.0 * d,
        runout=fill_height + 10.0 * d,
    )


@dataclass(frozen=True)
class ShearBoxOutputs:
    frame: ParticleFrame
    series: dict[str, np.ndarray]
    tally: dict[str, np.ndarray]


class ShearBox(Experiment):
    kind = "shear_box"
    chapter = "§1.6.2 Calibration Tests, Table 1.2: shear box test (shear angle, remaining mass)"
    version = 1
    template = "shear_box.in.j2"
    Geometry = ShearBoxGeometry
    takes_periodic_depth = True
    measures: ClassVar[dict[str, str]] = {
        "shear_angle_deg": "deg",
        "shear_angle_std_deg": "deg",
        "mass_remaining_kg": "kg",
        "particles_remaining": "1",
        "particles_falling": "1",
        "particles_deleted": "1",
    }

    def scene(self, spec, dt: float) -> Scene:
        lay = layout(spec)
        g: ShearBoxGeometry = spec.geometry
        r = spec.material.max_radius
        periodic = spec.fidelity.periodic_depth
        half_d = lay.depth / 2
        margin = 2.0 * r
        variables: dict[str, Any] = {
            "box": [
                -margin,
                lay.length + lay.runout + margin,
                *depth_extent(half_d, margin, periodic),
                lay.catch_z - margin,
                lay.top + margin,
            ],
            "periodic_depth": periodic,
            "skin": r,
            "length": lay.length,
            "half_depth": half_d,
            "catch_z": lay.catch_z,
            "catch_x": lay.length + lay.runout,
            "delete_z": -2.0 * lay.diameter,
            "ledge_file": LEDGE_FILE,
            "insert_xlo": clearance(r),
            "insert_xhi": lay.length - clearance(r),
            "insert_y": half_d - clearance(r),
            "insert_zlo": lay.insert_zlo,
            "insert_zhi": lay.insert_zhi,
            "top": lay.top,
            "particles": lay.particles,
            "fill_min_steps": steps(fill_time(lay.insert_zhi), dt),
            "slump_min_steps": steps(drain_time(lay.top - lay.catch_z), dt),
            "sample_steps": steps(g.sample_interval_s, dt),
            "series_file": SERIES_FILE,
            "tally_file": TALLY_FILE,
            "velocity_bound": velocity_bound(lay.top - lay.catch_z),
        }
        files = {LEDGE_FILE: stl_text(plate(0.0, lay.length, -half_d, half_d, 0.0), "ledge")}
        sizes = {"length": lay.length, "depth": lay.depth, "fill_height": lay.fill_height}
        if periodic:
            del sizes["depth"]
        warnings = across_warnings(sizes, lay.diameter)
        return Scene(variables=variables, files=files, warnings=warnings)

    def read(self, run_dir: Path) -> ShearBoxOutputs:
        run_dir = Path(run_dir)
        return ShearBoxOutputs(
            read_dump(run_dir / FINAL_DUMP),
            read_series(run_dir / SERIES_FILE),
            read_series(run_dir / TALLY_FILE),
        )

    def evaluate(self, outputs: ShearBoxOutputs, spec) -> dict[str, Any]:
        lay = layout(spec)
        frame = outputs.frame
        if spec.fidelity.periodic_depth:
            frame = wrapped_depth(frame, lay.depth)
        tally = tally_regions(frame, {"box": lay.box, "falling": lay.below_ledge})
        y = (-lay.depth / 2, lay.depth / 2)
        angle = face_angle(frame, [(lay.length, 0.0)], y, 0.0, slices=lay.slices)
        return {
            "shear_angle_deg": angle.angle_deg,
            "shear_angle_std_deg": angle.std_deg,
            "mass_remaining_kg": tally.masses_kg["box"],
            "particles_remaining": tally.counts["box"],
            "particles_falling": tally.counts["falling"] + tally.outside,
            "particles_deleted": int(outputs.tally["deleted"][-1]),
        }
