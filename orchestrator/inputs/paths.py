"""Paths a workflow names: the output folder and the engine executable.

Output folders are resolved (``~``, symlinks, ``..``) and refused inside the system's
own folders, so that a shared workflow with ``output: /etc/...`` cannot write there.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

from orchestrator.errors import ConfigError

log = logging.getLogger(__name__)

#: System folders no output goes into (with everything below them), and why.
SYSTEM_DIRS = {
    "/etc": "system configuration",
    "/usr": "installed software",
    "/bin": "system programs",
    "/sbin": "system programs",
    "/lib": "system libraries",
    "/lib32": "system libraries",
    "/lib64": "system libraries",
    "/libx32": "system libraries",
    "/boot": "the boot loader and kernels",
    "/dev": "device files",
    "/proc": "the kernel's process view",
    "/sys": "the kernel's device view",
    "/run": "runtime state of system services",
    "/var": "system state (only /var/tmp is for users)",
}
#: Folders below a refused one that are meant for users' files.
ALLOWED_BELOW = ("/var/tmp",)


def _under(path: Path, folder: str) -> bool:
    return path == Path(folder) or Path(folder) in path.parents


def system_folder(path: Path) -> tuple[str, str] | None:
    """The refused system folder that holds the resolved ``path`` and why, else None."""
    if path == Path(path.anchor):
        return path.anchor, "the file system's root"
    if any(_under(path, allowed) for allowed in ALLOWED_BELOW):
        return None
    for folder, why in SYSTEM_DIRS.items():
        if _under(path, folder) or any(_under(path, str(p)) for p in _resolved(folder)):
            return folder, why
    return None


def _resolved(folder: str) -> list[Path]:
    """``folder`` as the machine resolves it (``/lib`` is often a link to ``/usr/lib``)."""
    real = Path(os.path.realpath(folder))
    return [real] if str(real) != folder else []


def output_refusal(path: str | Path) -> str | None:
    """Why ``path`` may not be an output folder (no path, a system folder), else None."""
    text = str(path)
    if not text.strip():
        return f"an output folder is a path, got {text!r}"
    if any(ch in text for ch in "\x00\n\r"):
        return f"an output folder has no control characters, got {text!r}"
    resolved = resolved_folder(text)
    refused = system_folder(resolved)
    if refused is None:
        return None
    folder, why = refused
    shown = f"{text!r}" if str(resolved) == text else f"{text!r} (resolves to {resolved})"
    return (
        f"refusing to write into {folder} ({why}), got {shown}; "
        "choose a folder of your own, e.g. runs/<name> or /var/tmp/<name>"
    )


def resolved_folder(path: str | Path) -> Path:
    """``path`` absolute, with ``~``, ``..`` and symbolic links resolved."""
    return Path(os.path.realpath(Path(path).expanduser()))


def output_directory(path: str | Path, field: str = "output.dir") -> Path:
    """``path`` resolved to an absolute folder, refused inside a system folder."""
    reason = output_refusal(path)
    if reason is not None:
        raise ConfigError(f"{field}: {reason}", field=field)
    return resolved_folder(path)


def inside(target: Path, folder: Path, field: str) -> Path:
    """``target`` resolved, refused unless it lies inside the resolved ``folder``."""
    base = Path(os.path.realpath(folder))
    resolved = Path(os.path.realpath(target))
    if resolved != base and base not in resolved.parents:
        raise ConfigError(
            f"{field}: {target} resolves to {resolved}, outside the output folder {base}",
            field=field,
        )
    return resolved


def check_executable(value: str, field: str) -> str:
    """An engine program: a bare name looked up on PATH, or an absolute path."""
    if not value or value != value.strip() or any(ord(ch) < 32 or ch == "\x7f" for ch in value):
        raise ValueError(
            "an executable is a bare name looked up on PATH (liggghts) or an absolute path "
            f"(/opt/liggghts/bin/lmp), without spaces around it or control characters, "
            f"got {value!r}"
        )
    if "/" in value and not value.startswith("/"):
        raise ValueError(
            "an executable is a bare name looked up on PATH (liggghts) or an absolute path "
            f"(/opt/liggghts/bin/lmp), not a relative path, got {value!r}; the engine runs "
            "inside each run's folder, where a relative path would point elsewhere"
        )
    return value
