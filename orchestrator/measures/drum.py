"""Dynamic angle of repose of the free surface in a rotating drum.

Implements the drum measure of chapter Table 1.2 with the rule of §1.6.1: the angle is
taken on the straight part of the free surface, on several cross sections, and averaged;
in a drum the cross sections are slices along the rotation axis, and the average runs
over several frames in the steady state, because the rolling surface fluctuates from
avalanche to avalanche. In each slice the surface is the highest particle top of every
horizontal bin; a straight line is fitted to the central part of the chord, leaving out
``edge_fraction`` of the bed's width at each end, where the surface bends at the wall.

The drum axis is ``y`` and gravity points along ``-z`` (a side view x-z looks at the
cross-section).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from orchestrator.errors import MeasureError
from orchestrator.io.frame import ParticleFrame

# One surface-profile algorithm for heaps, ridges and drum beds alike.
from orchestrator.measures.aor import _surface_profile as surface_profile

MIN_PARTICLES = 30
#: Surface bins a slice needs on its fitted part to give an angle.
MIN_SURFACE_POINTS = 4


@dataclass(frozen=True)
class DynamicAngle:
    dynamic_aor_deg: float
    dynamic_aor_std_deg: float
    #: slice-averaged angle of every frame, in frame order
    frame_angles_deg: tuple[float, ...]
    #: one row per frame, one column per slice (nan where a slice had too few points)
    sample_angles_deg: np.ndarray


def surface_angle(
    positions: np.ndarray,
    radii: np.ndarray,
    bin_width: float,
    edge_fraction: float,
) -> float | None:
    """The angle (deg) of the straight central part of one slice's free surface.

    ``positions`` are (n, 3) with x horizontal and z up. The surface is the highest
    particle top of every x bin; returns None when fewer than MIN_SURFACE_POINTS bins
    remain after cutting ``edge_fraction`` of the bed width at each end.
    """
    x, z = positions[:, 0], positions[:, 2] + radii
    if len(x) == 0:
        return None
    lo, hi = float(x.min()), float(x.max())
    cut = edge_fraction * (hi - lo)
    offset, top = surface_profile(x - lo, z, bin_width)
    keep = (offset >= cut) & (offset <= hi - lo - cut)
    if np.count_nonzero(keep) < MIN_SURFACE_POINTS:
        return None
    gradient = np.polyfit(offset[keep], top[keep], 1)[0]
    return math.degrees(math.atan(abs(gradient)))


def dynamic_angle_of_repose(
    frames: Sequence[ParticleFrame],
    *,
    slices: int = 3,
    bin_width: float | None = None,
    edge_fraction: float = 0.2,
) -> DynamicAngle:
    """Mean and spread of the free-surface angle over ``slices`` axial slices and frames.

    ``bin_width`` defaults to one median particle diameter. The spread is the standard
    deviation over every (frame, slice) sample, so it holds both the avalanche-to-
    avalanche fluctuation and the difference between the slices at the end walls and in
    the middle.
    """
    if not frames:
        raise MeasureError("the dynamic angle needs at least one frame, got none")
    if slices < 1:
        raise MeasureError(f"slices must be >= 1, got {slices}")
    if not 0 <= edge_fraction < 0.5:
        raise MeasureError(f"edge_fraction must be in [0, 0.5), got {edge_fraction}")
    samples = np.full((len(frames), slices), np.nan)
    for k, frame in enumerate(frames):
        if len(frame) < MIN_PARTICLES:
            raise MeasureError(
                f"the dynamic angle needs at least {MIN_PARTICLES} particles, "
                f"frame {k} has {len(frame)}"
            )
        width = 2.0 * float(np.median(frame.radii)) if bin_width is None else bin_width
        y = frame.positions[:, 1]
        edges = np.linspace(y.min(), y.max(), slices + 1)
        index = np.clip(np.searchsorted(edges, y, side="right") - 1, 0, slices - 1)
        for s in range(slices):
            inside = index == s
            angle = surface_angle(
                frame.positions[inside], frame.radii[inside], width, edge_fraction
            )
            if angle is not None:
                samples[k, s] = angle
    valid = samples[np.isfinite(samples)]
    if len(valid) == 0:
        raise MeasureError(
            "no slice of any frame has a free surface long enough to fit; "
            "the bed is too small for its bins"
        )
    frame_means = tuple(float(np.nanmean(row)) for row in samples if np.isfinite(row).any())
    return DynamicAngle(
        dynamic_aor_deg=float(valid.mean()),
        dynamic_aor_std_deg=float(valid.std(ddof=1)) if len(valid) > 1 else 0.0,
        frame_angles_deg=frame_means,
        sample_angles_deg=samples,
    )


def froude_number(angular_velocity: float, radius: float, gravity: float = 9.81) -> float:
    """``Fr = w^2 R / g`` (chapter Table 1.2): the ratio of centripetal to gravity."""
    return angular_velocity**2 * radius / gravity


def angular_velocity_for_froude(froude: float, radius: float, gravity: float = 9.81) -> float:
    """The rotation speed (rad/s) at which a drum of ``radius`` runs at ``froude``."""
    return math.sqrt(froude * gravity / radius)
