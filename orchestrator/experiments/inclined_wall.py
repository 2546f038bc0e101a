"""Inclined wall friction (DMA, chapter §1.5.7): the tilt at which a body starts to slide.

One particle rests on the wall (atom type 2, so its friction is the particle-wall
coefficient) and the plane is tilted slowly; the tilt is applied by turning gravity at a
constant rate instead of the wall, which is the same for a quasi-static body. The
particle is integrated without rotation (``fix nve`` instead of ``nve/sphere``), so it
stands for a glued clump or a sled: it cannot roll and slides when the tilt reaches
``atan(wall_sliding_friction)``. The run stops once the body has slid a set distance.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, ClassVar

from pydantic import Field, model_validator

from orchestrator.errors import ConfigError
from orchestrator.experiments.base import Experiment, Geometry, Scene, steps
from orchestrator.inputs.derived import GRAVITY
from orchestrator.io.series import read_series
from orchestrator.measures.inclined import sliding_onset

SERIES_FILE = "tilt.txt"
#: Displacement window of the onset fit, in particle diameters (module docstring).
FIT_FROM_DIAMETERS = 0.01
FIT_TO_DIAMETERS = 0.5
#: Tilt between two samples of the series, deg.
SAMPLE_TILT_DEG = 0.05


class InclinedWallGeometry(Geometry):
    tilt_rate_deg_s: float = Field(5.0, gt=0, le=90, description="deg/s, tilting speed of the wall")
    start_tilt_deg: float = Field(0.0, ge=0, lt=89, description="deg, tilt when tilting starts")
    max_tilt_deg: float = Field(60.0, gt=0, le=89, description="deg, the run ends here at most")
    stop_diameters: float = Field(
        1.0, ge=FIT_TO_DIAMETERS, le=10.0, description="slide distance that ends the run"
    )

    @model_validator(mode="after")
    def _ordered(self) -> InclinedWallGeometry:
        if self.max_tilt_deg <= self.start_tilt_deg:
            raise ConfigError(
                "geometry.max_tilt_deg must exceed start_tilt_deg, got "
                f"max_tilt_deg={self.max_tilt_deg:g}, start_tilt_deg={self.start_tilt_deg:g}",
                field="geometry.max_tilt_deg",
            )
        return self


class InclinedWall(Experiment):
    kind = "inclined_wall"
    chapter = "§1.5.7 Particle–Wall Sliding Friction, Table 1.2: inclined wall friction test"
    version = 1
    template = "inclined_wall.in.j2"
    Geometry = InclinedWallGeometry
    measures: ClassVar[dict[str, str]] = {
        "wall_friction_angle_deg": "deg",
        "wall_friction_coefficient": "1",
        "threshold_angle_deg": "deg",
        "slid": "bool",
    }

    def scene(self, spec, dt: float) -> Scene:
        g: InclinedWallGeometry = spec.geometry
        radius = spec.material.max_radius
        diameter = 2.0 * radius
        stop = g.stop_diameters * diameter
        sample_steps = steps(SAMPLE_TILT_DEG / g.tilt_rate_deg_s, dt)
        check_steps = 5 * sample_steps
        d = diameter
        tilt_steps = steps((g.max_tilt_deg - g.start_tilt_deg) / g.tilt_rate_deg_s, dt)
        variables: dict[str, Any] = {
            "box": [-2 * d, stop + 10 * d, -2 * d, 2 * d, -d, 3 * d],
            "skin": radius,
            "radius": radius,
            "tilt_rate": g.tilt_rate_deg_s,
            "start_tilt": g.start_tilt_deg,
            "stop_displacement": stop,
            "sample_steps": sample_steps,
            "tilt_check_steps": check_steps,
            "tilt_checks": math.ceil(tilt_steps / check_steps),
            "rest_min_steps": steps(0.02, dt),
            "velocity_bound": 10.0 * math.sqrt(GRAVITY * diameter) + 1.0,
            "series_file": SERIES_FILE,
        }
        return Scene(variables=variables)

    def read(self, run_dir: Path) -> dict[str, Any]:
        return read_series(Path(run_dir) / SERIES_FILE)

    def evaluate(self, outputs: dict[str, Any], spec) -> dict[str, Any]:
        diameter = 2.0 * spec.material.max_radius
        onset = sliding_onset(
            outputs["tilt"],
            outputs["displacement"],
            fit_from=FIT_FROM_DIAMETERS * diameter,
            fit_to=FIT_TO_DIAMETERS * diameter,
        )
        angle = onset.onset_deg
        return {
            "wall_friction_angle_deg": angle,
            "wall_friction_coefficient": math.tan(math.radians(angle))
            if angle is not None
            else None,
            "threshold_angle_deg": onset.threshold_deg,
            "slid": onset.slid,
        }
