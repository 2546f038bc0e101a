"""Rotating-drum dynamic angle of repose (chapter Table 1.2).

A closed drum, its axis horizontal (along y), is part-filled, the bed settles, and the
drum turns at constant speed (an STL mesh rotated with ``fix move/mesh rotate``). After a
spin-up the free surface rolls at a steady dynamic angle; frames dumped during the
measuring turn are cut into axial slices and the surface angle is averaged over slices
and frames. The speed is set by the Froude number ``Fr = w^2 R / g``: the drum radius
scales with the particle size, so a fixed Fr keeps the flow regime. Outside the rolling
regime ``1e-4 < Fr < 1e-2`` the chapter advises against the test, and a warning says so.

A thin drum (a few particle diameters long, between flat frictional end walls that turn
with it) is the cheap, quasi-two-dimensional variant; its end walls raise the angle, so
compare it only with a lab drum of the same length.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

from pydantic import Field

from orchestrator.errors import ConfigError
from orchestrator.experiments.base import (
    Experiment,
    Geometry,
    Scene,
    across_warnings,
    free_fall_time,
    steps,
)
from orchestrator.experiments.meshes import closed_drum, stl_text
from orchestrator.experiments.sizing import (
    BED_PACKING,
    DRUM_INSERT_PACKING,
    clearance,
    solid_volume,
    velocity_bound,
)
from orchestrator.inputs.derived import GRAVITY
from orchestrator.io.dump import read_dump_frames
from orchestrator.io.series import read_series
from orchestrator.measures.drum import (
    angular_velocity_for_froude,
    dynamic_angle_of_repose,
    froude_number,
)

#: Chapter Table 1.2: the rolling regime in which the drum test should run.
ROLLING_REGIME = (1.0e-4, 1.0e-2)
MESH_FILE = "drum.stl"
FRAMES_FILE = "frames.dump"
COUNTS_FILE = "counts.txt"


class RotatingDrumGeometry(Geometry):
    particles: int = Field(2000, ge=100, description="particles inserted")
    fill_fraction: float = Field(
        0.3, gt=0.05, le=0.3, description="settled bed volume / drum volume"
    )
    diameter: float | None = Field(
        None, gt=0, description="m, inner diameter; default from particles, fill and length"
    )
    length: float | None = Field(
        None, gt=0, description="m, inner axial length; default 10 particle diameters"
    )
    froude: float = Field(3.0e-3, gt=0, le=0.5, description="w^2 R / g")
    spin_up_revolutions: float = Field(
        0.25, gt=0, le=5, description="turns before measuring (steady state)"
    )
    measure_revolutions: float = Field(0.25, gt=0, le=5, description="turns measured")
    frames: int = Field(8, ge=2, le=200, description="frames dumped while measuring")
    slices: int = Field(3, ge=1, le=20, description="axial slices per frame")


@dataclass(frozen=True)
class DrumDimensions:
    radius: float
    length: float
    angular_velocity: float

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.angular_velocity


def drum_dimensions(spec) -> DrumDimensions:
    """Drum radius, length and speed from the geometry block and the particle size."""
    g: RotatingDrumGeometry = spec.geometry
    d_max = 2.0 * spec.material.max_radius
    length = g.length if g.length is not None else 10.0 * d_max
    if g.diameter is None:
        solid = solid_volume(g.particles, spec.material)
        drum_volume = solid / (BED_PACKING * g.fill_fraction)
        radius = math.sqrt(drum_volume / (math.pi * length))
    else:
        radius = g.diameter / 2.0
    return DrumDimensions(radius, length, angular_velocity_for_froude(g.froude, radius))


class RotatingDrum(Experiment):
    kind = "rotating_drum"
    chapter = "§1.6.2 Calibration Tests, Table 1.2: rotating drum test (dynamic AoR)"
    version = 1
    template = "rotating_drum.in.j2"
    Geometry = RotatingDrumGeometry
    measures: ClassVar[dict[str, str]] = {
        "dynamic_aor_deg": "deg",
        "dynamic_aor_std_deg": "deg",
        "froude": "1",
        "rotation_speed_rpm": "1/min",
        "frames_measured": "1",
        "particles": "1",
        "particles_in_drum": "1",
    }

    def scene(self, spec, dt: float) -> Scene:
        g: RotatingDrumGeometry = spec.geometry
        r_max = spec.material.max_radius
        dims = drum_dimensions(spec)
        radius, length = dims.radius, dims.length
        fill_radius = radius - clearance(r_max)
        fill_length = length - 2 * clearance(r_max)
        if fill_radius <= 2 * r_max or fill_length <= 2 * r_max:
            raise ConfigError(
                f"geometry: a drum of diameter {2 * radius:.4g} m and length {length:.4g} m "
                f"cannot hold particles of radius {r_max:.4g} m; give at least 4 particle "
                "diameters in both",
                field="geometry.length" if fill_length <= 2 * r_max else "geometry.diameter",
            )
        solid = solid_volume(g.particles, spec.material)
        capacity = DRUM_INSERT_PACKING * math.pi * fill_radius**2 * fill_length
        if solid > capacity:
            raise ConfigError(
                f"geometry.particles: {g.particles} particles ({solid:.3g} m3 solid) do not fit "
                f"the drum's insertion volume at the reachable packing {DRUM_INSERT_PACKING} "
                f"(at most {capacity:.3g} m3); lower particles or fill_fraction, or give a "
                "larger diameter",
                field="geometry.particles",
            )
        warnings = across_warnings({"diameter": 2 * radius, "length": length}, 2 * r_max)
        froude = froude_warning(g.froude)
        warnings += [froude] if froude else []
        spin_up_time = g.spin_up_revolutions * dims.period
        measure_time = g.measure_revolutions * dims.period
        frame_steps = steps(measure_time / g.frames, dt)
        margin = 3.0 * r_max
        variables: dict[str, Any] = {
            "box": [
                -radius - margin,
                radius + margin,
                -length / 2 - margin,
                length / 2 + margin,
                -radius - margin,
                radius + margin,
            ],
            "skin": r_max,
            "mesh_file": MESH_FILE,
            "frames_file": FRAMES_FILE,
            "counts_file": COUNTS_FILE,
            "drum_radius": radius,
            "drum_length": length,
            "fill_radius": fill_radius,
            "fill_ylo": -fill_length / 2,
            "fill_yhi": fill_length / 2,
            "inside_radius": radius + r_max,
            "inside_ylo": -length / 2 - r_max,
            "inside_yhi": length / 2 + r_max,
            "particles": g.particles,
            "fill_min_steps": steps(2.0 * free_fall_time(2 * radius), dt),
            "period": dims.period,
            "angular_velocity": dims.angular_velocity,
            "froude": g.froude,
            "spin_up_steps": steps(spin_up_time, dt),
            "frame_steps": frame_steps,
            "measure_steps": frame_steps * g.frames,
            "velocity_bound": velocity_bound(2 * radius) + dims.angular_velocity * radius,
        }
        files = {MESH_FILE: stl_text(closed_drum(radius, length, segments=48), "drum")}
        return Scene(variables=variables, files=files, warnings=warnings)

    def read(self, run_dir: Path) -> dict[str, Any]:
        run_dir = Path(run_dir)
        return {
            "frames": read_dump_frames(run_dir / FRAMES_FILE),
            "counts": read_series(run_dir / COUNTS_FILE),
        }

    def evaluate(self, outputs: dict[str, Any], spec) -> dict[str, Any]:
        g: RotatingDrumGeometry = spec.geometry
        dims = drum_dimensions(spec)
        frames = outputs["frames"]
        angle = dynamic_angle_of_repose(frames, slices=g.slices)
        counts = outputs["counts"]
        return {
            "dynamic_aor_deg": angle.dynamic_aor_deg,
            "dynamic_aor_std_deg": angle.dynamic_aor_std_deg,
            "froude": froude_number(dims.angular_velocity, dims.radius, GRAVITY),
            "rotation_speed_rpm": dims.angular_velocity * 60.0 / (2.0 * math.pi),
            "frames_measured": len(angle.frame_angles_deg),
            "particles": len(frames[-1]),
            "particles_in_drum": int(counts["inside"][-1]),
        }


def froude_warning(froude: float) -> str | None:
    """A warning outside the rolling regime of chapter Table 1.2."""
    low, high = ROLLING_REGIME
    if low < froude < high:
        return None
    regime = "slumping" if froude <= low else "cascading or cataracting"
    return (
        f"geometry.froude: Fr = {froude:.3g} is outside the rolling regime "
        f"{low:g} < Fr < {high:g} (chapter Table 1.2); the bed is {regime}, "
        "and its surface angle is no calibrated dynamic angle of repose"
    )
