"""ParaView files of a run: the final frame as ``final.vtp`` and, with
``output.keep_dumps: all``, each multi-frame dump series as ``.vtp`` files and a
``.pvd`` collection whose times are simulated seconds (dump step x time step). A deck
that also dumps a moving rig mesh beside a series (``<series>_<mesh>_<step>.rig.stl``,
templates' ``series`` macro) gets each mesh frame as a part of the same collection, so
the rig moves with the particles.

The rig at the end of a run: the deck writes each mesh where the run left it
(``final_<mesh>_<step>.stl``, templates' ``final_rig`` macro; a mesh removed before the
end, such as the lifted cylinder, at its last position), and ``write_final_rig`` turns each
into ``final_<mesh>.vtp`` beside ``final.vtp``. The input ``<mesh>.stl`` files are the rig
where the deck reads it, before anything moves.
"""

from __future__ import annotations

from pathlib import Path

from orchestrator.io.dump import read_dump, read_dump_frames
from orchestrator.io.vtk import stl_to_vtp, write_pvd, write_vtp
from orchestrator.layout import (
    FINAL_DUMP,
    FINAL_RIG_PREFIX,
    FINAL_RIG_STL_SUFFIX,
    FINAL_VTP,
    RIG_FRAME_SUFFIX,
    final_rig_vtp,
    series_files,
)


def write_final_vtp(run_dir: Path) -> Path:
    """``final.vtp`` from the run's ``final.dump``."""
    run_dir = Path(run_dir)
    return write_vtp(read_dump(run_dir / FINAL_DUMP), run_dir / FINAL_VTP)


def final_rig(run_dir: Path) -> dict[str, Path]:
    """mesh -> its STL at the end of the run (the latest step if a mesh was written twice)."""
    found: dict[str, tuple[int, Path]] = {}
    for path in Path(run_dir).glob(f"{FINAL_RIG_PREFIX}*{FINAL_RIG_STL_SUFFIX}"):
        stem = path.name[len(FINAL_RIG_PREFIX) : -len(FINAL_RIG_STL_SUFFIX)]
        mesh, _, step = stem.rpartition("_")
        if mesh and step.isdigit() and int(step) >= found.get(mesh, (-1, path))[0]:
            found[mesh] = (int(step), path)
    return {mesh: path for mesh, (_, path) in sorted(found.items())}


def write_final_rig(run_dir: Path) -> list[Path]:
    """``final_<mesh>.vtp`` of every rig mesh the deck wrote at the end of the run."""
    return [
        stl_to_vtp(stl, final_rig_vtp(run_dir, mesh)) for mesh, stl in final_rig(run_dir).items()
    ]


def write_series(run_dir: Path, timestep_s: float) -> list[Path]:
    """A ``.pvd`` per dump file of two frames or more (the final dump is one frame);
    the collections written."""
    run_dir = Path(run_dir)
    written = []
    for dump in sorted(run_dir.glob("*.dump")):
        if dump.name == FINAL_DUMP:
            continue
        frames = read_dump_frames(dump)
        if len(frames) < 2:
            continue
        steps = [frame.timestep or 0 for frame in frames]
        pvd, files = series_files(run_dir, dump.stem, steps)
        files[0].parent.mkdir(parents=True, exist_ok=True)
        for frame, file in zip(frames, files, strict=True):
            write_vtp(frame, file)
        entries = [(s * timestep_s, f, 0) for s, f in zip(steps, files, strict=True)]
        for part, (mesh, frames_at) in enumerate(sorted(rig_frames(run_dir, dump.stem).items())):
            for step, stl in sorted(frames_at.items()):
                vtp = files[0].parent / f"{mesh}_{step:012d}.vtp"
                entries.append((step * timestep_s, stl_to_vtp(stl, vtp), part + 1))
        written.append(write_pvd(sorted(entries, key=lambda e: (e[2], e[0])), pvd))
    return written


def rig_frames(run_dir: Path, series: str) -> dict[str, dict[int, Path]]:
    """mesh -> step -> its STL frame, of the rig meshes dumped beside ``series``."""
    found: dict[str, dict[int, Path]] = {}
    for path in Path(run_dir).glob(f"{series}_*{RIG_FRAME_SUFFIX}"):
        stem = path.name[len(series) + 1 : -len(RIG_FRAME_SUFFIX)]
        mesh, _, step = stem.rpartition("_")
        if mesh and step.isdigit():
            found.setdefault(mesh, {})[int(step)] = path
    return found
