"""The warnings a folder's runs raised, counted by kind: for a calibration's result, a
qualification's cost table and the report.

A run keeps its warnings as sentences in ``result.json`` (rendering, engine and final
frame checks add them). They are grouped by kind, so that a stage whose 40 runs all sat
below 10 particles across reads as one line, not 40.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from orchestrator.layout import (
    FINAL_RIG_VTP_NAMES,
    FINAL_VTP,
    RUN_RESULT_NAME,
    ledger_path,
    run_dir,
)
from orchestrator.sweep.ledger import Ledger

#: kind -> (pattern that recognises its sentence, what it means for the reader).
KINDS: dict[str, tuple[re.Pattern, str]] = {
    "overlap_too_large": (
        re.compile(r"^overlap_too_large\b"),
        "particles too soft for the load (final frame)",
    ),
    "not_settled": (
        re.compile(r"^not settled within"),
        "a settle phase hit fidelity.settle_max_time_s",
    ),
    "particles_across": (
        re.compile(r"particle diameters across"),
        "a rig dimension below 10 particle diameters (chapter §1.5.2)",
    ),
    "froude_regime": (
        re.compile(r"outside the rolling regime"),
        "drum speed outside the rolling regime",
    ),
    "impact_steps": (
        re.compile(r"the impact lasts only"),
        "too few time steps per impact",
    ),
    "clump_rolling_friction": (
        re.compile(r"models clumps without rolling resistance"),
        "rolling friction on clumps",
    ),
    "shape_not_modelled": (
        re.compile(r"is not modelled in this experiment"),
        "the deck inserts spheres, not the material's clumps",
    ),
    "particle_scale": (
        re.compile(r"^fidelity\.particle_scale\b"),
        "particles scaled (a note, not a fault)",
    ),
    "cost": (re.compile(r"^cost: "), "long predicted engine time"),
    "no_paraview_output": (
        re.compile(rf"^no ({re.escape(FINAL_VTP)}|{re.escape(FINAL_RIG_VTP_NAMES)}) for ParaView"),
        f"no {FINAL_VTP} or no {FINAL_RIG_VTP_NAMES} written",
    ),
}
OTHER = "other"


def warning_kind(message: str) -> str:
    """The kind of one warning sentence; ``other`` when no kind recognises it."""
    for kind, (pattern, _) in KINDS.items():
        if pattern.search(message):
            return kind
    return OTHER


@dataclass(frozen=True)
class WarningCount:
    kind: str
    runs: int  # runs that raised it at least once
    count: int  # sentences of this kind over all runs
    meaning: str
    example: str


def folder_warnings(out_dir: str | Path) -> list[WarningCount]:
    """The warnings of every finished run in ``out_dir``'s ledger, by kind (most runs first).

    Read from each run's ``result.json``; a folder without a ledger has none.
    """
    out_dir = Path(out_dir)
    if not ledger_path(out_dir).exists():
        return []
    with Ledger.of(out_dir, create=False) as ledger:
        ids = [row["id"] for row in ledger.rows() if row["status"] in ("complete", "failed")]
    return count_warnings(out_dir, ids)


def count_warnings(out_dir: str | Path, run_ids: Iterable[str]) -> list[WarningCount]:
    """The warnings of the runs ``run_ids`` of ``out_dir``, by kind (most runs first); a run
    without a readable ``result.json`` counts none."""
    runs: dict[str, int] = {}
    counts: dict[str, int] = {}
    examples: dict[str, str] = {}
    for run_id in run_ids:
        try:
            result = json.loads((run_dir(Path(out_dir), run_id) / RUN_RESULT_NAME).read_text())
        except (FileNotFoundError, json.JSONDecodeError):
            continue
        seen = set()
        for message in result.get("warnings") or []:
            kind = warning_kind(str(message))
            counts[kind] = counts.get(kind, 0) + 1
            examples.setdefault(kind, str(message))
            seen.add(kind)
        for kind in seen:
            runs[kind] = runs.get(kind, 0) + 1
    meaning = {kind: text for kind, (_, text) in KINDS.items()} | {OTHER: "unrecognised"}
    return [
        WarningCount(kind, runs[kind], counts[kind], meaning[kind], examples[kind])
        for kind in sorted(runs, key=lambda k: (-runs[k], k))
    ]
