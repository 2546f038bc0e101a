"""Force against depth of a penetrating rod (chapter Table 1.2, penetration test).

The force at each stated depth is the mean over samples within ``window`` of it (a
particle-scale curve is jagged), the gradient the slope of a least-squares line through
the whole curve below the deepest stated depth.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from orchestrator.errors import MeasureError


@dataclass(frozen=True)
class PenetrationCurve:
    forces_n: list[float]
    max_force_n: float
    gradient_n_m: float


def penetration_curve(
    depth: np.ndarray, force: np.ndarray, at: Sequence[float], *, window: float
) -> PenetrationCurve:
    """Forces at the depths ``at``, the peak force and the force gradient."""
    depth, force = np.asarray(depth, dtype=float), np.asarray(force, dtype=float)
    if depth.shape != force.shape or len(depth) < 3:
        raise MeasureError("depth and force must be equal-length series of 3 or more samples")
    if window <= 0:
        raise MeasureError(f"window must be positive, got {window:g}")
    forces = []
    for target in at:
        near = np.abs(depth - target) <= window
        if not near.any():
            raise MeasureError(
                f"no sample within {window:g} m of depth {target:g} m "
                f"(the rod reached {depth.max():g} m)"
            )
        forces.append(float(force[near].mean()))
    reached = depth <= max(at)
    slope = float(np.polyfit(depth[reached], force[reached], 1)[0])
    return PenetrationCurve(forces_n=forces, max_force_n=float(force.max()), gradient_n_m=slope)
