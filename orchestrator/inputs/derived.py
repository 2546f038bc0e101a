"""Quantities derived from the inputs alone: time step, particle volumes, scaled sizes.

Pure functions of Material and Fidelity (SI units); the deck and the experiments use them.
"""

from __future__ import annotations

import math

from orchestrator.errors import ConfigError
from orchestrator.inputs.fidelity import Fidelity, ParticleScale
from orchestrator.inputs.material import Material
from orchestrator.inputs.psd import mean_volume, scale_sizes

GRAVITY = 9.81


def rayleigh_time(radius: float, density: float, youngs_modulus: float, poisson: float) -> float:
    """Rayleigh time of a sphere, ``pi r sqrt(rho/G) / (0.1631 nu + 0.8766)``, in s."""
    shear_modulus = youngs_modulus / (2.0 * (1.0 + poisson))
    return math.pi * radius * math.sqrt(density / shear_modulus) / (0.1631 * poisson + 0.8766)


def timestep(material: Material, fidelity: Fidelity) -> float:
    """The time step as a fraction of the smallest particle's Rayleigh time.

    A fraction above ``max_timestep_fraction`` is refused: LIGGGHTS then silently loses
    particles and still exits 0 (DESIGN.md, engine facts).
    """
    if fidelity.timestep_fraction > fidelity.max_timestep_fraction:
        raise ConfigError(
            f"fidelity.timestep_fraction: {fidelity.timestep_fraction:g} of the Rayleigh time "
            f"exceeds the safe maximum {fidelity.max_timestep_fraction:g} "
            "(fidelity.max_timestep_fraction); choose a smaller fraction",
            field="fidelity.timestep_fraction",
        )
    t_r = rayleigh_time(
        material.min_radius, material.density, material.youngs_modulus, material.poisson_ratio
    )
    return fidelity.timestep_fraction * t_r


def particle_volume(radius: float) -> float:
    return 4.0 / 3.0 * math.pi * radius**3


def particle_volume_of(material: Material, radius: float) -> float:
    """Solid volume of one particle of ``material``'s shape in the size class ``radius``.

    A sphere's volume, or the volume of the union of a clump's spheres (overlaps once).
    """
    clump = material.clump
    return particle_volume(radius) if clump is None else clump.volume * radius**3


def mean_particle_volume(material: Material) -> float:
    """Mean solid volume per particle (sphere or clump) of the size distribution."""
    classes = material.size_classes
    volumes = [particle_volume_of(material, c.radius) for c in classes]
    return mean_volume(volumes, [c.fraction for c in classes], material.size_basis)


def scaled_material(material: Material, scale: ParticleScale) -> Material:
    """``material`` with ``fidelity.particle_scale`` applied to its size classes."""
    classes = material.size_classes
    sizes = scale_sizes(
        [c.radius for c in classes],
        [c.fraction for c in classes],
        [particle_volume_of(material, c.radius) for c in classes],
        material.size_basis,
        scale.method,
        scale.factor,
        scale.cut_radius,
    )
    if material.size_distribution is None:
        sizing = {"radius": sizes.radii[0]}
    else:
        pairs = zip(sizes.radii, sizes.fractions, strict=True)
        sizing = {"size_distribution": [{"radius": r, "fraction": f} for r, f in pairs]}
    kept = material.model_dump(exclude={"radius", "size_distribution"})
    return type(material).model_validate({**kept, **sizing})
