"""Draw-down test (chapter Table 1.2 and Figure 1.5; Roessler et al. 2019).

Two boxes of the same cross-section stand one above the other, separated by a plate
with a slot across the whole depth. The upper box is filled with the slot closed by a
trapdoor, the bed settles, the trapdoor is removed and the material drains into the
lower box until everything is at rest. One run gives four bulk measures:

- ``shear_angle_upper_deg``: the failure surfaces left in the upper box on both sides
  of the slot, on their straight part, averaged over slices across the depth;
- ``aor_lower_deg``: the poured heap (a ridge under the slot) in the lower box;
- ``mass_upper_kg`` and ``mass_lower_kg``;
- ``mass_flow_rate_kg_s``: the slope of the mass that has passed the slot against
  time, over the steady part of the flow (orchestrator.measures.flow).

A blocked slot (an arch: material left at rest above the slot) is an outcome: ``flowed``
is False, the rate is 0 and the two angles, which then do not exist, are NaN. The lower
box must be tall enough that the heap does not reach the plate (a heap that fills the
lower box up to the slot also leaves material above it).

Coordinates: x across the slot, y along it (the depth), z up; the lower floor is z = 0,
the plate z = ``lower_height``; the boxes span ``|x| <= width/2``, ``|y| <= depth/2``.
Defaults scale with the largest particle diameter d: 40 d wide, 15 d deep, a 10 d slot,
a 15 d bed over a 20 d lower box (about 10 000 particles): wide enough that the heap in
the lower box has long straight flanks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

from pydantic import Field

from orchestrator.experiments.base import Experiment, Scene, across_warnings, steps
from orchestrator.experiments.meshes import plate, slotted_plate, stl_text
from orchestrator.experiments.sizing import (
    SERIES_FILE,
    BedLayout,
    FlowRigGeometry,
    FrameSeries,
    bed_layout,
    clearance,
    depth_slices,
    domain,
    drain_time,
    fill_time,
    read_frame_and_series,
    require,
    scaled,
    velocity_bound,
    wrapped_depth,
)
from orchestrator.measures.flow import discharge
from orchestrator.measures.masses import Box, opening_blocked, tally_regions
from orchestrator.measures.slopes import face_angle, ridge_angle

PLATE_FILE = "plate.stl"
DOOR_FILE = "door.stl"


class DrawDownGeometry(FlowRigGeometry):
    width: float | None = Field(None, gt=0, description="m, box length across the slot (40 d)")
    depth: float | None = Field(None, gt=0, description="m, box depth along the slot (15 d)")
    opening_width: float | None = Field(None, gt=0, description="m, slot width (10 d)")
    fill_height: float | None = Field(None, gt=0, description="m, settled bed height (15 d)")
    lower_height: float | None = Field(
        None, gt=0, description="m, height of the lower box, floor to plate (20 d)"
    )


@dataclass(frozen=True)
class DrawDownLayout(BedLayout):
    """The rig's sizes (m) derived from the geometry and the particle size."""

    width: float
    depth: float
    opening_width: float
    plate_z: float

    @property
    def upper_box(self) -> Box:
        return Box(self._x, self._y, (self.plate_z, self.top))

    @property
    def lower_box(self) -> Box:
        return Box(self._x, self._y, (0.0, self.plate_z))

    @property
    def above_slot(self) -> Box:
        """The space above the slot, a particle diameter clear of its edges."""
        return Box(self._slot_x, self._y, (self.plate_z, self.top))

    @property
    def below_slot(self) -> Box:
        """The space just under the slot, two particle diameters high."""
        return Box(self._slot_x, self._y, (self.plate_z - 2 * self.diameter, self.plate_z))

    @property
    def _slot_x(self) -> tuple[float, float]:
        half = max(self.opening_width / 2 - self.diameter, self.opening_width / 4)
        return (-half, half)

    @property
    def slices(self) -> int:
        return depth_slices(self.depth, self.diameter)

    @property
    def _x(self) -> tuple[float, float]:
        return (-self.width / 2, self.width / 2)

    @property
    def _y(self) -> tuple[float, float]:
        return (-self.depth / 2, self.depth / 2)


def layout(spec) -> DrawDownLayout:
    g: DrawDownGeometry = spec.geometry
    r = spec.material.max_radius
    d = 2.0 * r
    width = scaled(g.width, 40.0, d)
    depth = scaled(g.depth, 15.0, d)
    opening = scaled(g.opening_width, 10.0, d)
    fill_height = scaled(g.fill_height, 15.0, d)
    plate_z = scaled(g.lower_height, 20.0, d)
    require(depth >= 2 * d, "depth", f"{depth:.4g} m holds no particle row; give at least 2 d")
    require(
        opening <= width - 4 * d + 1e-12,
        "opening_width",
        f"{opening:.4g} m leaves less than 2 particle diameters of plate on each side "
        f"of the slot in a {width:.4g} m wide box; give at most {width - 4 * d:.4g} m",
    )
    require(plate_z >= 2 * d, "lower_height", f"{plate_z:.4g} m is below 2 particle diameters")
    bed = bed_layout(spec.material, (width, depth), fill_height, plate_z)
    return DrawDownLayout(
        **vars(bed), width=width, depth=depth, opening_width=opening, plate_z=plate_z
    )


class DrawDown(Experiment):
    kind = "draw_down"
    chapter = (
        "§1.7.2 Solving for an Unambiguous Parameter Combination (Figure 1.5), "
        "Table 1.2: draw down test"
    )
    version = 1
    template = "draw_down.in.j2"
    Geometry = DrawDownGeometry
    takes_periodic_depth = True
    measures: ClassVar[dict[str, str]] = {
        "shear_angle_upper_deg": "deg",
        "shear_angle_upper_std_deg": "deg",
        "aor_lower_deg": "deg",
        "aor_lower_std_deg": "deg",
        "mass_upper_kg": "kg",
        "mass_lower_kg": "kg",
        "mass_flow_rate_kg_s": "kg/s",
        "flowed": "bool",
        "particles_upper": "1",
        "particles_lower": "1",
    }

    def scene(self, spec, dt: float) -> Scene:
        lay = layout(spec)
        g: DrawDownGeometry = spec.geometry
        r = spec.material.max_radius
        periodic = spec.fidelity.periodic_depth
        half_w, half_d, half_slot = lay.width / 2, lay.depth / 2, lay.opening_width / 2
        middle = slotted_plate(-half_w, half_w, -half_d, half_d, -half_slot, half_slot, lay.plate_z)
        door = plate(-half_slot, half_slot, -half_d, half_d, lay.plate_z)
        variables: dict[str, Any] = {
            "box": domain(half_w, half_d, 0.0, lay.top, 2 * r, periodic),
            "periodic_depth": periodic,
            "skin": r,
            "half_width": half_w,
            "half_depth": half_d,
            "half_opening": half_slot,
            "plate_z": lay.plate_z,
            "plate_file": PLATE_FILE,
            "door_file": DOOR_FILE,
            "insert_x": half_w - clearance(r),
            "insert_y": half_d - clearance(r),
            "insert_zlo": lay.insert_zlo,
            "insert_zhi": lay.insert_zhi,
            "top": lay.top,
            "particles": lay.particles,
            "fill_min_steps": steps(fill_time(lay.insert_zhi - lay.plate_z), dt),
            "drain_min_steps": steps(drain_time(lay.plate_z), dt),
            "sample_steps": steps(g.sample_interval_s, dt),
            "series_file": SERIES_FILE,
            "velocity_bound": velocity_bound(lay.top),
        }
        files = {
            PLATE_FILE: stl_text(middle, "plate"),
            DOOR_FILE: stl_text(door, "door"),
        }
        sizes = {
            "width": lay.width,
            "depth": lay.depth,
            "opening_width": lay.opening_width,
            "fill_height": lay.fill_height,
            "lower_height": lay.plate_z,
        }
        if periodic:
            del sizes["depth"]
        warnings = across_warnings(sizes, lay.diameter)
        return Scene(variables=variables, files=files, warnings=warnings)

    def read(self, run_dir: Path) -> FrameSeries:
        return read_frame_and_series(run_dir)

    def evaluate(self, outputs: FrameSeries, spec) -> dict[str, Any]:
        lay = layout(spec)
        frame, series = outputs.frame, outputs.series
        if spec.fidelity.periodic_depth:
            frame = wrapped_depth(frame, lay.depth)
        tally = tally_regions(frame, {"upper": lay.upper_box, "lower": lay.lower_box})
        initial = float(series["mass_upper"][0] + series["mass_lower"][0])
        blocked = opening_blocked(frame, lay.above_slot, lay.below_slot)
        flow = discharge(series["elapsed"], series["mass_lower"], initial, blocked=blocked)
        shear = aor = (math.nan, math.nan)
        if flow.flowed:
            half_w, half_slot = lay.width / 2, lay.opening_width / 2
            y = (-lay.depth / 2, lay.depth / 2)
            upper = face_angle(
                frame,
                [(-half_slot, -half_w), (half_slot, half_w)],
                y,
                lay.plate_z,
                slices=lay.slices,
            )
            lower = ridge_angle(
                frame, (-half_w, half_w), y, 0.0, ceiling_z=lay.plate_z, slices=lay.slices
            )
            shear = (upper.angle_deg, upper.std_deg)
            aor = (lower.angle_deg, lower.std_deg)
        return {
            "shear_angle_upper_deg": shear[0],
            "shear_angle_upper_std_deg": shear[1],
            "aor_lower_deg": aor[0],
            "aor_lower_std_deg": aor[1],
            "mass_upper_kg": tally.masses_kg["upper"],
            "mass_lower_kg": tally.masses_kg["lower"],
            "mass_flow_rate_kg_s": flow.mass_flow_rate_kg_s,
            "flowed": flow.flowed,
            "particles_upper": tally.counts["upper"],
            "particles_lower": tally.counts["lower"],
        }
