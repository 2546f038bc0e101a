"""Synthetic outputs of known answer, one builder per experiment kind.

The contract test feeds ``synthetic_outputs_<kind>(spec)`` to the experiment's
``evaluate``; measure tests use the shape builders directly.
"""

from __future__ import annotations

import numpy as np

from orchestrator.io.frame import ParticleFrame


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
