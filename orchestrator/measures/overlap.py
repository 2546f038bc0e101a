"""The largest particle-particle overlap of a frame, relative to the smaller radius.

Soft-sphere DEM resolves a contact by letting the spheres overlap; the overlap must stay a
small fraction of the radius for the Hertz law (and the bulk stiffness that follows from
it) to hold. Reduced stiffness is the usual speed-up (chapter §1.5.5, Table 1.1), and the
common rule is to keep the overlap below a few percent of the radius (Lommen et al.
2014). This measure states what a run did: ``max over touching pairs of
(r_i + r_j - d_ij) / min(r_i, r_j)``, from the final frame.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from orchestrator.io.frame import ParticleFrame

#: Above this ratio a run is flagged ``overlap_too_large`` (5 % of the smaller radius).
OVERLAP_WARNING_RATIO = 0.05


def overlap_ratios(frame: ParticleFrame, bodies: np.ndarray | None = None) -> np.ndarray:
    """``(r_i + r_j - d_ij) / min(r_i, r_j)`` of every touching pair (positive values only).

    ``bodies``: a body id per sphere (multisphere clumps); spheres of one body overlap by
    construction and are not contacts, so such pairs are left out.
    """
    n = len(frame)
    if n < 2:
        return np.empty(0)
    radii = frame.radii
    tree = cKDTree(frame.positions)
    pairs = tree.query_pairs(2.0 * float(radii.max()), output_type="ndarray")
    if not len(pairs):
        return np.empty(0)
    i, j = pairs[:, 0], pairs[:, 1]
    if bodies is not None:
        bodies = np.asarray(bodies)
        keep = bodies[i] != bodies[j]
        i, j = i[keep], j[keep]
    distance = np.linalg.norm(frame.positions[i] - frame.positions[j], axis=1)
    overlap = radii[i] + radii[j] - distance
    touching = overlap > 0
    return overlap[touching] / np.minimum(radii[i], radii[j])[touching]


def max_overlap_ratio(frame: ParticleFrame, bodies: np.ndarray | None = None) -> float:
    """The largest overlap over the smaller radius of any touching pair; 0 when none touch."""
    ratios = overlap_ratios(frame, bodies)
    return float(ratios.max()) if len(ratios) else 0.0


def overlap_warning(ratio: float, limit: float = OVERLAP_WARNING_RATIO) -> str | None:
    """The ``overlap_too_large`` warning of a run whose largest overlap exceeds ``limit``."""
    if ratio <= limit:
        return None
    return (
        f"overlap_too_large: the largest particle overlap is {100 * ratio:.1f} % of the "
        f"smaller radius, above {100 * limit:g} %; the particles are too soft for this load "
        "(raise material.youngs_modulus)"
    )
