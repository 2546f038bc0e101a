"""Coefficient of restitution from a drop test (chapter Table 1.2, drop and pendulum tests).

The normal gap and the normal relative velocity (positive when separating) are sampled
through one impact. In free flight the separation decelerates by a known constant
(``gravity``: g for a particle above a wall, 0 for two particles that both fall), so
``v^2 + 2 gravity gap`` is conserved and the velocities at first and last touch follow
from any free-flight sample, whatever the sampling interval. The kinematic restitution is
``rebound / impact``. Soft DEM contacts last long enough for gravity to take a visible
impulse during the contact (``g t_c``, a few % of the rebound at 1 m/s with E = 5 MPa);
``restitution`` adds it back, which recovers the contact law's own coefficient.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from orchestrator.errors import MeasureError


@dataclass(frozen=True)
class Rebound:
    restitution: float
    restitution_kinematic: float
    impact_velocity_m_s: float
    rebound_velocity_m_s: float
    contact_time_s: float
    rebounded: bool

    def as_measures(self) -> dict[str, float | bool]:
        return dict(self.__dict__)


def rebound(
    time: np.ndarray, gap: np.ndarray, velocity: np.ndarray, *, gravity: float = 0.0
) -> Rebound:
    """Impact and rebound of the first contact in a sampled gap / velocity series."""
    time, gap, velocity = (np.asarray(a, dtype=float) for a in (time, gap, velocity))
    if not (len(time) == len(gap) == len(velocity)):
        raise MeasureError("time, gap and velocity must have the same length")
    touching = gap <= 0.0
    if not touching.any():
        raise MeasureError("the series has no contact: the gap never closes")
    first = int(np.argmax(touching))
    if first == 0:
        raise MeasureError("the series starts in contact: no free flight before the impact")
    if velocity[first - 1] >= 0.0:
        raise MeasureError("the bodies do not approach each other before the contact")
    impact = _touch_speed(velocity[first - 1], gap[first - 1], gravity)
    start = _crossing(time, gap, first)
    apart = np.nonzero(~touching[first:])[0]
    if len(apart) == 0:
        return Rebound(0.0, 0.0, impact, 0.0, float(time[-1] - start), False)
    last = first + int(apart[0])
    contact_time = _crossing(time, gap, last) - start
    out = _touch_speed(velocity[last], gap[last], gravity)
    return Rebound(
        restitution=(out + gravity * contact_time) / impact,
        restitution_kinematic=out / impact,
        impact_velocity_m_s=impact,
        rebound_velocity_m_s=out,
        contact_time_s=contact_time,
        rebounded=True,
    )


def _touch_speed(velocity: float, gap: float, gravity: float) -> float:
    """The speed at zero gap of a free flight through (gap, velocity)."""
    return math.sqrt(max(velocity * velocity + 2.0 * gravity * max(gap, 0.0), 0.0))


def _crossing(time: np.ndarray, gap: np.ndarray, k: int) -> float:
    """The time the gap crosses zero between samples k-1 and k (linear)."""
    g0, g1 = gap[k - 1], gap[k]
    if g0 == g1:
        return float(time[k])
    return float(time[k - 1] + (time[k] - time[k - 1]) * g0 / (g0 - g1))
