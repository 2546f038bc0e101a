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
