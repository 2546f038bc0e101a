"""Checks every run gets, whatever its experiment: generic measures of the final frame.

The runner adds them after the experiment's own measures, so no experiment has to
declare them: ``max_overlap_ratio`` (the largest particle overlap over the smaller
radius) and an ``overlap_too_large`` warning above ``OVERLAP_WARNING_RATIO``.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from orchestrator.errors import ReadError
from orchestrator.io.dump import read_dump
from orchestrator.layout import FINAL_DUMP
from orchestrator.measures.overlap import max_overlap_ratio, overlap_warning

if TYPE_CHECKING:
    from orchestrator.run.runspec import RunSpec

log = logging.getLogger(__name__)

#: The measure names the runner adds to every complete result.
GENERIC_MEASURES = {"max_overlap_ratio": "1"}


@dataclass
class FrameChecks:
    measures: dict[str, Any] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)


def final_frame_checks(run_dir: Path, spec: RunSpec | None = None) -> FrameChecks:
    """The generic measures and warnings of a run's final frame (nothing if it has none).

    Multi-sphere clumps are left out: the final dump holds their spheres without a body
    id, and spheres of one clump overlap by construction.
    """
    checks = FrameChecks()
    shape = getattr(spec.material, "shape", "sphere") if spec is not None else "sphere"
    if shape != "sphere":
        log.debug("%s: %s clumps, no overlap check", run_dir, shape)
        return checks
    try:
        frame = read_dump(Path(run_dir) / FINAL_DUMP)
    except ReadError as exc:
        log.debug("%s: no final frame to check: %s", run_dir, exc)
        return checks
    ratio = max_overlap_ratio(frame)
    checks.measures["max_overlap_ratio"] = ratio
    warning = overlap_warning(ratio)
    if warning:
        log.warning("%s: %s", run_dir, warning)
        checks.warnings.append(warning)
    return checks
