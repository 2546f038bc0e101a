"""The particles: size, size distribution, shape, density and Hertz stiffness (SI units)."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from orchestrator.errors import ConfigError
from orchestrator.inputs.base import Strict
from orchestrator.inputs.shapes import (
    DEFAULT_OVERLAP,
    LIBRARY_CLUMPS,
    Clump,
    clump_geometry,
    disconnected_sphere,
    library_clump,
)

#: LIGGGHTS' Hertz model refuses softer particles.
MIN_YOUNGS_MODULUS = 5.0e6


class SizeClass(Strict):
    radius: float = Field(gt=0, description="m; a clump's sphere radius (see Material)")
    fraction: float = Field(gt=0, le=1, description="mass or number fraction (size_basis)")


class ClumpSphere(Strict):
    """One sphere of a user clump, in units of the size class's radius."""

    center: tuple[float, float, float]
    radius: float = Field(gt=0)


class Material(Strict):
    """Particle properties; SI units (m, kg/m3, Pa).

    ``shape`` is ``sphere`` (default) or a rigid multi-sphere clump (chapter §1.5.1):
    ``pair``, ``tri_pyramid`` (three spheres, §1.5.1.3) or ``tetra``, built of equal
    spheres of the size class's radius whose neighbours overlap by ``overlap`` of a
    diameter (default 0.5), or ``custom`` with ``clump_spheres`` (centres and radii in
    units of the size class's radius). ``size_basis`` says whether the
    ``size_distribution`` fractions are mass (default) or number fractions.
    """

    radius: float | None = Field(None, gt=0)
    size_distribution: list[SizeClass] | None = Field(None, min_length=1)
    density: float = Field(gt=0)
    youngs_modulus: float = Field(ge=MIN_YOUNGS_MODULUS)
    poisson_ratio: float = Field(gt=0, lt=0.5)
    shape: Literal["sphere", "pair", "tri_pyramid", "tetra", "custom"] = "sphere"
    overlap: float | None = Field(
        None, ge=0, le=0.9, description="library clumps: neighbour overlap / diameter"
    )
    clump_spheres: list[ClumpSphere] | None = Field(None, min_length=2)
    size_basis: Literal["mass", "number"] = "mass"

    @model_validator(mode="after")
    def _one_size(self) -> Material:
        if (self.radius is None) == (self.size_distribution is None):
            raise ValueError(
                "give exactly one of radius or size_distribution, got "
                f"radius={self.radius}, size_distribution={self.size_distribution}"
            )
        if self.size_distribution is not None:
            total = sum(c.fraction for c in self.size_distribution)
            if abs(total - 1.0) > 1e-6:
                raise ValueError(f"size_distribution fractions must sum to 1, got {total:g}")
        if self.size_basis != "mass" and self.size_distribution is None:
            raise ConfigError(
                f"size_basis: only a size_distribution has fractions to interpret, got "
                f"size_basis={self.size_basis!r} with radius={self.radius:g}; remove it or "
                "give a size_distribution",
                field="size_basis",
            )
        self._check_shape()
        return self

    def _check_shape(self) -> None:
        if self.overlap is not None and self.shape not in LIBRARY_CLUMPS:
            raise ConfigError(
                f"overlap: only the library clumps ({', '.join(LIBRARY_CLUMPS)}) take an "
                f"overlap, got overlap={self.overlap:g} with shape={self.shape!r}",
                field="overlap",
            )
        if (self.shape == "custom") != (self.clump_spheres is not None):
            raise ConfigError(
                "clump_spheres: shape custom needs clump_spheres (a list of {center: "
                "[x, y, z], radius: r} in units of the size class's radius) and no other "
                f"shape takes them, got shape={self.shape!r} with "
                f"{'no ' if self.clump_spheres is None else ''}clump_spheres",
                field="clump_spheres",
            )
        if self.clump_spheres is not None:
            centers = np.array([s.center for s in self.clump_spheres], dtype=float)
            radii = np.array([s.radius for s in self.clump_spheres])
            loose = disconnected_sphere(centers, radii)
            if loose is not None:
                raise ConfigError(
                    f"clump_spheres[{loose}]: the sphere at "
                    f"{list(self.clump_spheres[loose].center)} touches "
                    "no sphere joined to the first; a clump is one connected rigid body",
                    field=f"clump_spheres[{loose}]",
                )

    @property
    def is_clump(self) -> bool:
        return self.shape != "sphere"

    @property
    def clump(self) -> Clump | None:
        """The clump of unit size (None for spheres); scale it by a size class's radius."""
        if self.shape == "sphere":
            return None
        if self.shape == "custom":
            spheres = self.clump_spheres or []
            return clump_geometry(
                tuple(tuple(s.center) for s in spheres), tuple(s.radius for s in spheres)
            )
        return library_clump(self.shape, DEFAULT_OVERLAP if self.overlap is None else self.overlap)

    @property
    def size_classes(self) -> list[SizeClass]:
        if self.size_distribution is not None:
            return list(self.size_distribution)
        return [SizeClass(radius=self.radius, fraction=1.0)]

    @property
    def min_radius(self) -> float:
        """The smallest sphere (of a clump, its smallest sphere): it sets the time step."""
        smallest = min(c.radius for c in self.size_classes)
        return smallest if self.clump is None else smallest * float(min(self.clump.radii))

    @property
    def max_radius(self) -> float:
        """Half the extent of the largest particle (a clump's bounding radius).

        Rig clearances and the particles-across rule (chapter §1.5.2) use it.
        """
        largest = max(c.radius for c in self.size_classes)
        return largest if self.clump is None else largest * self.clump.bounding_radius

    @property
    def mean_radius(self) -> float:
        """Mass-fraction weighted mean radius."""
        return sum(c.radius * c.fraction for c in self.size_classes)
