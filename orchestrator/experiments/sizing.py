"""How the experiments size their rigs from the particle size: one place for the arithmetic.

A rig is sized from the particle diameter unless the user gives absolute lengths. Its
bed holds as many particles as a poured packing of the bed's volume (BED_PACKING), and
the random insertion needs a taller region than the settled bed (INSERT_PACKING). Also
here: the settled bed in an open cylinder that the mechanical tests press a tool into
(``cylinder_bed``), and the helpers of the box-shaped flow rigs (draw-down, shear box,
discharge).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field

from orchestrator.errors import ConfigError
from orchestrator.experiments.base import Geometry, across_warnings, free_fall_time, steps
from orchestrator.experiments.meshes import open_cylinder, stl_text
from orchestrator.inputs.derived import GRAVITY, mean_particle_volume
from orchestrator.io.dump import read_dump
from orchestrator.io.frame import ParticleFrame
from orchestrator.io.series import read_series
from orchestrator.layout import FINAL_DUMP

#: Solid fractions used only to size the rig: the settled bed (poured spheres), and what
#: the random insertion reaches reliably (insert/pack under-fills near 0.3, and split over
#: two MPI ranks already at 0.25).
BED_PACKING = 0.6
INSERT_PACKING = 0.2
#: The rotating drum's insertion region is the drum itself, not sized from the count: a
#: count that would fill it beyond this solid fraction is refused.
DRUM_INSERT_PACKING = 0.25

#: Margin on top of each fall time (s) before a settle check may end the stage.
FILL_MARGIN_S = 0.05
DRAIN_MARGIN_S = 0.1

CYLINDER_FILE = "cylinder.stl"
SERIES_FILE = "series.txt"
#: What a deck that deletes particles writes at its end: the deleted count and mass.
TALLY_FILE = "tally.txt"
#: Width of the y slices over which slab angles are averaged, in particle diameters.
SLICE_DIAMETERS = 3.0


class FlowRigGeometry(Geometry):
    """A box rig whose deck samples a mass time series while the material flows."""

    sample_interval_s: float = Field(
        0.005, gt=0, le=0.1, description="s, between samples of the mass time series"
    )


def clearance(radius: float) -> float:
    """How far an inserted particle's centre stays from a wall: its ``radius`` and 5 %
    more, so that no particle is inserted touching a wall."""
    return 1.05 * radius


def fill_time(height: float, falls: float = 2.0) -> float:
    """Shortest fill (s) of a bed inserted up to ``height`` above its base: ``falls``
    free-fall times over that height and FILL_MARGIN_S."""
    return falls * free_fall_time(height) + FILL_MARGIN_S


def drain_time(height: float) -> float:
    """Shortest discharge (s) of a rig whose material falls ``height`` to where it comes
    to rest: two free-fall times over that height and DRAIN_MARGIN_S."""
    return 2.0 * free_fall_time(height) + DRAIN_MARGIN_S


@dataclass(frozen=True)
class BedLayout:
    """Sizes (m) every box rig derives: the particle diameter, the settled bed, the
    insertion region's bottom and top and the top of the rig's walls."""

    diameter: float
    fill_height: float
    insert_zlo: float
    insert_zhi: float
    top: float
    particles: int


@dataclass(frozen=True)
class FrameSeries:
    """What a flow rig's run leaves: the final frame and the deck's mass time series."""

    frame: ParticleFrame
    series: dict[str, np.ndarray]


def read_frame_and_series(run_dir: Path) -> FrameSeries:
    run_dir = Path(run_dir)
    return FrameSeries(read_dump(run_dir / FINAL_DUMP), read_series(run_dir / SERIES_FILE))


def scaled(value: float | None, diameters: float, diameter: float) -> float:
    """``value`` (m) when given, else ``diameters`` particle diameters."""
    return diameters * diameter if value is None else value


def solid_volume(particles: int, material) -> float:
    """The solid volume (m3) of ``particles`` particles of ``material``."""
    return particles * mean_particle_volume(material)


def settled_volume(solid: float) -> float:
    """The bulk volume (m3) that ``solid`` (m3) fills once poured and settled."""
    return solid / BED_PACKING


def settled_solid(bulk_volume: float) -> float:
    """The solid volume (m3) a poured, settled bed of ``bulk_volume`` (m3) holds."""
    return bulk_volume * BED_PACKING


def bed_particles(bed_volume: float, material) -> int:
    """How many particles a poured bed of ``bed_volume`` (m3) holds (nearest, at least 1)."""
    return max(1, round(settled_solid(bed_volume) / mean_particle_volume(material)))


def particles_for(solid: float, material) -> int:
    """How many particles of ``material`` make up ``solid`` (m3), rounded up."""
    return math.ceil(solid / mean_particle_volume(material))


def insert_height(solid: float, area: float) -> float:
    """Height of an insertion region of ``area`` (m2) that can take ``solid`` (m3)."""
    return solid / INSERT_PACKING / area


def insertion_region(base_z: float, radius: float, solid: float, area: float):
    """Bottom and top z of the region ``solid`` (m3) is inserted into over ``area`` (m2):
    a clearance above the floor at ``base_z``, insert_height tall."""
    insert_zlo = base_z + clearance(radius)
    return insert_zlo, insert_zlo + insert_height(solid, area)


def wall_top(insert_zhi: float, radius: float) -> float:
    """Where a rig's walls end: a particle diameter above its insertion region's top."""
    return insert_zhi + 2.0 * radius


def bed_layout(material, footprint: tuple[float, float], fill_height: float, base_z=0.0):
    """The BedLayout of a poured bed ``fill_height`` high over a rectangular ``footprint``
    (m x m) standing at ``base_z``, inserted a particle radius clear of the walls."""
    r = material.max_radius
    require(
        fill_height >= 4 * r, "fill_height", f"{fill_height:.4g} m is below 2 particle diameters"
    )
    width, depth = footprint
    particles = bed_particles(width * depth * fill_height, material)
    area = (width - 2 * clearance(r)) * (depth - 2 * clearance(r))
    insert_zlo, insert_zhi = insertion_region(base_z, r, solid_volume(particles, material), area)
    return BedLayout(
        2.0 * r, fill_height, insert_zlo, insert_zhi, wall_top(insert_zhi, r), particles
    )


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
    solid = settled_solid(math.pi * radius**2 * bed_height)
    fill_radius = radius - clearance(r_max)
    insert_zlo, insert_zhi = insertion_region(0.0, r_max, solid, math.pi * fill_radius**2)
    cylinder_height = wall_top(insert_zhi, r_max)
    outer = radius + 2.0 * r_max
    variables = {
        "box": [-outer, outer, -outer, outer, -2.0 * r_max, cylinder_height + 4.0 * r_max],
        "skin": r_max,
        "cylinder_file": CYLINDER_FILE,
        "cylinder_radius": radius,
        "fill_radius": fill_radius,
        "insert_zlo": insert_zlo,
        "insert_zhi": insert_zhi,
        "particles": particles_for(solid, spec.material),
        "fill_min_steps": steps(fill_time(insert_zhi), dt),
        "velocity_bound": velocity_bound(cylinder_height) + 1.0,
    }
    files = {CYLINDER_FILE: stl_text(open_cylinder(radius, cylinder_height), "cylinder")}
    warnings = across_warnings({"diameter": diameter, "bed height": bed_height}, 2.0 * r_max)
    return variables, files, warnings


def depth_slices(depth: float, diameter: float) -> int:
    """How many y slices of about SLICE_DIAMETERS diameters a slab of ``depth`` holds."""
    return max(1, int(depth / (SLICE_DIAMETERS * diameter)))


def domain(
    half_x: float,
    half_y: float,
    z_low: float,
    z_high: float,
    margin: float,
    periodic_depth: bool = False,
):
    """The simulation box ``[xlo, xhi, ylo, yhi, zlo, zhi]`` around a centred rig."""
    return [
        -half_x - margin,
        half_x + margin,
        *depth_extent(half_y, margin, periodic_depth),
        z_low - margin,
        z_high + margin,
    ]


def depth_extent(half_depth: float, margin: float, periodic_depth: bool) -> tuple[float, float]:
    """The box's y bounds: the period itself when the depth is periodic, else the walls
    plus ``margin``."""
    clearance = 0.0 if periodic_depth else margin
    return (-half_depth - clearance, half_depth + clearance)


def wrapped_depth(frame: ParticleFrame, depth: float) -> ParticleFrame:
    """``frame`` with every y wrapped into the period ``[-depth/2, depth/2)``.

    The engine wraps positions only when it rebuilds its neighbour lists, so a dumped
    particle may sit up to half a skin beyond the periodic boundary.
    """
    positions = frame.positions.copy()
    positions[:, 1] = np.mod(positions[:, 1] + depth / 2, depth) - depth / 2
    return dataclasses.replace(frame, positions=positions)


def velocity_bound(height: float) -> float:
    """A speed no particle reaches in a rig of ``height`` unless the run is unstable."""
    return 10.0 * math.sqrt(2.0 * GRAVITY * height)


def require(condition: bool, field: str, message: str) -> None:
    """Raise a ConfigError on ``geometry.<field>`` unless ``condition`` holds."""
    if not condition:
        raise ConfigError(f"geometry.{field}: {message}", field=f"geometry.{field}")
