"""Readers of a LIGGGHTS log: the thermo table, the deck's DEMCAL_ markers, errors and
insertions (what the engine layer classifies failures from), and the work a run did, a
cost that does not depend on how busy the machine was (wall and loop times do)."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from orchestrator.errors import ReadError

_WORK = re.compile(r"^Loop time of \S+ on \d+ procs for (\d+) steps with (\d+) atoms", re.M)
_LOOP = re.compile(r"^Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")
_INSERTED = re.compile(r"inserted (\d+) particle templates")
_MARKER = re.compile(r"^(DEMCAL_[A-Z_]+)\s*(.*)$")


def particle_steps(text: str) -> int:
    """Sum over the ``run`` commands of a log of steps x atoms."""
    return sum(int(steps) * int(atoms) for steps, atoms in _WORK.findall(text))


def read_particle_steps(path: str | Path) -> int:
    """Particle-steps of the log at ``path`` (ReadError when it is missing)."""
    try:
        return particle_steps(Path(path).read_text(errors="replace"))
    except FileNotFoundError:
        raise ReadError(f"engine log {path} does not exist", path) from None


@dataclass
class LogSummary:
    """What a LIGGGHTS log says, parsed once."""

    columns: list[str] = field(default_factory=list)
    thermo: list[list[float]] = field(default_factory=list)
    loop_time_s: float = 0.0
    steps: int = 0
    inserted: int = 0
    errors: list[str] = field(default_factory=list)
    markers: list[tuple[str, str]] = field(default_factory=list)
    underfilled: bool = False
    phase: str = ""

    def column(self, name: str) -> list[float]:
        if name not in self.columns:
            return []
        k = self.columns.index(name)
        return [row[k] for row in self.thermo]

    @property
    def atoms(self) -> int | None:
        values = self.column("Atoms")
        return int(values[-1]) if values else None

    @property
    def sim_time(self) -> float:
        values = self.column("simtime")
        return values[-1] if values else 0.0

    def has(self, marker: str) -> bool:
        return any(m == marker for m, _ in self.markers)

    def marker_text(self, marker: str) -> list[str]:
        return [text for m, text in self.markers if m == marker]


def parse_log(text: str, columns: list[str] | None = None) -> LogSummary:
    """Parse a log, or a later part of one whose thermo ``columns`` were already seen."""
    summary = LogSummary(columns=list(columns or []))
    for raw in text.splitlines():
        line = raw.strip()
        if not line:
            continue
        head = line.split()
        if head[0] == "Step" and len(head) > 1:
            summary.columns = head
            continue
        if summary.columns and head[0].isdigit() and len(head) == len(summary.columns):
            try:
                summary.thermo.append([float(v) for v in head])
                continue
            except ValueError:
                pass
        if line.startswith("ERROR"):
            summary.errors.append(line)
        elif (m := _LOOP.match(line)) is not None:
            summary.loop_time_s += float(m.group(1))
            summary.steps += int(m.group(3))
        elif (m := _MARKER.match(line)) is not None:
            summary.markers.append((m.group(1), m.group(2)))
            if m.group(1) == "DEMCAL_PHASE":
                summary.phase = m.group(2)
        elif "Less insertions than requested" in line:
            summary.underfilled = True
        elif (m := _INSERTED.search(line)) is not None and line.startswith("INFO"):
            summary.inserted += int(m.group(1))
    return summary
