"""Discharge test: a flat-bottomed bin emptied through a circular orifice (chapter Table 1.2).

A square bin with a shutter over a central orifice in its flat bottom is filled, the bed
settles, the shutter is removed and the material runs out until what is left (the dead
zones in the corners of a flat bottom) is at rest. From the time series of the mass in
the bin (orchestrator.measures.flow):

- ``mass_flow_rate_kg_s``: the slope over the steady part (20-80 % of the discharged mass);
- ``discharge_time_s``: the time until 95 % of the finally discharged mass has left, so
  that the trickling tail does not dominate (a stopwatch cannot tell when a bin is empty);
- ``flowed``: False when an arch blocks the orifice (an outcome, not a failure);
- ``bulk_density_kg_m3``: the settled bed's core at the moment of opening, the
  ``rho_b`` of the Beverloo law ``W = C rho_b sqrt(g) (D0 - k d)^(5/2)`` (bench/beverloo.py);
- ``mass_remaining_kg``: what the dead zones hold.

What falls through the orifice lands on a catch floor below the bin and is deleted at
every settle check (the deck prints DEMCAL_DELETE and counts it), for the mass balance
``inserted = remaining + falling + deleted``.

Coordinates: the bin spans ``|x|, |y| <= bin_width/2`` above its bottom z = 0, with the
orifice centred on the z axis. Defaults scale with the largest particle diameter d: a
30 d bin, a 20 d bed, a 10 d orifice (about 20 000 particles; the orifice must hold 10
particles across, chapter §1.5.2, and the walls stay 10 d away from it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from pydantic import Field

from orchestrator.experiments.base import Experiment, Scene, across_warnings, steps
from orchestrator.experiments.meshes import annulus, plate_with_hole, stl_text
from orchestrator.experiments.sizing import (
    SERIES_FILE,
    TALLY_FILE,
    BedLayout,
    FlowRigGeometry,
    bed_layout,
    clearance,
    domain,
    drain_time,
    fill_time,
    require,
    scaled,
    velocity_bound,
)
from orchestrator.io.dump import read_dump
from orchestrator.io.frame import ParticleFrame
from orchestrator.io.series import read_series
from orchestrator.layout import FINAL_DUMP
from orchestrator.measures.density import core_packing_fraction, inset
from orchestrator.measures.flow import discharge
from orchestrator.measures.masses import Box, opening_blocked, tally_regions

BOTTOM_FILE = "bottom.stl"
SHUTTER_FILE = "shutter.stl"
OPEN_DUMP = "open.dump"
SEGMENTS = 64


class DischargeGeometry(FlowRigGeometry):
    bin_width: float | None = Field(None, gt=0, description="m, side of the square bin (30 d)")
    fill_height: float | None = Field(None, gt=0, description="m, settled bed height (20 d)")
    orifice_diameter: float | None = Field(
        None, gt=0, description="m, diameter of the central orifice (10 d)"
    )


@dataclass(frozen=True)
class DischargeLayout(BedLayout):
    """The rig's sizes (m) derived from the geometry and the particle size."""

    bin_width: float
    orifice_diameter: float
    catch_z: float

    @property
    def bin(self) -> Box:
        return Box(self._across, self._across, (0.0, self.top))

    @property
    def below_bin(self) -> Box:
        return Box(self._across, self._across, (self.catch_z, 0.0))

    @property
    def above_orifice(self) -> Box:
        """The square inscribed in the orifice shrunk by a particle diameter: its corners
        stay clear of the rim, where the dead zones rest."""
        clear = max(self.orifice_diameter / 2 - self.diameter, self.orifice_diameter / 4)
        half = clear / math.sqrt(2.0)
        return Box((-half, half), (-half, half), (0.0, self.top))

    @property
    def below_orifice(self) -> Box:
        box = self.above_orifice
        return Box(box.x, box.y, (-2.0 * self.diameter, 0.0))

    @property
    def bed_core(self) -> tuple[float, ...]:
        """The settled bed away from the walls, the bottom and the free surface."""
        half = self.bin_width / 2
        bed = (-half, half, -half, half, 0.0, 0.75 * self.fill_height)
        return inset(bed, 2 * self.diameter, 2 * self.diameter, 0.0)

    @property
    def _across(self) -> tuple[float, float]:
        return (-self.bin_width / 2, self.bin_width / 2)


def layout(spec) -> DischargeLayout:
    g: DischargeGeometry = spec.geometry
    r = spec.material.max_radius
    d = 2.0 * r
    width = scaled(g.bin_width, 30.0, d)
    fill_height = scaled(g.fill_height, 20.0, d)
    orifice = scaled(g.orifice_diameter, 10.0, d)
    require(
        orifice <= width - 4 * d + 1e-12,
        "orifice_diameter",
        f"{orifice:.4g} m leaves less than 2 particle diameters of bottom around the orifice "
        f"in a {width:.4g} m bin; give at most {width - 4 * d:.4g} m",
    )
    return DischargeLayout(
        **vars(bed_layout(spec.material, (width, width), fill_height)),
        bin_width=width,
        orifice_diameter=orifice,
        catch_z=-6.0 * d,
    )


@dataclass(frozen=True)
class DischargeOutputs:
    opened: ParticleFrame
    frame: ParticleFrame
    series: dict[str, np.ndarray]
    tally: dict[str, np.ndarray]


class Discharge(Experiment):
    kind = "discharge"
    chapter = "§1.6.2 Calibration Tests, Table 1.2: discharge test (discharge time)"
    version = 1
    template = "discharge.in.j2"
    Geometry = DischargeGeometry
    measures: ClassVar[dict[str, str]] = {
        "discharge_time_s": "s",
        "mass_flow_rate_kg_s": "kg/s",
        "flowed": "bool",
        "bulk_density_kg_m3": "kg/m3",
        "mass_remaining_kg": "kg",
        "particles_remaining": "1",
        "particles_falling": "1",
        "particles_deleted": "1",
    }

    def scene(self, spec, dt: float) -> Scene:
        lay = layout(spec)
        g: DischargeGeometry = spec.geometry
        r = spec.material.max_radius
        half = lay.bin_width / 2
        radius = lay.orifice_diameter / 2
        variables: dict[str, Any] = {
            "box": domain(half, half, lay.catch_z, lay.top, 2 * r),
            "skin": r,
            "half_width": half,
            "orifice_radius": radius,
            "catch_z": lay.catch_z,
            "delete_z": -2.0 * lay.diameter,
            "bottom_file": BOTTOM_FILE,
            "shutter_file": SHUTTER_FILE,
            "open_dump": OPEN_DUMP,
            "insert_xy": half - clearance(r),
            "insert_zlo": lay.insert_zlo,
            "insert_zhi": lay.insert_zhi,
            "top": lay.top,
            "particles": lay.particles,
            "fill_min_steps": steps(fill_time(lay.insert_zhi), dt),
            "drain_min_steps": steps(drain_time(-lay.catch_z), dt),
            "sample_steps": steps(g.sample_interval_s, dt),
            "series_file": SERIES_FILE,
            "tally_file": TALLY_FILE,
            "velocity_bound": velocity_bound(lay.top - lay.catch_z),
        }
        files = {
            BOTTOM_FILE: stl_text(plate_with_hole(half, radius, 0.0, SEGMENTS), "bottom"),
            SHUTTER_FILE: stl_text(annulus(0.0, radius, 0.0, SEGMENTS), "shutter"),
        }
        warnings = across_warnings(
            {
                "bin_width": lay.bin_width,
                "fill_height": lay.fill_height,
                "orifice_diameter": lay.orifice_diameter,
            },
            lay.diameter,
        )
        return Scene(variables=variables, files=files, warnings=warnings)

    def read(self, run_dir: Path) -> DischargeOutputs:
        run_dir = Path(run_dir)
        return DischargeOutputs(
            read_dump(run_dir / OPEN_DUMP),
            read_dump(run_dir / FINAL_DUMP),
            read_series(run_dir / SERIES_FILE),
            read_series(run_dir / TALLY_FILE),
        )

    def evaluate(self, outputs: DischargeOutputs, spec) -> dict[str, Any]:
        lay = layout(spec)
        frame, series = outputs.frame, outputs.series
        tally = tally_regions(frame, {"bin": lay.bin, "falling": lay.below_bin})
        in_bin = series["mass_bin"]
        blocked = opening_blocked(frame, lay.above_orifice, lay.below_orifice)
        flow = discharge(series["elapsed"], in_bin[0] - in_bin, in_bin[0], blocked=blocked)
        packing = core_packing_fraction(outputs.opened, lay.bed_core)
        return {
            "discharge_time_s": flow.discharge_time_s,
            "mass_flow_rate_kg_s": flow.mass_flow_rate_kg_s,
            "flowed": flow.flowed,
            "bulk_density_kg_m3": packing * spec.material.density,
            "mass_remaining_kg": tally.masses_kg["bin"],
            "particles_remaining": tally.counts["bin"],
            "particles_falling": tally.counts["falling"] + tally.outside,
            "particles_deleted": int(outputs.tally["deleted"][-1]),
        }
