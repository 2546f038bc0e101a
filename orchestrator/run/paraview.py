"""ParaView files of a run: the final frame as ``final.vtp`` and, with
``output.keep_dumps: all``, each multi-frame dump series as ``.vtp`` files and a
``.pvd`` collection whose times are simulated seconds (dump step x time step). A deck
that also dumps a moving rig mesh beside a series (``<series>_<mesh>_<step>.rig.stl``,
templates' ``series`` macro) gets each mesh frame as a part of the same collection, so
the rig moves with the particles.

The rig meshes at their start position need nothing: the run folder holds them as STL,
which ParaView opens as they are.
"""

from __future__ import annotations

from pathlib import Path

from orchestrator.io.dump import read_dump, read_dump_frames
from orchestrator.io.vtk import stl_to_vtp, write_pvd, write_vtp
from orchestrator.layout import FINAL_DUMP, FINAL_VTP, RIG_FRAME_SUFFIX, series_files


def write_final_vtp(run_dir: Path) -> Path:
    """``final.vtp`` from the run's ``final.dump``."""
    run_dir = Path(run_dir)
    return write_vtp(read_dump(run_dir / FINAL_DUMP), run_dir / FINAL_VTP)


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
