"""VTK: a reader for the legacy files of LIGGGHTS ``dump custom/vtk``, and writers of
the XML PolyData (``.vtp``) and collections (``.pvd``) that ParaView opens."""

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


#: The point-data arrays ``write_vtp`` writes, as ParaView lists them.
VTP_ARRAYS = ("radius", "velocity", "type", "id", "mass", "clump_id")


def write_vtp(frame: ParticleFrame, path: str | Path) -> Path:
    """``frame`` as VTK XML PolyData: a vertex per particle, with the point-data arrays
    radius, velocity (3 components), type, id, and mass and clump_id when the frame has
    them. Doubles and 64-bit integers, so that every value reads back as dumped."""
    from vtkmodules.util.numpy_support import numpy_to_vtk, numpy_to_vtkIdTypeArray
    from vtkmodules.vtkCommonCore import VTK_DOUBLE, VTK_LONG_LONG, vtkPoints
    from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkPolyData
    from vtkmodules.vtkIOXML import vtkXMLPolyDataWriter

    path = Path(path)
    n = len(frame)
    points = vtkPoints()
    points.SetData(numpy_to_vtk(np.ascontiguousarray(frame.positions, dtype=float), deep=True))
    cells = vtkCellArray()
    offsets = numpy_to_vtkIdTypeArray(np.arange(n + 1, dtype=np.int64), deep=True)
    connectivity = numpy_to_vtkIdTypeArray(np.arange(n, dtype=np.int64), deep=True)
    cells.SetData(offsets, connectivity)
    poly = vtkPolyData()
    poly.SetPoints(points)
    poly.SetVerts(cells)
    arrays = {
        "radius": (frame.radii, VTK_DOUBLE),
        "velocity": (frame.velocities, VTK_DOUBLE),
        "type": (frame.types, VTK_LONG_LONG),
        "id": (frame.ids, VTK_LONG_LONG),
        "mass": (frame.masses, VTK_DOUBLE),
        "clump_id": (frame.clump_ids, VTK_LONG_LONG),
    }
    point_data = poly.GetPointData()
    for name, (values, kind) in arrays.items():
        if values is None:
            continue
        dtype = np.float64 if kind == VTK_DOUBLE else np.int64
        array = numpy_to_vtk(np.ascontiguousarray(values, dtype=dtype), deep=True, array_type=kind)
        array.SetName(name)
        point_data.AddArray(array)
    point_data.SetActiveScalars("radius")
    if frame.velocities is not None:
        point_data.SetActiveVectors("velocity")
    writer = vtkXMLPolyDataWriter()
    writer.SetFileName(str(path))
    writer.SetInputData(poly)
    writer.SetDataModeToBinary()
    if not writer.Write():
        raise OSError(f"vtk could not write {path}")
    return path


def stl_to_vtp(stl: str | Path, path: str | Path) -> Path:
    """A rig mesh frame (STL, as LIGGGHTS's ``dump mesh/stl`` writes it) as VTK XML PolyData."""
    from vtkmodules.vtkIOGeometry import vtkSTLReader
    from vtkmodules.vtkIOXML import vtkXMLPolyDataWriter

    reader = vtkSTLReader()
    reader.SetFileName(str(stl))
    reader.Update()
    if reader.GetOutput().GetNumberOfCells() == 0:
        raise ReadError(f"rig frame {stl} holds no triangles", Path(stl))
    writer = vtkXMLPolyDataWriter()
    writer.SetFileName(str(path))
    writer.SetInputData(reader.GetOutput())
    writer.SetDataModeToBinary()
    if not writer.Write():
        raise OSError(f"vtk could not write {path}")
    return Path(path)


def read_vtp_points(path: str | Path) -> np.ndarray:
    """The points of a VTK XML PolyData file, (n, 3)."""
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOXML import vtkXMLPolyDataReader

    reader = vtkXMLPolyDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    points = reader.GetOutput().GetPoints()
    if points is None:
        raise ReadError(f"{path} holds no points", Path(path))
    return vtk_to_numpy(points.GetData()).astype(float)


def read_stl_triangles(path: str | Path) -> np.ndarray:
    """The triangles of an STL file in file order, (n, 3, 3): n triangles of 3 corners.

    Corners are not merged, so that two STL files of one mesh (an input and LIGGGHTS's
    ``dump mesh/stl`` of it after a move) compare triangle by triangle: a single-process
    run dumps the triangles in the input's order (measured: drum, piston, shear boxes,
    cylinder); over several MPI ranks the dump gathers them rank by rank, the same
    triangles in another order (measured: 128 of 128 on 2 ranks)."""
    from vtkmodules.vtkIOGeometry import vtkSTLReader

    reader = vtkSTLReader()
    reader.SetFileName(str(path))
    reader.MergingOff()
    reader.Update()
    triangles = _triangles(reader.GetOutput())
    if len(triangles) == 0:
        raise ReadError(f"STL file {path} holds no triangles", Path(path))
    return triangles


def read_vtp_triangles(path: str | Path) -> np.ndarray:
    """The triangles of a VTK XML PolyData file in cell order, (n, 3, 3)."""
    from vtkmodules.vtkIOXML import vtkXMLPolyDataReader

    reader = vtkXMLPolyDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    triangles = _triangles(reader.GetOutput())
    if len(triangles) == 0:
        raise ReadError(f"{path} holds no triangles", Path(path))
    return triangles


def _triangles(poly) -> np.ndarray:
    from vtkmodules.util.numpy_support import vtk_to_numpy

    if poly is None or poly.GetPoints() is None or poly.GetPolys().GetNumberOfCells() == 0:
        return np.empty((0, 3, 3))
    points = vtk_to_numpy(poly.GetPoints().GetData()).astype(float)
    polys = poly.GetPolys()
    offsets = vtk_to_numpy(polys.GetOffsetsArray())
    if np.any(np.diff(offsets) != 3):
        raise ReadError("the mesh has cells that are not triangles")
    return points[vtk_to_numpy(polys.GetConnectivityArray()).reshape(-1, 3)]


def write_pvd(entries, path: str | Path) -> Path:
    """A ParaView collection: ``entries`` are (time in s, file) or (time in s, file, part)
    tuples (part 0 the particles, 1 on the rig meshes), files written relative to the
    collection's folder so that the run folder can move."""
    path = Path(path)
    lines = [
        '<?xml version="1.0"?>',
        '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
        "  <Collection>",
    ]
    for time, file, *part in entries:
        relative = Path(file).relative_to(path.parent) if Path(file).is_absolute() else file
        lines.append(
            f'    <DataSet timestep="{float(time)!r}" part="{part[0] if part else 0}" '
            f'file="{relative}"/>'
        )
    lines += ["  </Collection>", "</VTKFile>", ""]
    path.write_text("\n".join(lines))
    return path
