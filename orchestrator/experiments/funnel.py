"""Funnel test: the poured angle of repose and the discharge time (chapter Table 1.2).

A conical funnel (a cone frustum with a short straight section on top, outlet down)
stands with its outlet ``drop_height`` above the floor. It is filled with the outlet
closed by a plug, the bed settles, the plug is removed, and the material runs out and
pours a heap on the floor until everything is at rest. Two measures:

- ``aor_deg``: the heap's angle of repose on its straight part, averaged over sectors
  (``orchestrator.measures.aor``, the particles below the outlet);
- ``discharge_time_s``: the time from opening until 95 % of the mass that finally left
  the funnel has left it (``orchestrator.measures.flow``), so that the last trickling
  particles do not decide it.

The chapter warns that the poured angle depends on the drop height, and that the outlet
must take enough of the largest particles across; both are geometry fields. An outlet
that arches is an outcome (``flowed: false``), not a failure.

Coordinates: the funnel axis is z through the origin, the floor z = 0. Defaults scale
with the largest particle diameter d: a 10 d outlet, a 30 deg half-angle (from the
vertical), a cone that holds the settled fill, the outlet two outlet diameters high.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from pydantic import Field

from orchestrator.errors import MeasureError
from orchestrator.experiments.base import Experiment, Geometry, Scene, across_warnings, steps
from orchestrator.experiments.meshes import frustum, stl_text
from orchestrator.experiments.sizing import (
    SERIES_FILE,
    FrameSeries,
    clearance,
    domain,
    drain_time,
    fill_time,
    insertion_region,
    read_frame_and_series,
    require,
    scaled,
    settled_volume,
    solid_volume,
    velocity_bound,
    wall_top,
)
from orchestrator.io.frame import ParticleFrame
from orchestrator.measures.aor import MIN_PARTICLES, angle_of_repose
from orchestrator.measures.density import particle_masses
from orchestrator.measures.flow import discharge

MESH_FILE = "funnel.stl"
#: The heap the floor must hold is sized at this low angle, so that it fits with margin.
LOW_ANGLE_DEG = 20.0


class FunnelGeometry(Geometry):
    particles: int = Field(3000, ge=100, description="particles inserted")
    outlet_diameter: float | None = Field(
        None, gt=0, description="m, outlet diameter; default 10 d"
    )
    half_angle_deg: float = Field(
        30.0, ge=5.0, le=60.0, description="deg, cone wall from the vertical"
    )
    top_diameter: float | None = Field(
        None, gt=0, description="m, cone top; default: the cone holds the settled fill"
    )
    drop_height: float | None = Field(
        None, gt=0, description="m, outlet above the floor; default 2 outlet diameters"
    )
    floor_half_width: float | None = Field(
        None, gt=0, description="m, side walls from the axis; default 1.5 low-angle heap radii"
    )
    sample_interval_s: float = Field(
        0.005, gt=0, le=0.1, description="s, between samples of the mass series"
    )


@dataclass(frozen=True)
class FunnelLayout:
    """The rig's sizes (m) derived from the geometry and the particle size."""

    diameter: float
    outlet_radius: float
    top_radius: float
    outlet_z: float
    cone_top_z: float
    insert_zlo: float
    insert_zhi: float
    top: float
    floor_half_width: float

    @property
    def heap_ceiling(self) -> float:
        """Particles with centres below this are out of the funnel (on the floor)."""
        return self.outlet_z - self.diameter / 2


def layout(spec) -> FunnelLayout:
    g: FunnelGeometry = spec.geometry
    r = spec.material.max_radius
    d = 2.0 * r
    solid = solid_volume(g.particles, spec.material)
    bed = settled_volume(solid)
    tan_half = math.tan(math.radians(g.half_angle_deg))
    outlet_radius = scaled(g.outlet_diameter, 10.0, d) / 2
    require(
        outlet_radius >= 1.5 * d,
        "outlet_diameter",
        f"{2 * outlet_radius:.4g} m is below 3 particle diameters: nothing can flow",
    )
    if g.top_diameter is None:
        holding = (3.0 * tan_half * bed / math.pi + outlet_radius**3) ** (1.0 / 3.0)
        top_radius = max(holding, 2.0 * outlet_radius)
    else:
        top_radius = g.top_diameter / 2
    require(
        top_radius >= outlet_radius + d,
        "top_diameter",
        f"{2 * top_radius:.4g} m must exceed the outlet ({2 * outlet_radius:.4g} m) by 2 d",
    )
    outlet_z = scaled(g.drop_height, 4.0 * outlet_radius / d, d)
    require(outlet_z >= 2 * d, "drop_height", f"{outlet_z:.4g} m is below 2 particle diameters")
    cone_top_z = outlet_z + (top_radius - outlet_radius) / tan_half
    fill_radius = top_radius - clearance(r)
    insert_zlo, insert_zhi = insertion_region(cone_top_z, r, solid, math.pi * fill_radius**2)
    low_heap_radius = (3.0 * bed / (math.pi * math.tan(math.radians(LOW_ANGLE_DEG)))) ** (1 / 3)
    half_width = g.floor_half_width or max(1.5 * low_heap_radius, top_radius + 2 * d)
    require(
        half_width >= top_radius + d,
        "floor_half_width",
        f"{half_width:.4g} m does not clear the funnel top radius {top_radius:.4g} m",
    )
    return FunnelLayout(
        diameter=d,
        outlet_radius=outlet_radius,
        top_radius=top_radius,
        outlet_z=outlet_z,
        cone_top_z=cone_top_z,
        insert_zlo=insert_zlo,
        insert_zhi=insert_zhi,
        top=wall_top(insert_zhi, r),
        floor_half_width=half_width,
    )


def funnel_mesh(lay: FunnelLayout, segments: int = 48) -> np.ndarray:
    """The cone from the outlet to its top and the straight section that holds the fill."""
    return np.concatenate(
        [
            frustum(lay.outlet_radius, lay.top_radius, lay.outlet_z, lay.cone_top_z, segments),
            frustum(lay.top_radius, lay.top_radius, lay.cone_top_z, lay.top, segments),
        ]
    )


class Funnel(Experiment):
    kind = "funnel"
    chapter = "§1.6.2 Calibration Tests, Table 1.2: funnel test (poured AoR, discharge time)"
    version = 1
    template = "funnel.in.j2"
    Geometry = FunnelGeometry
    measures: ClassVar[dict[str, str]] = {
        "aor_deg": "deg",
        "aor_std_deg": "deg",
        "heap_height_m": "m",
        "heap_formed": "bool",
        "discharge_time_s": "s",
        "mass_flow_rate_kg_s": "kg/s",
        "flowed": "bool",
        "mass_funnel_kg": "kg",
        "particles_funnel": "1",
        "particles_floor": "1",
    }

    def scene(self, spec, dt: float) -> Scene:
        g: FunnelGeometry = spec.geometry
        lay = layout(spec)
        r = spec.material.max_radius
        fall = lay.insert_zhi
        variables: dict[str, Any] = {
            "box": domain(lay.floor_half_width, lay.floor_half_width, 0.0, lay.top, 2 * r),
            "skin": r,
            "mesh_file": MESH_FILE,
            "series_file": SERIES_FILE,
            "half_width": lay.floor_half_width,
            "outlet_radius": lay.outlet_radius,
            "outlet_z": lay.outlet_z,
            "plug_z": lay.outlet_z - 0.1 * r,
            "fill_radius": lay.top_radius - clearance(r),
            "insert_zlo": lay.insert_zlo,
            "insert_zhi": lay.insert_zhi,
            "funnel_region_radius": lay.top_radius + 2 * r,
            "heap_ceiling": lay.heap_ceiling,
            "top": lay.top,
            "particles": g.particles,
            "fill_min_steps": steps(fill_time(lay.insert_zhi - lay.outlet_z, falls=1.0), dt),
            "discharge_min_steps": steps(drain_time(lay.outlet_z), dt),
            "sample_steps": steps(g.sample_interval_s, dt),
            "velocity_bound": velocity_bound(fall),
        }
        warnings = across_warnings(
            {
                "outlet_diameter": 2 * lay.outlet_radius,
                "drop_height": lay.outlet_z,
            },
            lay.diameter,
        )
        files = {MESH_FILE: stl_text(funnel_mesh(lay), "funnel")}
        return Scene(variables=variables, files=files, warnings=warnings)

    def read(self, run_dir: Path) -> FrameSeries:
        return read_frame_and_series(run_dir)

    def evaluate(self, outputs: FrameSeries, spec) -> dict[str, Any]:
        lay = layout(spec)
        frame, series = outputs.frame, outputs.series
        in_funnel = frame.positions[:, 2] >= lay.heap_ceiling
        funnel_mass = float(particle_masses(frame)[in_funnel].sum())
        initial = float(series["mass_total"][0])
        flow = discharge(
            series["elapsed"],
            series["mass_total"] - series["mass_funnel"],
            initial,
            blocked=bool(in_funnel.any()),
        )
        heap = subset(frame, ~in_funnel)
        angle = {"aor_deg": math.nan, "aor_std_deg": math.nan, "heap_formed": False}
        heap_height = 0.0
        if len(heap) >= MIN_PARTICLES:
            try:
                result = angle_of_repose(heap)
            except MeasureError:
                result = None
            if result is not None:
                angle = {
                    "aor_deg": result.aor_deg,
                    "aor_std_deg": result.aor_std_deg,
                    "heap_formed": result.heap_formed,
                }
                heap_height = result.heap_height_m
        return {
            **angle,
            "heap_height_m": heap_height,
            "discharge_time_s": flow.discharge_time_s,
            "mass_flow_rate_kg_s": flow.mass_flow_rate_kg_s,
            "flowed": flow.flowed,
            "mass_funnel_kg": funnel_mass,
            "particles_funnel": int(in_funnel.sum()),
            "particles_floor": int((~in_funnel).sum()),
        }


def subset(frame: ParticleFrame, keep: np.ndarray) -> ParticleFrame:
    """The particles of ``frame`` where ``keep`` is true."""
    return ParticleFrame(
        ids=frame.ids[keep],
        types=frame.types[keep],
        positions=frame.positions[keep],
        radii=frame.radii[keep],
        velocities=None if frame.velocities is None else frame.velocities[keep],
        masses=None if frame.masses is None else frame.masses[keep],
        timestep=frame.timestep,
    )
