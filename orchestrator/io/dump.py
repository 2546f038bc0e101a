"""Reader for LIGGGHTS ``dump custom`` text files."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from orchestrator.errors import ReadError
from orchestrator.io.frame import ParticleFrame

REQUIRED_COLUMNS = ("id", "type", "x", "y", "z", "radius")
#: Columns that may carry a sphere's multi-sphere body id (LIGGGHTS' id_multisphere).
CLUMP_COLUMNS = ("id_multisphere", "f_id_multisphere", "clump_id")


def read_dump(path: str | Path) -> ParticleFrame:
    """The last frame of a ``dump custom`` file with at least id type x y z radius."""
    frames = read_dump_frames(path)
    return frames[-1]


def read_dump_frames(path: str | Path) -> list[ParticleFrame]:
    path = Path(path)
    try:
        lines = path.read_text().splitlines()
    except FileNotFoundError:
        raise ReadError(f"dump file {path} does not exist", path) from None
    if not lines:
        raise ReadError(f"dump file {path} is empty", path)
    frames = []
    i = 0
    while i < len(lines):
        if not lines[i].startswith("ITEM: TIMESTEP"):
            raise ReadError(f"{path}:{i + 1}: expected 'ITEM: TIMESTEP', got {lines[i]!r}", path)
        try:
            timestep = int(lines[i + 1])
            count = int(lines[i + 3])
            header = lines[i + 8]
        except (IndexError, ValueError):
            raise ReadError(f"{path}: truncated frame header at line {i + 1}", path) from None
        if not header.startswith("ITEM: ATOMS"):
            raise ReadError(f"{path}:{i + 9}: expected 'ITEM: ATOMS ...', got {header!r}", path)
        columns = header.split()[2:]
        missing = [c for c in REQUIRED_COLUMNS if c not in columns]
        if missing:
            raise ReadError(f"{path}: dump lacks columns {', '.join(missing)}", path)
        body = lines[i + 9 : i + 9 + count]
        if len(body) < count:
            raise ReadError(
                f"{path}: truncated: frame at step {timestep} announces {count} atoms, "
                f"has {len(body)}",
                path,
            )
        try:
            data = np.array([row.split() for row in body], dtype=float).reshape(count, -1)
        except ValueError:
            raise ReadError(f"{path}: malformed atom rows at step {timestep}", path) from None
        if data.shape[1] != len(columns):
            raise ReadError(
                f"{path}: rows have {data.shape[1]} values, header names {len(columns)}", path
            )
        frames.append(_frame(data, columns, timestep))
        i += 9 + count
    return frames


def _frame(data: np.ndarray, columns: list[str], timestep: int) -> ParticleFrame:
    col = {name: data[:, k] for k, name in enumerate(columns)}
    has = set(columns)
    return ParticleFrame(
        ids=col["id"].astype(np.int64),
        types=col["type"].astype(np.int64),
        positions=np.column_stack([col["x"], col["y"], col["z"]]),
        radii=col["radius"].copy(),
        velocities=np.column_stack([col["vx"], col["vy"], col["vz"]])
        if {"vx", "vy", "vz"} <= has
        else None,
        masses=col["mass"].copy() if "mass" in has else None,
        timestep=timestep,
        clump_ids=next(
            (col[c].astype(np.int64) for c in CLUMP_COLUMNS if c in has),
            None,
        ),
    )
