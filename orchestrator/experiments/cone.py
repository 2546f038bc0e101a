"""Cone (hourglass, drained) test: the drained angle of repose (chapter Table 1.2).

A cylinder stands on a base with a central orifice. It is filled with the orifice
plugged, the bed settles, the plug goes and the material drains until the flow stops,
leaving a crater whose slope runs from the wall down to the orifice edge. As in the lab,
where only the height against the transparent wall is seen, ``drained_aor_deg`` follows
from the heights at the wall and at the orifice edge with a straight slope assumed
(``orchestrator.measures.drained``); ``mass_remaining_kg`` is what stays in the cylinder.
When the crater is wider than the cylinder its slope meets the flat top of the bed
before the wall, the wall height is the fill height and the angle only a lower bound:
``slope_reaches_wall`` is then False (fill deeper).

What leaves the orifice falls onto a catch floor a few diameters below and is deleted
there on purpose (the deck prints ``DEMCAL_DELETE``) so that it costs nothing; the deck
counts every deletion, so inserted = remaining + falling + deleted holds at every sample.
An orifice that arches is an outcome (``flowed: false``), not a failure.

Coordinates: the axis is z through the origin, the base z = 0. Defaults scale with the
largest particle diameter d: a 24 d cylinder with a 10 d orifice, filled 14 d deep.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from pydantic import Field

from orchestrator.experiments.base import Experiment, Geometry, Scene, across_warnings, steps
from orchestrator.experiments.meshes import annulus, frustum, stl_text
from orchestrator.experiments.sizing import (
    SERIES_FILE,
    FrameSeries,
    bed_particles,
    clearance,
    domain,
    fill_time,
    insertion_region,
    read_frame_and_series,
    require,
    scaled,
    solid_volume,
    velocity_bound,
    wall_top,
)
from orchestrator.measures.density import particle_masses
from orchestrator.measures.drained import drained_angle

MESH_FILE = "cylinder.stl"
#: The catch floor lies this many particle diameters below the base.
CATCH_DIAMETERS = 6.0
#: The drain may be declared over no earlier than this after opening.
MIN_DRAIN_TIME_S = 0.1


class ConeGeometry(Geometry):
    diameter: float | None = Field(None, gt=0, description="m, cylinder inner diameter (24 d)")
    orifice_diameter: float | None = Field(
        None, gt=0, description="m, central orifice in the base (10 d)"
    )
    fill_height: float | None = Field(None, gt=0, description="m, settled bed depth (14 d)")
    sectors: int = Field(8, ge=1, le=12, description="azimuthal sectors of the angle")
    sample_interval_s: float = Field(
        0.01, gt=0, le=0.1, description="s, between samples (and deletions) while draining"
    )


@dataclass(frozen=True)
class ConeLayout:
    """The rig's sizes (m) derived from the geometry and the particle size."""

    diameter: float
    wall_radius: float
    orifice_radius: float
    fill_height: float
    insert_zhi: float
    top: float
    catch_z: float
    particles: int

    @property
    def sink_top(self) -> float:
        """Particles with centres below this lie on the catch floor and are deleted."""
        return self.catch_z + self.diameter


def layout(spec) -> ConeLayout:
    g: ConeGeometry = spec.geometry
    r = spec.material.max_radius
    d = 2.0 * r
    radius = scaled(g.diameter, 24.0, d) / 2
    orifice = scaled(g.orifice_diameter, 10.0, d) / 2
    fill_height = scaled(g.fill_height, 14.0, d)
    require(
        orifice >= 1.5 * d,
        "orifice_diameter",
        f"{2 * orifice:.4g} m is below 3 particle diameters: nothing can drain",
    )
    require(
        radius - orifice >= 2 * d,
        "orifice_diameter",
        f"{2 * orifice:.4g} m leaves less than 2 particle diameters of base to the wall of "
        f"a {2 * radius:.4g} m cylinder; give at most {2 * (radius - 2 * d):.4g} m",
    )
    require(fill_height >= 2 * d, "fill_height", f"{fill_height:.4g} m is below 2 d")
    particles = bed_particles(math.pi * radius**2 * fill_height, spec.material)
    fill_radius = radius - clearance(r)
    _, insert_zhi = insertion_region(
        0.0, r, solid_volume(particles, spec.material), math.pi * fill_radius**2
    )
    return ConeLayout(
        diameter=d,
        wall_radius=radius,
        orifice_radius=orifice,
        fill_height=fill_height,
        insert_zhi=insert_zhi,
        top=wall_top(insert_zhi, r),
        catch_z=-CATCH_DIAMETERS * d,
        particles=particles,
    )


def cylinder_mesh(lay: ConeLayout, segments: int = 64) -> np.ndarray:
    """The cylinder wall and the base around the orifice, one mesh."""
    return np.concatenate(
        [
            frustum(lay.wall_radius, lay.wall_radius, 0.0, lay.top, segments),
            annulus(lay.orifice_radius, lay.wall_radius, 0.0, segments),
        ]
    )


class Cone(Experiment):
    kind = "cone"
    chapter = "§1.6.2 Calibration Tests, Table 1.2: cone test (drained AoR)"
    version = 1
    template = "cone.in.j2"
    Geometry = ConeGeometry
    measures: ClassVar[dict[str, str]] = {
        "drained_aor_deg": "deg",
        "drained_aor_std_deg": "deg",
        "wall_height_m": "m",
        "orifice_height_m": "m",
        "slope_reaches_wall": "bool",
        "mass_remaining_kg": "kg",
        "flowed": "bool",
        "particles_remaining": "1",
        "particles_deleted": "1",
    }

    def scene(self, spec, dt: float) -> Scene:
        g: ConeGeometry = spec.geometry
        lay = layout(spec)
        r = spec.material.max_radius
        sample_steps = steps(g.sample_interval_s, dt)
        half = lay.wall_radius + 2 * r
        variables: dict[str, Any] = {
            "box": domain(half, half, lay.catch_z, lay.top, 2 * r),
            "skin": r,
            "mesh_file": MESH_FILE,
            "series_file": SERIES_FILE,
            "wall_radius": lay.wall_radius,
            "orifice_radius": lay.orifice_radius,
            "plug_z": -0.1 * r,
            "catch_z": lay.catch_z,
            "fill_radius": lay.wall_radius - clearance(r),
            "insert_zlo": clearance(r),
            "insert_zhi": lay.insert_zhi,
            "region_half": half,
            "cylinder_zlo": -r,
            "sink_top": lay.sink_top,
            "top": lay.top,
            "particles": lay.particles,
            "fill_min_steps": steps(fill_time(lay.insert_zhi, falls=1.0), dt),
            "sample_steps": sample_steps,
            "drain_min_checks": math.ceil(MIN_DRAIN_TIME_S / g.sample_interval_s),
            "drain_max_checks": math.ceil(spec.fidelity.settle_max_time_s / g.sample_interval_s),
            "velocity_bound": velocity_bound(lay.top - lay.catch_z),
        }
        warnings = across_warnings(
            {
                "diameter": 2 * lay.wall_radius,
                "orifice_diameter": 2 * lay.orifice_radius,
                "fill_height": lay.fill_height,
            },
            lay.diameter,
        )
        files = {MESH_FILE: stl_text(cylinder_mesh(lay), "cylinder")}
        return Scene(variables=variables, files=files, warnings=warnings)

    def read(self, run_dir: Path) -> FrameSeries:
        return read_frame_and_series(run_dir)

    def evaluate(self, outputs: FrameSeries, spec) -> dict[str, Any]:
        g: ConeGeometry = spec.geometry
        lay = layout(spec)
        frame, series = outputs.frame, outputs.series
        z = frame.positions[:, 2]
        remaining = z >= -lay.diameter / 2
        rho = np.hypot(frame.positions[:, 0], frame.positions[:, 1])
        bridged = remaining & (rho < lay.orifice_radius - lay.diameter)
        deleted = int(series["deleted"][-1])
        flowed = deleted > 0 and not bridged.any()
        angle = {
            "drained_aor_deg": math.nan,
            "drained_aor_std_deg": math.nan,
            "wall_height_m": math.nan,
            "orifice_height_m": math.nan,
            "slope_reaches_wall": False,
        }
        if flowed:
            result = drained_angle(
                frame,
                wall_radius=lay.wall_radius,
                orifice_radius=lay.orifice_radius,
                sectors=g.sectors,
            )
            angle = {
                "drained_aor_deg": result.drained_aor_deg,
                "drained_aor_std_deg": result.drained_aor_std_deg,
                "wall_height_m": result.wall_height_m,
                "orifice_height_m": result.orifice_height_m,
                "slope_reaches_wall": result.wall_height_m < lay.fill_height - lay.diameter,
            }
        return {
            **angle,
            "mass_remaining_kg": float(particle_masses(frame)[remaining].sum()),
            "flowed": bool(flowed),
            "particles_remaining": int(remaining.sum()),
            "particles_deleted": deleted,
        }
