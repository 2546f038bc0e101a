"""Particle size distributions and their scaling (chapter §1.5.2).

A discrete distribution is a list of size classes, each a radius and a fraction of the
mass or of the number of particles (``basis``). Scaling reduces the particle count of a
scene: exact scaling multiplies every size by a factor (the scene is a geometrically
similar model, the rig grows with the particles), coarse graining does the same to the
particles with the density kept while the rig stays (fewer, larger particles), and
scalping removes the fines below a cut radius (the lost mass fraction is reported).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from orchestrator.errors import ConfigError

Basis = Literal["mass", "number"]
ScaleMethod = Literal["exact", "scalping", "coarse_graining"]
#: Methods that keep the rig and therefore change the particle count.
RIG_KEEPING_METHODS = ("scalping", "coarse_graining")


def mass_fractions(volumes, fractions, basis: Basis) -> np.ndarray:
    """The mass fraction of each class (equal density, so mass follows volume)."""
    f = np.asarray(fractions, dtype=float)
    weights = f if basis == "mass" else f * np.asarray(volumes, dtype=float)
    return weights / weights.sum()


def number_fractions(volumes, fractions, basis: Basis) -> np.ndarray:
    """The share of the particle count in each class."""
    f = np.asarray(fractions, dtype=float)
    weights = f if basis == "number" else f / np.asarray(volumes, dtype=float)
    return weights / weights.sum()


def mean_volume(volumes, fractions, basis: Basis) -> float:
    """Mean volume per particle: total solid volume / particle count."""
    if basis == "mass":
        return 1.0 / sum(f / v for f, v in zip(fractions, volumes, strict=True))
    return sum(f * v for f, v in zip(fractions, volumes, strict=True)) / sum(fractions)


def class_counts(total: int, volumes, fractions, basis: Basis) -> np.ndarray:
    """How many of ``total`` particles fall in each class (largest-remainder rounding)."""
    expected = number_fractions(volumes, fractions, basis) * total
    counts = np.floor(expected).astype(int)
    remainder = total - counts.sum()
    counts[np.argsort(counts - expected)[:remainder]] += 1
    return counts


@dataclass(frozen=True)
class ScaledSizes:
    """A distribution after scaling, in the basis it was given."""

    radii: tuple[float, ...]
    fractions: tuple[float, ...]
    #: Share of the original mass in the classes scalping removed.
    lost_mass_fraction: float = 0.0


def scale_sizes(
    radii,
    fractions,
    volumes,
    basis: Basis,
    method: ScaleMethod,
    factor: float | None = None,
    cut_radius: float | None = None,
) -> ScaledSizes:
    """Apply one scaling method of §1.5.2 to a discrete distribution.

    ``exact`` and ``coarse_graining`` multiply every radius by ``factor`` and keep the
    fractions (a uniform factor leaves mass and number fractions alike unchanged);
    ``scalping`` drops the classes below ``cut_radius`` and renormalises the rest.
    """
    radii = tuple(float(r) for r in radii)
    fractions = tuple(float(f) for f in fractions)
    if method in ("exact", "coarse_graining"):
        return ScaledSizes(tuple(r * factor for r in radii), fractions)
    kept = [k for k, r in enumerate(radii) if r >= cut_radius]
    if not kept:
        raise ConfigError(
            f"fidelity.particle_scale.cut_radius: {cut_radius:g} m removes every size class "
            f"(radii {', '.join(f'{r:g}' for r in radii)} m); choose a cut at or below the "
            f"largest radius {max(radii):g} m",
            field="fidelity.particle_scale.cut_radius",
        )
    mass = mass_fractions(volumes, fractions, basis)
    total = sum(fractions[k] for k in kept)
    return ScaledSizes(
        radii=tuple(radii[k] for k in kept),
        fractions=tuple(fractions[k] / total for k in kept),
        lost_mass_fraction=float(1.0 - sum(mass[k] for k in kept)),
    )
