"""Drop test: the coefficient of restitution measured directly (DMA, chapter Table 1.2).

One particle is dropped from rest onto the floor (``target: wall``, which measures the
particle-wall restitution), or two particles meet head-on in free fall at the same impact
speed (``target: particle``, particle-particle restitution); the normal gap and velocity
are printed every step through the one impact, and the run ends when the event is over.
The contact must be resolved by enough time steps: at 0.2 of the Rayleigh time a soft
contact takes ~13 steps and the restitution comes out several % off, so the scene warns
below ``MIN_STEPS_PER_CONTACT`` (lower fidelity.timestep_fraction; one particle is cheap).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, ClassVar, Literal

from pydantic import Field

from orchestrator.experiments.base import Experiment, Geometry, Scene, free_fall_time, steps
from orchestrator.inputs.derived import GRAVITY
from orchestrator.io.series import read_series
from orchestrator.measures.restitution import rebound

SERIES_FILE = "impact.txt"
MIN_STEPS_PER_CONTACT = 40


class DropTestGeometry(Geometry):
    target: Literal["wall", "particle"] = Field("wall", description="what the particle hits")
    drop_height: float | None = Field(
        None, gt=0, description="m, free-fall gap before the impact; default 10 diameters"
    )
    after_contacts: float = Field(
        10.0, ge=3.0, le=1000.0, description="time simulated after the impact / contact time"
    )


def hertz_contact_time(
    radius: float,
    density: float,
    youngs_modulus: float,
    poisson: float,
    speed: float,
    *,
    pair: bool,
) -> float:
    """Duration of an elastic Hertz impact at ``speed`` (sphere on a wall of the same
    material, or two equal spheres), ``2.87 (m*^2 / (R* E*^2 v))^(1/5)``."""
    mass = density * 4.0 / 3.0 * math.pi * radius**3
    m_eff, r_eff = (mass / 2.0, radius / 2.0) if pair else (mass, radius)
    e_eff = youngs_modulus / (2.0 * (1.0 - poisson**2))
    return 2.87 * (m_eff**2 / (r_eff * e_eff**2 * max(speed, 1e-9))) ** 0.2


class DropTest(Experiment):
    kind = "drop_test"
    chapter = "§1.5.4 Contact Damping, Table 1.2: drop and pendulum tests (restitution)"
    version = 1
    template = "drop_test.in.j2"
    Geometry = DropTestGeometry
    measures: ClassVar[dict[str, str]] = {
        "restitution": "1",
        "restitution_kinematic": "1",
        "impact_velocity_m_s": "m/s",
        "rebound_velocity_m_s": "m/s",
        "contact_time_s": "s",
        "rebounded": "bool",
    }

    def scene(self, spec, dt: float) -> Scene:
        g: DropTestGeometry = spec.geometry
        m = spec.material
        radius = m.max_radius
        diameter = 2.0 * radius
        drop = g.drop_height if g.drop_height is not None else 10.0 * diameter
        speed = math.sqrt(2.0 * GRAVITY * drop)
        pair = g.target == "particle"
        contact = hertz_contact_time(
            radius, m.density, m.youngs_modulus, m.poisson_ratio, speed, pair=pair
        )
        warnings = []
        if contact / dt < MIN_STEPS_PER_CONTACT:
            warnings.append(
                f"fidelity.timestep_fraction: the impact lasts only {contact / dt:.0f} time steps "
                f"(at least {MIN_STEPS_PER_CONTACT} recommended); the measured restitution may be "
                "off by several %, lower the fraction"
            )
        if pair:
            # Both particles start one diameter apart, approaching at the wall variant's speed.
            gap = diameter
            approach = gap / speed
            start_lower = 4.0 * diameter
            start_upper = start_lower + diameter + gap
            fall = 0.5 * GRAVITY * (approach + g.after_contacts * contact) ** 2
            box_zlo = start_lower - fall - 4.0 * diameter
            box_zhi = start_upper + 4.0 * diameter
        else:
            approach = free_fall_time(drop)
            start_lower = 0.0
            start_upper = radius + drop
            box_zlo = -diameter
            box_zhi = start_upper + 2.0 * diameter
        duration = approach + g.after_contacts * contact
        variables: dict[str, Any] = {
            "box": [-2 * diameter, 2 * diameter, -2 * diameter, 2 * diameter, box_zlo, box_zhi],
            "skin": radius,
            "target": g.target,
            "radius": radius,
            "start_upper": start_upper,
            "start_lower": start_lower,
            "half_speed": speed / 2.0,
            "event_steps": steps(duration, dt),
            "series_file": SERIES_FILE,
        }
        return Scene(variables=variables, warnings=warnings)

    def read(self, run_dir: Path) -> dict[str, Any]:
        return read_series(Path(run_dir) / SERIES_FILE)

    def evaluate(self, outputs: dict[str, Any], spec) -> dict[str, Any]:
        gravity = GRAVITY if spec.geometry.target == "wall" else 0.0
        result = rebound(outputs["time"], outputs["gap"], outputs["velocity"], gravity=gravity)
        return result.as_measures()
