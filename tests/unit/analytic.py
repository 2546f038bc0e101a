"""Closed-form stand-ins for bulk measures over (sliding_friction, rolling_friction)."""

from __future__ import annotations

import numpy as np

SPACE = {"sliding_friction": (0.1, 0.9), "rolling_friction": (0.0, 0.5)}
TRUTH = {"sliding_friction": 0.5, "rolling_friction": 0.25}


def angle(p) -> float:
    """Rises with both frictions, saturating in sliding friction (like an AoR)."""
    s, r = p["sliding_friction"], p["rolling_friction"]
    return 18.0 + 14.0 * (1 - np.exp(-3 * s)) + 28.0 * r


def mass(p) -> float:
    """Rises with sliding, falls with rolling friction: its isolines cross the angle's."""
    s, r = p["sliding_friction"], p["rolling_friction"]
    return 2.0 + 3.0 * s - 4.0 * r


def twin_angle(p) -> float:
    """Nearly the same combination as ``angle``: an ill-posed pair."""
    s, r = p["sliding_friction"], p["rolling_friction"]
    return 10.0 + 7.0 * (1 - np.exp(-3 * s)) + 15.0 * r


MEASURES = {"aor_deg": angle, "mass_kg": mass, "twin_deg": twin_angle}


def drive(calibrator, measures=MEASURES, fails=lambda p: False, noise=0.0, seed=0):
    """Run a calibrator's ask/tell loop on the analytic measures."""
    rng = np.random.default_rng(seed)
    while not calibrator.done:
        batch = calibrator.ask()
        if not batch:
            break
        for params in batch:
            if fails(params):
                calibrator.tell(params, failed="unstable")
            else:
                values = {k: f(params) + noise * rng.normal() for k, f in measures.items()}
                calibrator.tell(params, values)
    return calibrator.result()
