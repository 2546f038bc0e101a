"""Reader for the legacy VTK files of LIGGGHTS ``dump custom/vtk``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from orchestrator.errors import ReadError
from orchestrator.io.frame import ParticleFrame


def read_vtk(path: str | Path) -> ParticleFrame:
    """A particle frame from a legacy ``.vtk`` polydata file with per-point arrays."""
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOLegacy import vtkGenericDataObjectReader

    path = Path(path)
    if not path.exists():
        raise ReadError(f"VTK file {path} does not exist", path)
    if path.stat().st_size == 0:
        raise ReadError(f"VTK file {path} is empty", path)
    reader = vtkGenericDataObjectReader()
    reader.SetFileName(str(path))
    reader.ReadAllScalarsOn()
    reader.ReadAllVectorsOn()
    reader.ReadAllFieldsOn()
    reader.Update()
    data = reader.GetOutput()
    if data is None or data.GetPoints() is None or data.GetNumberOfPoints() == 0:
        raise ReadError(f"VTK file {path} holds no points (truncated or not a particle dump)", path)
    positions = vtk_to_numpy(data.GetPoints().GetData()).astype(float)
    n = len(positions)
    point_data = data.GetPointData()
    arrays = {}
    for k in range(point_data.GetNumberOfArrays()):
        array = point_data.GetArray(k)
        if array is not None:
            arrays[point_data.GetArrayName(k)] = vtk_to_numpy(array)
    if "radius" not in arrays:
        raise ReadError(f"VTK file {path} has no 'radius' point array", path)
    for name, values in arrays.items():
        if len(values) != n:
            raise ReadError(
                f"VTK file {path}: array {name!r} has {len(values)} of {n} values", path
            )
    velocity = arrays.get("v")
    if velocity is None and {"vx", "vy", "vz"} <= arrays.keys():
        velocity = np.column_stack([arrays["vx"], arrays["vy"], arrays["vz"]])
    return ParticleFrame(
        ids=arrays["id"].astype(np.int64) if "id" in arrays else np.arange(1, n + 1),
        types=arrays["type"].astype(np.int64) if "type" in arrays else np.ones(n, dtype=int),
        positions=positions,
        radii=np.asarray(arrays["radius"], dtype=float),
        velocities=None if velocity is None else np.asarray(velocity, dtype=float),
        masses=np.asarray(arrays["mass"], dtype=float) if "mass" in arrays else None,
    )
