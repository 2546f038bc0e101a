"""Which engine runs a deck, on how many ranks, for how long at most."""

from __future__ import annotations

from pydantic import Field, field_validator

from orchestrator.inputs.base import Strict
from orchestrator.inputs.paths import check_executable


class EngineConfig(Strict):
    """``executable`` and ``mpirun``: a bare name looked up on PATH or an absolute path."""

    executable: str = "liggghts"
    mpi_ranks: int = Field(1, ge=1)
    mpirun: str = "mpirun"
    timeout_s: float = Field(600.0, gt=0)

    @field_validator("executable", "mpirun")
    @classmethod
    def _program(cls, value: str, info) -> str:
        return check_executable(value, info.field_name)
