"""Run directories: ``OUT/runs/<run id>/``, named by the hash of their inputs.

A run directory holds its immutable inputs (``spec.json``, the rendered deck, the rig
meshes, ``render.json`` with the time step and warnings, and ``inputs.json``, the
sha256 of each) apart from its results (``result.json``,
the engine log and streams, the retained dumps), which a re-run clears. Creating one is
atomic (written aside, then renamed) and safe to do twice; opening one checks that
``spec.json`` still hashes to the directory's name and that no input file changed.
"""

from __future__ import annotations

import contextlib
import hashlib
import itertools
import json
import logging
import os
import shutil
import signal
import time
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from orchestrator.errors import RunDirError
from orchestrator.layout import (
    DECK_NAME,
    FINAL_DUMP,
    FINAL_VTP,
    INPUTS_NAME,
    LOG_NAME,
    RENDER_NAME,
    RIG_FRAME_SUFFIX,
    RUN_RESULT_NAME,
    SPEC_NAME,
    STDERR_NAME,
    STDOUT_NAME,
    is_final_rig,
)
from orchestrator.run.deck import RenderedDeck, render
from orchestrator.run.runspec import content_id

if TYPE_CHECKING:
    from orchestrator.run.runspec import RunSpec

log = logging.getLogger(__name__)

#: What rendering found besides the files: the time step and the scene's warnings.
#: Frames of particle data; all but the final frame go unless ``keep_dumps: all``.
DUMP_SUFFIXES = (".dump", ".vtk", ".vtu", ".vtp", ".pvd", ".liggghts")


def spec_text(spec: RunSpec) -> str:
    """``spec.json`` exactly as the runner writes it."""
    return json.dumps(spec.canonical(), indent=2, sort_keys=True)


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@dataclass(frozen=True)
class RunDir:
    path: Path

    @property
    def run_id(self) -> str:
        return self.path.name

    @classmethod
    def create(cls, root: Path, spec: RunSpec) -> RunDir:
        """The run directory of ``spec`` under ``root``, written now if it does not exist.

        The inputs are rendered every time; an existing directory whose inputs differ
        from the fresh ones is an error (an experiment's code changed without a new
        ``version``, so its cached results would no longer match their id).
        """
        target = Path(root) / spec.run_id
        target.parent.mkdir(parents=True, exist_ok=True)
        scratch = target.parent / f".new-{spec.run_id[:16]}-{uuid.uuid4().hex[:8]}"
        try:
            scratch.mkdir()
            (scratch / SPEC_NAME).write_text(spec_text(spec))
            rendered = render(spec, scratch)
            facts = {"timestep": rendered.timestep, "warnings": rendered.warnings}
            (scratch / RENDER_NAME).write_text(json.dumps(facts, indent=2))
            manifest = {p.name: _sha256(p) for p in sorted(scratch.iterdir())}
            (scratch / INPUTS_NAME).write_text(json.dumps(manifest, indent=2, sort_keys=True))
            if not target.exists():
                with contextlib.suppress(OSError):  # another process may make it first
                    scratch.rename(target)
        finally:
            shutil.rmtree(scratch, ignore_errors=True)
        run = cls.open(target)
        stored = run.manifest()
        changed = sorted(
            k for k in manifest.keys() | stored.keys() if manifest.get(k) != stored.get(k)
        )
        if changed:
            raise RunDirError(
                f"run directory {target}: {', '.join(changed)} rendered now differ from the "
                f"stored inputs although the run id is the same; the {spec.experiment} "
                "experiment changed without a new version: raise its version (or remove "
                "the directory)",
                target,
            )
        return run

    @classmethod
    def open(cls, path: Path) -> RunDir:
        """An existing run directory, after checking its inputs against its name."""
        path = Path(path)
        run = cls(path)
        try:
            spec = json.loads((path / SPEC_NAME).read_text())
            manifest = json.loads((path / INPUTS_NAME).read_text())
        except FileNotFoundError as exc:
            raise RunDirError(
                f"run directory {path}: {Path(exc.filename).name} is missing; it was not "
                "made by a sweep or was damaged; remove it to run it again",
                path,
            ) from None
        except json.JSONDecodeError as exc:
            raise RunDirError(f"run directory {path}: unreadable inputs: {exc}", path) from None
        actual = content_id(spec)
        if actual != path.name:
            raise RunDirError(
                f"run directory {path}: {SPEC_NAME} hashes to {actual[:12]}..., not to the "
                "directory's name; its inputs were changed; remove it to run it again",
                path,
            )
        for name, digest in manifest.items():
            file = path / name
            if not file.is_file() or _sha256(file) != digest:
                raise RunDirError(
                    f"run directory {path}: input {name} is missing or changed since the run "
                    "was created; remove the directory to run it again",
                    path,
                )
        return run

    def manifest(self) -> dict[str, str]:
        """Input file name -> sha256, as recorded when the directory was made."""
        return json.loads((self.path / INPUTS_NAME).read_text())

    def prepared(self) -> RenderedDeck:
        """The stored deck as the runner takes it, so that a worker never renders again."""
        facts = json.loads((self.path / RENDER_NAME).read_text())
        return RenderedDeck(self.path, self.path / DECK_NAME, facts["timestep"], facts["warnings"])

    def inputs(self) -> set[str]:
        return set(self.manifest()) | {INPUTS_NAME}

    def result(self) -> dict[str, Any] | None:
        try:
            return json.loads((self.path / RUN_RESULT_NAME).read_text())
        except (FileNotFoundError, json.JSONDecodeError):
            return None

    def clear_results(self) -> None:
        """Remove everything but the inputs, before the run starts again."""
        keep = self.inputs()
        for entry in self.path.iterdir():
            if entry.name in keep:
                continue
            if entry.is_dir():
                shutil.rmtree(entry)
            else:
                entry.unlink()

    def prune_dumps(self, keep_dumps: str) -> int:
        """Delete every dump frame but the final one and the rig at the end (``final.vtp``,
        ``final_<mesh>.vtp``; ``keep_dumps: final``); bytes freed."""
        if keep_dumps == "all":
            return 0
        keep = self.inputs() | {
            FINAL_DUMP,
            FINAL_VTP,
            LOG_NAME,
            STDOUT_NAME,
            STDERR_NAME,
            RUN_RESULT_NAME,
        }
        freed = 0
        for file in self.path.rglob("*"):
            final_rig = file.parent == self.path and is_final_rig(file.name)
            if file.is_file() and file.name not in keep and _is_dump(file) and not final_rig:
                freed += file.stat().st_size
                file.unlink()
        return freed

    def disk_usage(self) -> int:
        return sum(f.stat().st_size for f in self.path.rglob("*") if f.is_file())

    def engine_processes(self) -> list[int]:
        """Engines still running this directory's deck (left by a killed sweep); Linux only.

        A process counts when its working directory is this one and its command line
        reads ``-in deck.in``, so a shell that merely sits here is left alone.
        """
        here = self.path.resolve()
        found = []
        for entry in Path("/proc").iterdir() if Path("/proc").is_dir() else []:
            if not entry.name.isdigit():
                continue
            try:
                if Path(os.readlink(entry / "cwd")) != here:
                    continue
                argv = (entry / "cmdline").read_bytes().split(b"\0")
            except OSError:
                continue
            if _runs_deck(argv):
                found.append(int(entry.name))
        return found

    def stop_engines(self, grace_s: float = 5.0) -> list[int]:
        """Terminate the engines still running here (SIGTERM, then SIGKILL); their pids."""
        pids = self.engine_processes()
        for pid in pids:
            log.warning("%s: stopping engine process %d left by an earlier sweep", self, pid)
            _signal(pid, signal.SIGTERM)
        deadline = time.monotonic() + grace_s
        while self.engine_processes() and time.monotonic() < deadline:
            time.sleep(0.05)
        for pid in self.engine_processes():
            _signal(pid, signal.SIGKILL)
        return pids

    def __str__(self) -> str:
        return f"run {self.run_id[:12]}"


def _runs_deck(argv: list[bytes]) -> bool:
    deck = DECK_NAME.encode()
    return any(a == b"-in" and b == deck for a, b in itertools.pairwise(argv))


def _is_dump(file: Path) -> bool:
    return (
        file.suffix in DUMP_SUFFIXES
        or file.name.startswith("dump")
        or file.name.endswith(RIG_FRAME_SUFFIX)
    )


def _signal(pid: int, sig: int) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.kill(pid, sig)
