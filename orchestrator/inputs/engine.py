"""Which engine runs a deck, on how many ranks, for how long at most."""

from __future__ import annotations

from pydantic import Field

from orchestrator.inputs.base import Strict


class EngineConfig(Strict):
    executable: str = "liggghts"
    mpi_ranks: int = Field(1, ge=1)
    mpirun: str = "mpirun"
    timeout_s: float = Field(600.0, gt=0)
