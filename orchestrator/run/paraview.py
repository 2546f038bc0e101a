"""ParaView files of a run: the final frame as ``final.vtp`` and, with
``output.keep_dumps: all``, each multi-frame dump series as ``.vtp`` files and a
``.pvd`` collection whose times are simulated seconds (dump step x time step).

The rig meshes need nothing: the run folder already holds them as STL, which ParaView
opens as they are.
"""

from __future__ import annotations

from pathlib import Path

from orchestrator.io.dump import read_dump, read_dump_frames
from orchestrator.io.vtk import write_pvd, write_vtp
from orchestrator.layout import FINAL_DUMP, FINAL_VTP, series_files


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
        written.append(
            write_pvd([(s * timestep_s, f) for s, f in zip(steps, files, strict=True)], pvd)
        )
    return written
