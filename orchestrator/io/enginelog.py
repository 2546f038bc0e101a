"""Reader for the work a LIGGGHTS run did, from its log: a cost that does not depend on
how busy the machine was (wall and loop times do)."""

from __future__ import annotations

import re
from pathlib import Path

from orchestrator.errors import ReadError

_LOOP = re.compile(r"^Loop time of \S+ on \d+ procs for (\d+) steps with (\d+) atoms", re.M)


def particle_steps(text: str) -> int:
    """Sum over the ``run`` commands of a log of steps x atoms."""
    return sum(int(steps) * int(atoms) for steps, atoms in _LOOP.findall(text))


def read_particle_steps(path: str | Path) -> int:
    """Particle-steps of the log at ``path`` (ReadError when it is missing)."""
    try:
        return particle_steps(Path(path).read_text(errors="replace"))
    except FileNotFoundError:
        raise ReadError(f"engine log {path} does not exist", path) from None
