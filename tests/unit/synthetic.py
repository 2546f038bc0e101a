"""Synthetic outputs of known answer, one builder per experiment kind.

The contract test feeds ``synthetic_outputs_<kind>(spec)`` to the experiment's
``evaluate``; measure tests use the shape builders directly.
"""

from __future__ import annotations

import numpy as np

from orchestrator.io.frame import ParticleFrame

# The box flow rigs' builders live in their own module.
from tests.unit.synthetic_flow import (
    synthetic_outputs_discharge as synthetic_outputs_discharge,
)
from tests.unit.synthetic_flow import (
    synthetic_outputs_draw_down as synthetic_outputs_draw_down,
)
from tests.unit.synthetic_flow import (
    synthetic_outputs_shear_box as synthetic_outputs_shear_box,
)


def cone_heap(
    angle_deg: float,
    *,
    radius: float = 0.0025,
    height: float = 0.05,
    interior: int = 20000,
    surface: int = 4000,
    noise: float = 0.2,
    seed: int = 3,
) -> ParticleFrame:
    """Spheres filling a cone of slope ``angle_deg`` on the floor z = 0, with a surface
    layer whose heights scatter by ``noise`` particle radii."""
    rng = np.random.default_rng(seed)
    slope = np.tan(np.radians(angle_deg))
    base = height / slope

    def disk(n):
        rho = base * np.sqrt(rng.random(n))
        theta = 2 * np.pi * rng.random(n)
        return rho, theta

    rho_i, th_i = disk(interior)
    ceiling = np.maximum(height - rho_i * slope - radius, 0.0)
    z_i = rng.random(interior) * ceiling
    rho_s, th_s = disk(surface)
    z_s = np.maximum(height - rho_s * slope - radius, 0.0) + rng.normal(0, noise * radius, surface)
    rho = np.r_[rho_i, rho_s]
    theta = np.r_[th_i, th_s]
    z = np.maximum(np.r_[z_i, z_s], 0.0) + radius
    positions = np.column_stack([rho * np.cos(theta), rho * np.sin(theta), z])
    return ParticleFrame.from_arrays(positions, radius)


def flat_layer(radius: float = 0.0025, n_side: int = 20, seed: int = 5) -> ParticleFrame:
    """One layer of spheres on the floor: what spheres without rolling friction leave."""
    rng = np.random.default_rng(seed)
    grid = np.arange(n_side) * 2.05 * radius
    x, y = np.meshgrid(grid, grid)
    positions = np.column_stack(
        [x.ravel() + rng.normal(0, 0.05 * radius, x.size), y.ravel(), np.full(x.size, radius)]
    )
    return ParticleFrame.from_arrays(positions, radius)


def synthetic_outputs_lifting_cylinder(spec) -> ParticleFrame:
    return cone_heap(30.0, radius=spec.material.max_radius)


def cubic_lattice(radius: float, counts: tuple[int, int, int], origin=(0.0, 0.0, 0.0), **extra):
    """Spheres touching on a simple cubic lattice (solid fraction pi/6), the first one's
    lower corner at ``origin``."""
    axes = [origin[k] + radius + 2.0 * radius * np.arange(counts[k]) for k in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    return ParticleFrame.from_arrays(grid, radius, **extra)


def synthetic_outputs_bulk_density(spec) -> dict[str, ParticleFrame]:
    """A cubic lattice that fills the container exactly, poured 3 layers above the rim."""
    from orchestrator.experiments.bulk_density import rig

    r = rig(spec)
    radius = spec.material.max_radius
    across = round(r.width / (2 * radius))
    layers = round(r.height / (2 * radius))
    origin = (-r.width / 2, -r.width / 2, 0.0)
    filled = cubic_lattice(radius, (across, across, layers + 3), origin)
    final = cubic_lattice(radius, (across, across, layers), origin)
    return {"filled": filled, "final": final}


def impact_series(
    restitution: float,
    *,
    drop: float = 0.05,
    gravity: float = 9.81,
    contact_time: float = 8e-4,
    interval: float = 5e-5,
    after: float = 0.01,
) -> dict[str, np.ndarray]:
    """Gap and normal velocity of a particle falling ``drop`` onto a wall (``gravity`` 0:
    approaching at sqrt(2 g drop) without gravity) and leaving after ``contact_time`` at
    ``restitution`` times the impact speed, sampled every ``interval``."""
    impact = np.sqrt(2 * 9.81 * drop)
    t_touch = np.sqrt(2 * drop / gravity) if gravity > 0 else drop / impact
    t_leave = t_touch + contact_time
    rebound = restitution * impact
    time = np.arange(0.0, t_leave + after, interval)
    before, during = time < t_touch, (time >= t_touch) & (time < t_leave)
    after_mask = time >= t_leave
    gap = np.empty_like(time)
    velocity = np.empty_like(time)
    if gravity > 0:
        gap[before] = drop - 0.5 * gravity * time[before] ** 2
    else:
        gap[before] = drop - impact * time[before]
    velocity[before] = -impact + gravity * (t_touch - time[before])
    phase = (time[during] - t_touch) / contact_time
    gap[during] = -1e-5 * np.sin(np.pi * phase)
    velocity[during] = -impact + (impact + rebound) * phase
    s = time[after_mask] - t_leave
    gap[after_mask] = rebound * s - 0.5 * gravity * s**2
    velocity[after_mask] = rebound - gravity * s
    return {"time": time, "gap": gap, "velocity": velocity}


def synthetic_outputs_drop_test(spec) -> dict[str, np.ndarray]:
    if spec.geometry.target == "wall":
        return impact_series(spec.contact.wall_restitution_value)
    return impact_series(spec.contact.restitution, gravity=0.0)


def tilt_series(
    onset_deg: float,
    *,
    rate_deg_s: float = 5.0,
    sample_deg: float = 0.05,
    creep: float = 1e-7,
    gravity: float = 9.81,
    end_deg: float | None = None,
) -> dict[str, np.ndarray]:
    """Displacement of a body on a plane tilted at ``rate_deg_s`` that slides from
    ``onset_deg`` on (``g (theta - theta_c)^3 / (6 omega^2 cos theta_c)``), with an
    elastic creep that grows to ``creep`` m at the onset."""
    end = onset_deg + 3.0 if end_deg is None else end_deg
    tilt = np.arange(0.0, end, sample_deg)
    omega = np.radians(rate_deg_s)
    excess = np.radians(np.clip(tilt - onset_deg, 0.0, None))
    slide = gravity * excess**3 / (6 * omega**2 * np.cos(np.radians(onset_deg)))
    displacement = creep * np.minimum(tilt / onset_deg, 1.0) + slide
    velocity = np.gradient(displacement, tilt / rate_deg_s)
    return {"tilt": tilt, "displacement": displacement, "velocity": velocity}


def synthetic_outputs_inclined_wall(spec) -> dict[str, np.ndarray]:
    return tilt_series(np.degrees(np.arctan(spec.contact.wall_sliding_friction)))


def compression_series(
    loading_modulus: float,
    unloading_modulus: float,
    *,
    peak_stress: float,
    area: float,
    bed_height: float,
    samples: int = 200,
) -> dict[str, np.ndarray]:
    """A piston curve straight on both branches: loading at ``loading_modulus`` to
    ``peak_stress``, unloading at ``unloading_modulus`` down to zero stress."""
    peak_strain = peak_stress / loading_modulus
    residual = peak_strain - peak_stress / unloading_modulus
    up = np.linspace(0.0, peak_strain, samples)
    down = np.linspace(peak_strain, residual, samples // 2)
    strain = np.r_[up, down]
    stress = np.r_[loading_modulus * up, peak_stress - unloading_modulus * (peak_strain - down)]
    phase = np.r_[np.ones(len(up)), -np.ones(len(down))]
    return {
        "travel": strain * bed_height,
        "force": stress * area,
        "phase": phase,
        "bed_height": np.full(len(strain), bed_height),
    }


def synthetic_outputs_confined_compression(spec) -> dict[str, np.ndarray]:
    g = spec.geometry
    radius = g.diameter_diameters * spec.material.max_radius
    return compression_series(
        2e5, 6e5, peak_stress=g.max_stress, area=np.pi * radius**2, bed_height=0.05
    )


def drum_bed(
    angle_deg: float,
    *,
    drum_radius: float = 0.04,
    length: float = 0.035,
    radius: float = 0.0025,
    level: float = -0.3,
    points: int = 20000,
    seed: int = 7,
) -> ParticleFrame:
    """A bed in a drum (axis y, centre at the origin) whose free surface is a straight
    chord tilted by ``angle_deg``, rising towards -x, ``level`` drum radii from the centre.
    Particle tops reach the chord but never cross it or the drum wall."""
    rng = np.random.default_rng(seed)
    inner = drum_radius - radius
    rho = inner * np.sqrt(rng.random(points))
    theta = 2 * np.pi * rng.random(points)
    x, z = rho * np.cos(theta), rho * np.sin(theta)
    tilt = np.radians(angle_deg)
    # height above the chord, measured perpendicular to it
    normal = x * np.sin(tilt) + z * np.cos(tilt)
    keep = normal + radius * np.cos(tilt) <= level * drum_radius
    y = rng.uniform(-length / 2 + radius, length / 2 - radius, points)
    positions = np.column_stack([x[keep], y[keep], z[keep]])
    mass = 4.0 / 3.0 * np.pi * radius**3 * 2500.0
    return ParticleFrame.from_arrays(positions, radius, masses=np.full(len(positions), mass))


def synthetic_outputs_rotating_drum(spec) -> dict:
    """Six frames of a bed at 35 deg in the spec's drum, and a constant particle count."""
    from orchestrator.experiments.rotating_drum import drum_dimensions

    dims = drum_dimensions(spec)
    frames = [
        drum_bed(
            35.0,
            drum_radius=dims.radius,
            length=dims.length,
            radius=spec.material.max_radius,
            seed=seed,
        )
        for seed in range(6)
    ]
    n = len(frames[-1])
    time = np.linspace(0.0, 1.0, 11)
    counts = {"time": time, "atoms": np.full(11, n), "inside": np.full(11, n)}
    return {"frames": frames, "counts": counts}


def with_masses(frame: ParticleFrame, density: float = 2500.0) -> ParticleFrame:
    """The frame with solid-sphere masses of ``density``."""
    masses = 4.0 / 3.0 * np.pi * frame.radii**3 * density
    return ParticleFrame.from_arrays(frame.positions, frame.radii, masses=masses)


def linear_drain(mass: float, rate: float, *, interval: float = 0.005, after: float = 0.3):
    """A container of ``mass`` (kg) emptying at a constant ``rate`` (kg/s) from time 0,
    sampled every ``interval`` until ``after`` s past empty: (elapsed, mass left)."""
    elapsed = np.arange(interval, mass / rate + after, interval)
    return elapsed, np.clip(mass - rate * elapsed, 0.0, None)


def synthetic_outputs_funnel(spec):
    """A 25 deg heap on the floor under the spec's funnel, which emptied at 0.3 kg/s."""
    from orchestrator.experiments.funnel import layout
    from orchestrator.experiments.sizing import FrameSeries

    lay = layout(spec)
    heap = with_masses(cone_heap(25.0, radius=spec.material.max_radius, height=0.6 * lay.outlet_z))
    total = float(heap.masses.sum())
    elapsed, left = linear_drain(total, 0.3)
    series = {
        "elapsed": elapsed,
        "mass_funnel": left,
        "mass_total": np.full(len(elapsed), total),
        "n_funnel": np.round(left / heap.masses[0]),
        "n_floor": len(heap) - np.round(left / heap.masses[0]),
    }
    return FrameSeries(heap, series)


def heap_photo(
    left_deg: float,
    right_deg: float,
    *,
    width: int = 900,
    height: int = 420,
    base_px: int = 60,
    rounded_px: int = 0,
    bumpy_px: float = 0.0,
    clutter: bool = True,
    blur: int = 5,
    noise: float = 6.0,
    seed: int = 4,
) -> np.ndarray:
    """A grey side-view 'photo' of a heap with known flank angles: dark heap on a light,
    uneven background with clutter, blurred and noisy. ``rounded_px`` rounds the crest."""
    import cv2

    rng = np.random.default_rng(seed)
    floor = height - base_px
    gradient = np.linspace(200, 240, width)[None, :].repeat(height, axis=0)
    image = gradient.astype(np.float64)
    apex_x, apex_h = width * 0.5, floor * 0.6
    left_x = apex_x - apex_h / np.tan(np.radians(left_deg))
    right_x = apex_x + apex_h / np.tan(np.radians(right_deg))
    # flanks as many points with bumps of a few pixels: a mound of grains, not a ruler
    t = np.linspace(0.0, 1.0, 60)[1:-1]
    bumps = rng.normal(0.0, bumpy_px, (2, len(t))) if bumpy_px else np.zeros((2, len(t)))
    left_edge = np.column_stack([left_x + t * (apex_x - left_x), floor - t * apex_h + bumps[0]])
    right_edge = np.column_stack(
        [apex_x + t * (right_x - apex_x), floor - apex_h + t * apex_h + bumps[1]]
    )
    polygon = np.vstack(
        [[left_x, floor], left_edge, [apex_x, floor - apex_h], right_edge, [right_x, floor]]
    ).astype(np.int32)
    canvas = np.zeros((height, width), dtype=np.uint8)
    cv2.fillPoly(canvas, [polygon], 255)
    if rounded_px:
        cv2.circle(canvas, (int(apex_x), int(floor - apex_h)), rounded_px, 0, -1)
        cv2.circle(
            canvas, (int(apex_x), int(floor - apex_h + rounded_px * 0.9)), rounded_px, 255, -1
        )
    canvas[floor:, :] = 255  # the table the heap stands on, in the heap's colour
    image[canvas > 0] = 60
    if clutter:
        for _ in range(6):
            cx, cy = int(rng.uniform(20, width - 20)), int(rng.uniform(10, 60))
            cv2.circle(image, (cx, cy), int(rng.uniform(4, 12)), 70, -1)
    image += rng.normal(0, noise, image.shape)
    image = np.clip(image, 0, 255).astype(np.uint8)
    if blur:
        image = cv2.GaussianBlur(image, (blur | 1, blur | 1), 0)
    return image


def shear_curve(
    peak: float,
    residual: float,
    normal: float,
    *,
    peak_at: float = 0.003,
    travel: float = 0.0075,
    rise: float = 2e-4,
    samples: int = 300,
    noise: float = 0.0,
    seed: int = 9,
) -> dict[str, np.ndarray]:
    """Shear stress rising linearly to ``peak`` at ``peak_at`` then falling linearly to
    ``residual`` at ``peak_at + travel / 4`` and staying there, at a constant normal
    stress; the lid rises linearly by ``rise``."""
    s = np.linspace(0.0, travel, samples)
    fall_end = peak_at + travel / 4
    tau = np.where(
        s <= peak_at,
        peak * s / peak_at,
        np.where(
            s <= fall_end, peak + (residual - peak) * (s - peak_at) / (fall_end - peak_at), residual
        ),
    )
    tau = tau + noise * np.random.default_rng(seed).standard_normal(samples)
    return {
        "shear": s,
        "tau": tau,
        "normal": np.full(samples, normal),
        "lid": 0.04 + rise * s / travel,
    }


def synthetic_outputs_direct_shear(spec) -> dict[str, np.ndarray]:
    """Cells on the line tau = c + sigma tan(phi) (30 deg, 100 Pa), residual 80 %."""
    slope = np.tan(np.radians(30.0))
    out: dict[str, np.ndarray] = {}
    for k, sigma in enumerate(spec.geometry.normal_stresses, start=1):
        peak = 100.0 + sigma * slope
        curve = shear_curve(peak, 0.8 * peak, sigma)
        out["shear"] = curve["shear"]
        out |= {f"tau_{k}": curve["tau"], f"normal_{k}": curve["normal"], f"lid_{k}": curve["lid"]}
    return out


def penetration_series(gradient: float, *, depth: float = 0.03, samples: int = 300):
    """A rod force growing linearly with depth, ``gradient`` N/m, from zero at the surface."""
    d = np.linspace(0.0, depth, samples)
    return {"depth": d, "force": gradient * d}


def synthetic_outputs_penetration(spec) -> dict[str, np.ndarray]:
    g = spec.geometry
    bed_height = g.fill_aspect * g.diameter_diameters * 2.0 * spec.material.max_radius
    return penetration_series(60.0, depth=g.depth_fraction * bed_height)


def crater_bed(
    angle_deg: float,
    *,
    wall_radius: float = 0.05,
    orifice_radius: float = 0.02,
    fill_height: float = 0.06,
    radius: float = 0.0025,
    wall_column: bool = True,
    points: int = 30000,
    noise: float = 0.2,
    seed: int = 11,
) -> ParticleFrame:
    """What a drained cylinder holds: a layer on the base from the orifice edge rising at
    ``angle_deg`` towards the wall (tops on the line, scattered by ``noise`` particle
    radii), capped at ``fill_height``, plus
    (``wall_column``) a one-particle layer standing against the wall up to the fill
    height, as wall friction leaves it in the engine."""
    rng = np.random.default_rng(seed)
    slope = np.tan(np.radians(angle_deg))
    d = 2 * radius

    def surface(rho):
        return np.minimum(d + (rho - orifice_radius - radius) * slope, fill_height)

    rho = rng.uniform(orifice_radius + radius, wall_radius - radius, points)
    theta = rng.uniform(0, 2 * np.pi, points)
    surface_layer = rng.random(points) < 0.5
    z = np.where(
        surface_layer,
        surface(rho) - radius + rng.normal(0.0, noise * radius, points),
        radius + rng.random(points) * np.maximum(surface(rho) - 2 * radius, 0.0),
    )
    parts = [np.column_stack([rho * np.cos(theta), rho * np.sin(theta), z])]
    if wall_column:
        ring = np.arange(0, 2 * np.pi, d / wall_radius)
        heights = np.arange(radius, fill_height - radius, d)
        phi, h = np.meshgrid(ring, heights)
        r_col = wall_radius - radius
        column = [r_col * np.cos(phi.ravel()), r_col * np.sin(phi.ravel()), h.ravel()]
        parts.append(np.column_stack(column))
    return with_masses(ParticleFrame.from_arrays(np.concatenate(parts), radius))


def synthetic_outputs_cone(spec):
    """A 40 deg crater in the spec's cylinder; 60 % of the particles were deleted."""
    from orchestrator.experiments.cone import layout
    from orchestrator.experiments.sizing import FrameSeries

    lay = layout(spec)
    frame = crater_bed(
        40.0,
        wall_radius=lay.wall_radius,
        orifice_radius=lay.orifice_radius,
        fill_height=lay.fill_height,
        radius=spec.material.max_radius,
    )
    deleted = round(1.5 * len(frame))
    elapsed = np.arange(1, 101) * 0.01
    passed = np.minimum(elapsed / 0.5, 1.0)
    series = {
        "elapsed": elapsed,
        "mass_cylinder": frame.masses.sum() * (1 + 1.5 * (1 - passed)),
        "n_cylinder": np.round(len(frame) + deleted * (1 - passed)),
        "n_falling": np.zeros(100),
        "n_sink": np.zeros(100),
        "deleted": np.round(deleted * passed),
    }
    return FrameSeries(frame, series)
