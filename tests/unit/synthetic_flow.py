"""Synthetic outputs of known answer for the box flow rigs (draw-down, shear box, discharge).

A slab bed is a set of spheres filling the space under a known surface ``z = f(x)``
over a box footprint, with a surface layer whose heights scatter by ``noise`` particle
radii; its slope angles are known exactly.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from orchestrator.experiments.sizing import FrameSeries
from orchestrator.io.frame import ParticleFrame
from tests.unit.specs import experiment_spec


def rig_spec(kind: str, radius: float | None = None, **geometry):
    """The spec of ``kind`` at ``geometry`` for 2.5 mm spheres, or spheres of ``radius``."""
    spec = experiment_spec(kind, **geometry)
    if radius is None:
        return spec
    return replace(spec, material=spec.material.model_copy(update={"radius": radius}))


def slab_bed(
    surface: Callable[[np.ndarray], np.ndarray],
    x_range: tuple[float, float],
    y_range: tuple[float, float],
    base_z: float = 0.0,
    *,
    radius: float = 0.0025,
    density: float = 2500.0,
    surface_cover: float = 3.0,
    noise: float = 0.2,
    seed: int = 7,
) -> ParticleFrame:
    """Spheres under the surface ``z = base_z + surface(x)`` (heights of particle tops).

    The interior is filled at a solid fraction of 0.3; the surface layer holds
    ``surface_cover`` particles per particle cross-section of footprint.
    """
    rng = np.random.default_rng(seed)
    (x0, x1), (y0, y1) = x_range, y_range
    probe = np.linspace(x0, x1, 512)
    side_area = float(np.trapezoid(surface(probe), probe))
    volume = 4.0 / 3.0 * np.pi * radius**3
    n_interior = int(0.3 * side_area * (y1 - y0) / volume)
    n_surface = int(surface_cover * (x1 - x0) * (y1 - y0) / (np.pi * radius**2))

    x_i = rng.uniform(x0, x1, n_interior)
    z_i = rng.random(n_interior) * np.maximum(surface(x_i) - 2 * radius, 0.0)
    x_s = rng.uniform(x0, x1, n_surface)
    z_s = surface(x_s) - 2 * radius + rng.normal(0, noise * radius, n_surface)
    x = np.r_[x_i, x_s]
    z = np.r_[z_i, z_s]
    keep = (surface(x) >= 2 * radius) & (z >= 0.0)
    n = int(keep.sum())
    positions = np.column_stack([x[keep], rng.uniform(y0 + radius, y1 - radius, n), z[keep]])
    positions[:, 2] += base_z + radius
    return ParticleFrame.from_arrays(positions, radius, masses=np.full(n, density * volume))


def ridge_surface(angle_deg: float, crest_x: float, height: float):
    """A ridge of slope ``angle_deg`` with its crest at ``crest_x``, ``height`` high."""
    slope = np.tan(np.radians(angle_deg))
    return lambda x: np.maximum(height - slope * np.abs(np.asarray(x) - crest_x), 0.0)


def wedge_surface(angle_deg: float, toe_x: float, back_x: float, fill_height: float):
    """A failure surface rising at ``angle_deg`` from ``toe_x`` towards ``back_x``, cut
    off by the flat fill surface at ``fill_height``; nothing beyond the toe."""
    slope = np.tan(np.radians(angle_deg))
    sign = 1.0 if back_x > toe_x else -1.0

    def surface(x):
        run = sign * (np.asarray(x) - toe_x)
        return np.where(run >= 0, np.minimum(slope * run, fill_height), 0.0)

    return surface


def merged(*frames: ParticleFrame) -> ParticleFrame:
    """One frame holding the particles of all ``frames``."""
    positions = np.concatenate([f.positions for f in frames])
    return ParticleFrame.from_arrays(
        positions,
        np.concatenate([f.radii for f in frames]),
        masses=np.concatenate([f.masses for f in frames]),
    )


def discharge_series(
    rate: float, total: float, *, tail: float = 0.05, dt: float = 0.005, start: float = 0.02
) -> tuple[np.ndarray, np.ndarray]:
    """Mass passed through an opening: nothing for ``start`` s, then a steady ``rate``
    (kg/s) up to ``1 - tail`` of ``total``, then a slowing trickle (exponential) to it."""
    steady_end = start + (1 - tail) * total / rate
    trickle = tail * total / rate
    time = np.arange(0.0, steady_end + 12 * trickle, dt)
    mass = np.where(
        time < steady_end,
        rate * np.clip(time - start, 0.0, None),
        (1 - tail) * total + tail * total * (1 - np.exp(-(time - steady_end) / trickle)),
    )
    return time, mass


def synthetic_outputs_draw_down(spec) -> FrameSeries:
    """Upper wedges at 45 deg beside the slot, a 30 deg ridge in the lower box."""
    from orchestrator.experiments.draw_down import layout

    lay = layout(spec)
    r = spec.material.max_radius
    half_w, half_slot, y = lay.width / 2, lay.opening_width / 2, (-lay.depth / 2, lay.depth / 2)
    wedges = [
        slab_bed(
            wedge_surface(45.0, toe, back, lay.fill_height),
            (min(toe, back), max(toe, back)),
            y,
            lay.plate_z,
            radius=r,
            seed=seed,
        )
        for toe, back, seed in ((-half_slot, -half_w, 1), (half_slot, half_w, 2))
    ]
    heap = slab_bed(
        ridge_surface(30.0, 0.0, 0.6 * lay.plate_z), (-half_w, half_w), y, 0.0, radius=r, seed=3
    )
    frame = merged(*wedges, heap)
    time, passed = discharge_series(0.5, float(heap.masses.sum()))
    total = float(frame.masses.sum())
    return FrameSeries(frame, {"elapsed": time, "mass_upper": total - passed, "mass_lower": passed})


def synthetic_outputs_shear_box(spec):
    """A 50 deg failure surface rising from the gate to the back wall, 40 particles deleted."""
    from orchestrator.experiments.shear_box import ShearBoxOutputs, layout

    lay = layout(spec)
    y = (-lay.depth / 2, lay.depth / 2)
    surface = wedge_surface(50.0, lay.length, 0.0, lay.fill_height)
    frame = slab_bed(surface, (0.0, lay.length), y, 0.0, radius=spec.material.max_radius)
    remaining = float(frame.masses.sum())
    time, left = discharge_series(0.5, remaining)
    series = {"elapsed": time, "mass_box": 2 * remaining - left, "deleted_mass": left}
    tally = {"deleted": np.array([40.0]), "deleted_mass": np.array([left[-1]])}
    return ShearBoxOutputs(frame, series, tally)


def packed_box(x_range, y_range, z_range, *, radius=0.0025, density=2500.0, seed=9):
    """Spheres on a jittered cubic lattice of spacing 2.2 r: solid fraction
    ``LATTICE_PACKING`` (they do not touch, so no volume is counted twice)."""
    rng = np.random.default_rng(seed)
    step = 2.2 * radius
    axes = [
        np.arange(lo + step / 2, hi - step / 2 + 1e-12, step)
        for lo, hi in (x_range, y_range, z_range)
    ]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    grid += rng.uniform(-0.05 * radius, 0.05 * radius, grid.shape)
    mass = density * 4.0 / 3.0 * np.pi * radius**3
    return ParticleFrame.from_arrays(grid, radius, masses=np.full(len(grid), mass))


LATTICE_PACKING = 4.0 / 3.0 * np.pi / 2.2**3


def synthetic_outputs_discharge(spec):
    """A cubic-packed bed at opening; dead-zone wedges of 35 deg left in the corners; a
    steady 0.2 kg/s discharge."""
    from orchestrator.experiments.discharge import DischargeOutputs, layout

    lay = layout(spec)
    r = spec.material.max_radius
    half = lay.bin_width / 2
    across = (-half, half)
    opened = packed_box(
        across, across, (0.0, lay.fill_height), radius=r, density=spec.material.density
    )
    toe = lay.orifice_diameter / 2 + 2 * r
    dead = [
        slab_bed(
            wedge_surface(35.0, sign * toe, sign * half, lay.fill_height),
            tuple(sorted((sign * toe, sign * half))),
            across,
            radius=r,
            seed=seed,
        )
        for sign, seed in ((-1, 1), (1, 2))
    ]
    frame = merged(*dead)
    initial = float(opened.masses.sum())
    time, passed = discharge_series(0.2, initial - float(frame.masses.sum()))
    series = {"elapsed": time, "mass_bin": initial - passed, "deleted_mass": passed}
    tally = {
        "deleted": np.array([len(opened) - len(frame)], dtype=float),
        "deleted_mass": passed[-1:],
    }
    return DischargeOutputs(opened, frame, series, tally)
