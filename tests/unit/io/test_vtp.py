"""ParaView output: every array of a written .vtp reads back equal to the engine's dump."""

import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from orchestrator.io.dump import read_dump, read_dump_frames
from orchestrator.io.frame import ParticleFrame
from orchestrator.io.vtk import write_pvd, write_vtp
from orchestrator.layout import FINAL_DUMP, FINAL_VTP, RENDER_NAME, series_files


def read_back(path):
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOXML import vtkXMLPolyDataReader

    reader = vtkXMLPolyDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    poly = reader.GetOutput()
    data = poly.GetPointData()
    arrays = {
        data.GetArrayName(k): vtk_to_numpy(data.GetArray(k))
        for k in range(data.GetNumberOfArrays())
    }
    return poly, vtk_to_numpy(poly.GetPoints().GetData()), arrays


def dump_columns(path):
    """The last frame's columns as the text says them, independently of read_dump."""
    lines = path.read_text().splitlines()
    start = max(k for k, line in enumerate(lines) if line.startswith("ITEM: ATOMS"))
    columns = lines[start].split()[2:]
    count = int(lines[start - 5])
    rows = np.array([r.split() for r in lines[start + 1 : start + 1 + count]], dtype=float)
    return {c: rows[:, k] for k, c in enumerate(columns)}


def test_every_array_of_the_final_frame_reads_back_as_dumped(data_dir, tmp_path):
    dump = data_dir / "heap_363.dump"
    path = write_vtp(read_dump(dump), tmp_path / "final.vtp")
    poly, points, arrays = read_back(path)
    text = dump_columns(dump)
    assert poly.GetNumberOfPoints() == 363
    assert poly.GetNumberOfVerts() == 363  # a vertex per particle: ParaView draws them
    assert sorted(arrays) == ["id", "mass", "radius", "type", "velocity"]
    assert_allclose(points, np.column_stack([text["x"], text["y"], text["z"]]), rtol=0, atol=0)
    assert_allclose(arrays["radius"], text["radius"], rtol=0, atol=0)
    assert_allclose(arrays["mass"], text["mass"], rtol=0, atol=0)
    assert arrays["velocity"].shape == (363, 3)
    assert_allclose(
        arrays["velocity"], np.column_stack([text["vx"], text["vy"], text["vz"]]), rtol=0, atol=0
    )
    assert_array_equal(arrays["id"], text["id"].astype(np.int64))
    assert_array_equal(arrays["type"], text["type"].astype(np.int64))
    assert arrays["id"].dtype == np.int64


def test_a_clump_id_column_becomes_a_clump_id_array(data_dir, tmp_path):
    lines = (data_dir / "heap_363.dump").read_text().splitlines()
    header = next(k for k, line in enumerate(lines) if line.startswith("ITEM: ATOMS"))
    lines[header] = lines[header].rstrip() + " id_multisphere"
    bodies = [(k // 3) + 1 for k in range(363)]
    for k in range(363):
        lines[header + 1 + k] = lines[header + 1 + k].rstrip() + f" {bodies[k]}"
    dump = tmp_path / "clumps.dump"
    dump.write_text("\n".join(lines) + "\n")
    frame = read_dump(dump)
    assert_array_equal(frame.clump_ids, bodies)
    _, _, arrays = read_back(write_vtp(frame, tmp_path / "clumps.vtp"))
    assert_array_equal(arrays["clump_id"], bodies)


def test_a_frame_without_velocities_or_masses_writes_what_it_has(tmp_path):
    frame = ParticleFrame.from_arrays(np.array([[0.0, 0.0, 0.0], [1.0, 2.0, 3.0]]), 0.5)
    _, points, arrays = read_back(write_vtp(frame, tmp_path / "two.vtp"))
    assert sorted(arrays) == ["id", "radius", "type"]
    assert_allclose(points[1], [1.0, 2.0, 3.0])


def test_a_pvd_lists_each_frame_at_its_simulated_time(tmp_path):
    files = [tmp_path / "s" / f"{k}.vtp" for k in range(3)]
    pvd = write_pvd([(0.0, files[0]), (0.25, files[1]), (0.5, files[2])], tmp_path / "s.pvd")
    sets = ET.parse(pvd).getroot().find("Collection").findall("DataSet")
    assert [float(s.get("timestep")) for s in sets] == [0.0, 0.25, 0.5]
    assert [s.get("file") for s in sets] == ["s/0.vtp", "s/1.vtp", "s/2.vtp"]  # relative


def frames_dump(data_dir, steps):
    """A multi-frame dump like rotating_drum's frames.dump: the heap at several steps."""
    text = (data_dir / "heap_363.dump").read_text().splitlines()
    frames = []
    for k, step in enumerate(steps):
        lines = list(text)
        lines[1] = str(step)
        header = next(j for j, line in enumerate(lines) if line.startswith("ITEM: ATOMS"))
        for j in range(header + 1, header + 364):  # shift z so that frames differ
            cells = lines[j].split()
            cells[4] = repr(float(cells[4]) + 0.01 * k)
            lines[j] = " ".join(cells)
        frames.append("\n".join(lines))
    return "\n".join(frames) + "\n"


def test_a_runs_dump_series_becomes_a_pvd_in_simulated_seconds(data_dir, tmp_path):
    from orchestrator.run.paraview import write_final_vtp, write_series

    run = tmp_path / "run"
    run.mkdir()
    (run / FINAL_DUMP).write_text((data_dir / "heap_363.dump").read_text())
    steps = [1000, 2000, 3000]
    (run / "frames.dump").write_text(frames_dump(data_dir, steps))
    (run / "filled.dump").write_text((data_dir / "heap_363.dump").read_text())  # one frame
    write_final_vtp(run)
    assert (run / FINAL_VTP).is_file()
    written = write_series(run, timestep_s=2.5e-5)
    pvd, files = series_files(run, "frames", steps)
    assert written == [pvd]  # the one-frame dump and the final dump are no series
    sets = ET.parse(pvd).getroot().find("Collection").findall("DataSet")
    assert [float(s.get("timestep")) for s in sets] == pytest.approx([0.025, 0.05, 0.075])
    dumped = read_dump_frames(run / "frames.dump")
    for s, file, frame in zip(sets, files, dumped, strict=True):
        assert (pvd.parent / s.get("file")) == file
        _, points, arrays = read_back(file)
        assert_allclose(points, frame.positions, rtol=0, atol=0)
        assert_allclose(arrays["velocity"], frame.velocities, rtol=0, atol=0)


def rig_stl(z: float) -> str:
    """One triangle at height ``z``, as LIGGGHTS's dump mesh/stl writes a mesh frame."""
    corners = [(0.0, 0.0, z), (0.01, 0.0, z), (0.0, 0.01, z + 0.02)]
    vertices = "".join(f"      vertex {x} {y} {c}\n" for x, y, c in corners)
    return (
        "solid LIGGGHTS_STL_EXPORT\n  facet normal 0 -1 0\n    outer loop\n"
        f"{vertices}    endloop\n  endfacet\nendsolid LIGGGHTS_STL_EXPORT\n"
    )


def test_a_rig_mesh_dumped_beside_a_series_moves_in_the_same_collection(data_dir, tmp_path):
    """The lifting cylinder's lift: particles as part 0, the cylinder's frames as part 1
    at the same simulated times, each mesh frame at its dumped height."""
    from orchestrator.io.vtk import read_vtp_points
    from orchestrator.layout import RIG_FRAME_SUFFIX
    from orchestrator.run.paraview import write_series

    run = tmp_path / "run"
    run.mkdir()
    steps = [100, 200, 300]
    (run / "lift.dump").write_text(frames_dump(data_dir, steps))
    for k, step in enumerate(steps):
        (run / f"lift_cylinder_{step}{RIG_FRAME_SUFFIX}").write_text(rig_stl(0.005 * k))
    (pvd,) = write_series(run, timestep_s=1e-3)
    sets = ET.parse(pvd).getroot().find("Collection").findall("DataSet")
    parts = {}
    for s in sets:
        parts.setdefault(s.get("part"), []).append((float(s.get("timestep")), s.get("file")))
    assert [t for t, _ in parts["0"]] == pytest.approx([0.1, 0.2, 0.3])
    assert [t for t, _ in parts["1"]] == pytest.approx([0.1, 0.2, 0.3])
    lows = [read_vtp_points(pvd.parent / f)[:, 2].min() for _, f in parts["1"]]
    assert lows == pytest.approx([0.0, 0.005, 0.01])


def test_the_lifting_cylinder_deck_dumps_the_cylinder_beside_the_particles_while_it_lifts():
    from orchestrator.layout import RIG_FRAME_SUFFIX, rig_frame_pattern
    from orchestrator.run.deck import render_text
    from orchestrator.run.runspec import build_specs
    from orchestrator.workflow.load import load_workflow
    from tests.conftest import REPO

    (spec,) = build_specs(load_workflow(REPO / "workflows" / "lifting_cylinder_smoke.yaml"))
    deck = render_text(spec)[0].splitlines()
    start = deck.index(next(line for line in deck if line.startswith("fix lift all move/mesh")))
    stop = deck.index("unfix lift")
    during = [line for line in deck[start:stop] if line.startswith(("dump", "undump", "run"))]
    particles, cylinder, run, *undumps = during
    every = particles.split()[4]
    assert particles.split()[:5] == ["dump", "lift", "all", "custom", every]
    assert particles.split()[5] == "lift.dump"
    assert cylinder.split() == [
        "dump", "lift_cylinder", "all", "mesh/stl", every,
        rig_frame_pattern("lift", "cylinder"), "cylinder",
    ]  # fmt: skip
    assert cylinder.split()[5].endswith(RIG_FRAME_SUFFIX)
    lift_steps = int(run.split()[1])
    assert 8 <= lift_steps // int(every) <= 11  # about ten frames of the lift
    assert undumps == ["undump lift", "undump lift_cylinder"]


def test_pruning_keeps_final_vtp_and_drops_the_series(data_dir, tmp_path):
    from orchestrator.run.paraview import write_final_vtp, write_series
    from orchestrator.run.rundir import RunDir

    run = tmp_path / "run"
    run.mkdir()
    (run / "inputs.json").write_text(json.dumps({}))
    (run / FINAL_DUMP).write_text((data_dir / "heap_363.dump").read_text())
    (run / "frames.dump").write_text(frames_dump(data_dir, [10, 20]))
    (run / "frames_cylinder_10.rig.stl").write_text(rig_stl(0.0))
    (run / "frames_cylinder_20.rig.stl").write_text(rig_stl(0.01))
    write_final_vtp(run)
    write_series(run, 1e-5)
    RunDir(run).prune_dumps("final")
    left = sorted(p.relative_to(run).as_posix() for p in run.rglob("*") if p.is_file())
    assert left == [FINAL_DUMP, FINAL_VTP, "inputs.json"]


def test_a_sweep_worker_writes_the_series_only_with_keep_dumps_all(data_dir, tmp_path, monkeypatch):
    """The worker, after a complete run: final.vtp always, the series with keep_dumps all."""
    import orchestrator.run.worker as worker
    from orchestrator.run.paraview import write_final_vtp
    from orchestrator.run.pipeline import RunResult

    def fake_execute(spec, path, stop=None, prepared=None):
        (path / FINAL_DUMP).write_text((data_dir / "heap_363.dump").read_text())
        (path / "frames.dump").write_text(frames_dump(data_dir, [100, 200]))
        write_final_vtp(path)
        return RunResult("id", "rotating_drum", "drum", {}, 1, "complete", run_dir=str(path))

    class FakeRun:
        def __init__(self, path):
            self.path = path

        def prepared(self):
            return type(
                "P", (), {"timestep": json.loads((self.path / RENDER_NAME).read_text())["timestep"]}
            )()

        def prune_dumps(self, keep):
            return 0 if keep == "all" else pytest.fail("only keep_dumps: all is run here")

    class FakeRunDir(FakeRun):
        @classmethod
        def open(cls, path):
            return cls(path)

    monkeypatch.setattr(worker, "execute", fake_execute)
    monkeypatch.setattr(worker, "RunDir", FakeRunDir)
    spec = type("S", (), {"engine": type("E", (), {"executable": "x"})(), "engine_version": "v"})()
    monkeypatch.setattr(worker, "engine_version", lambda exe: "v")
    run = tmp_path / "run"
    run.mkdir()
    (run / RENDER_NAME).write_text(json.dumps({"timestep": 1e-4, "warnings": []}))
    outcome = worker.run_task(spec, str(run), "all", None)
    assert outcome.result.status == "complete"
    pvd, files = series_files(run, "frames", [100, 200])
    sets = ET.parse(pvd).getroot().find("Collection").findall("DataSet")
    assert [float(s.get("timestep")) for s in sets] == pytest.approx([0.01, 0.02])
    assert all(f.is_file() for f in files)


def test_real_clump_output_carries_each_sphere_body_id_into_the_vtp(data_dir, tmp_path):
    """tri_pyramid_200.dump is LIGGGHTS 3.8.0's final frame of workflows/tri_pyramid_smoke
    (200 clumps of 3 spheres, r = 2.5 mm, overlap 0.5): every body id holds 3 spheres,
    pairwise 2 r (1 - overlap) apart as the clump template says (rigid bodies), and the
    vtp's clump_id array is the dumped id_multisphere column."""
    from orchestrator.workflow.load import load_workflow
    from tests.conftest import REPO

    material = load_workflow(REPO / "workflows" / "tri_pyramid_smoke.yaml").material
    dump = data_dir / "tri_pyramid_200.dump"
    frame = read_dump(dump)
    bodies, counts = np.unique(frame.clump_ids, return_counts=True)
    assert len(bodies) == 200 and set(counts) == {3}
    spacing = 2 * material.radius * (1 - material.overlap)
    for body in bodies:
        p = frame.positions[frame.clump_ids == body]
        gaps = [np.linalg.norm(p[i] - p[j]) for i, j in ((0, 1), (0, 2), (1, 2))]
        assert_allclose(gaps, spacing, rtol=1e-4)
    _, _, arrays = read_back(write_vtp(frame, tmp_path / "final.vtp"))
    assert_array_equal(arrays["clump_id"], dump_columns(dump)["id_multisphere"].astype(int))


def test_clump_decks_dump_the_body_id_and_sphere_decks_do_not():
    from orchestrator.run.deck import render_text
    from orchestrator.run.runspec import build_specs
    from orchestrator.workflow.load import load_workflow
    from tests.conftest import REPO

    for name, clumps in (("tri_pyramid_smoke", True), ("lifting_cylinder_smoke", False)):
        (spec,) = build_specs(load_workflow(REPO / "workflows" / f"{name}.yaml"))
        text = render_text(spec)[0]
        final = next(line for line in text.splitlines() if f"custom {FINAL_DUMP}" in line)
        assert final.endswith(" id_multisphere") == clumps, name
