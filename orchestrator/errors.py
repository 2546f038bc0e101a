"""One error base class; typed subclasses also inherit the matching built-in."""

from __future__ import annotations

from pathlib import Path


class Error(Exception):
    """Base class of every error demcal raises on purpose."""


class ConfigError(Error, ValueError):
    """A workflow, parameter or fidelity value is not allowed.

    ``field`` is the dotted path of the offending value (``contact.restitution``).
    """

    def __init__(self, message: str, field: str | None = None):
        super().__init__(message)
        self.field = field


class ReadError(Error, ValueError):
    """An engine output file is missing, empty, truncated or malformed."""

    def __init__(self, message: str, path: Path | str | None = None):
        super().__init__(message)
        self.path = Path(path) if path is not None else None


class MeasureError(Error, ValueError):
    """A measure cannot be computed from the frame it was given (too few particles...)."""


class SimulationError(Error, RuntimeError):
    """An engine run failed; ``kind`` says how, ``log_tail`` holds the evidence."""

    KINDS = (
        "missing_engine",
        "engine_error",
        "lost_atoms",
        "unstable",
        "underfilled",
        "timeout",
        "nonzero_exit",
        "interrupted",
    )

    def __init__(
        self,
        kind: str,
        reason: str,
        *,
        run_dir: Path | str | None = None,
        returncode: int | None = None,
        log_tail: str = "",
    ):
        if kind not in self.KINDS:
            raise ValueError(f"unknown failure kind {kind!r}; known: {', '.join(self.KINDS)}")
        where = f" in {run_dir}" if run_dir is not None else ""
        super().__init__(f"{kind}{where}: {reason}")
        self.kind = kind
        self.reason = reason
        self.run_dir = Path(run_dir) if run_dir is not None else None
        self.returncode = returncode
        self.log_tail = log_tail


class RunDirError(Error, ValueError):
    """A run directory's inputs no longer match the hash it is named by, or are missing."""

    def __init__(self, message: str, path: Path | str | None = None):
        super().__init__(message)
        self.path = Path(path) if path is not None else None


class MissingExtraError(Error, ImportError):
    """An optional feature needs an extra that is not installed; the message says how."""
