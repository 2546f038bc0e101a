"""The rig at the end of a run (no engine): every deck writes each rig mesh where the run
leaves it, and run/paraview.py turns those STL files into ``final_<mesh>.vtp``."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from orchestrator.experiments import REGISTRY
from orchestrator.io.vtk import read_stl_triangles, read_vtp_triangles
from orchestrator.layout import (
    FINAL_DUMP,
    FINAL_VTP,
    RIG_FRAME_SUFFIX,
    final_rig_pattern,
    final_rig_vtp,
    is_final_rig,
)
from orchestrator.run.deck import render_text
from tests.unit.deck_reader import commands
from tests.unit.experiments.test_experiment_contract import default_spec
from tests.unit.specs import experiment_spec

#: The meshes that move in each test with a moving rig (fix move/mesh or a servo).
MOVING = {
    "confined_compression": {"piston"},
    "direct_shear": {f"{part}_{k}" for part in ("lower", "lower_flange", "lid") for k in (1, 2, 3)},
    "lifting_cylinder": {"cylinder"},
    "penetration": {"rod"},
    "rotating_drum": {"drum"},
}


def rig_history(text: str) -> dict[str, dict]:
    """Per mesh fix of the deck: where it is defined, moved, written (final_rig_pattern),
    removed, as command indices, and the indices of every ``run``."""
    deck = commands(text)
    meshes: dict[str, dict] = {}
    runs = [i for i, c in enumerate(deck) if c.name == "run"]
    for i, c in enumerate(deck):
        if c.name == "fix" and len(c.args) > 2 and c.args[2].startswith("mesh/surface"):
            meshes[c.args[0]] = {"at": i, "moves": [], "writes": [], "removed": None}
            if "servo" in c.args[2]:
                meshes[c.args[0]]["moves"].append(i)
        elif c.name == "fix" and len(c.args) > 3 and c.args[2] == "move/mesh":
            meshes[c.args[c.args.index("mesh") + 1]]["moves"].append(i)
        elif c.name == "write_dump" and c.args[1] == "mesh/stl":
            meshes[c.args[3]]["writes"].append((i, c.args))
        elif c.name == "unfix" and c.args[0] in meshes:
            meshes[c.args[0]]["removed"] = i
    end = len(deck)
    for mesh in meshes.values():
        mesh["runs_after_write"] = [
            r
            for r in runs
            for w, _ in mesh["writes"][-1:]
            if w < r < (mesh["removed"] if mesh["removed"] is not None else end)
        ]
    return meshes


@pytest.mark.parametrize("kind", sorted(REGISTRY))
def test_every_deck_writes_each_mesh_where_the_run_leaves_it(kind):
    """Each mesh still in the scene at the end, and each mesh that moved before the deck
    removes it, is written once as final_<mesh>_*.stl with no run between the write and
    the end (or its removal); a mesh removed without moving (a door) needs none: its input
    STL is its last position."""
    text, _, _ = render_text(default_spec(kind))
    meshes = rig_history(text)
    moving = {name for name, m in meshes.items() if m["moves"]}
    assert moving == MOVING.get(kind, set())
    expected = {name for name, m in meshes.items() if m["removed"] is None or m["moves"]}
    assert {name for name, m in meshes.items() if m["writes"]} == expected
    for name in expected:
        (write,) = meshes[name]["writes"]
        assert list(write[1]) == ["all", "mesh/stl", final_rig_pattern(name), name]
        assert write[0] > max([meshes[name]["at"], *meshes[name]["moves"]])
        assert meshes[name]["runs_after_write"] == [], f"{kind}: {name} moves after its write"


def test_the_lifted_cylinder_is_written_at_the_top_of_its_lift_before_it_goes():
    text, scene, _ = render_text(default_spec("lifting_cylinder"))
    deck = commands(text)
    write = next(i for i, c in enumerate(deck) if c.name == "write_dump" and "mesh/stl" in c.args)
    lift_run = max(i for i, c in enumerate(deck[:write]) if c.name == "run")
    assert deck[lift_run].args == (str(scene.variables["lift_steps"]),)
    assert [c.name for c in deck[lift_run + 1 : write]] == ["undump", "undump"]
    removed = next(i for i, c in enumerate(deck) if c.name == "unfix" and c.args == ("cylinder",))
    assert removed > write


def test_every_direct_shear_cell_writes_its_moving_box_and_lid():
    stresses = [1000.0, 2000.0, 3000.0, 4000.0]
    text, _, _ = render_text(experiment_spec("direct_shear", normal_stresses=stresses))
    written = {name for name, m in rig_history(text).items() if m["writes"]}
    assert {f"{part}_4" for part in ("lower", "lower_flange", "upper_flange", "lid")} <= written
    assert not any(name.endswith("_5") for name in written)


def stl(triangles: np.ndarray, name: str = "LIGGGHTS_STL_EXPORT") -> str:
    """ASCII STL as LIGGGHTS's dump mesh/stl writes it."""
    lines = [f"solid {name}"]
    for tri in triangles:
        lines += ["  facet normal 0 0 1", "    outer loop"]
        lines += [f"      vertex {x:g} {y:g} {z:g}" for x, y, z in tri]
        lines += ["    endloop", "  endfacet"]
    return "\n".join([*lines, f"endsolid {name}", ""])


#: Two triangles of a square plate, one corner shared.
PLATE = np.array(
    [
        [[0.0, 0.0, 0.0], [0.01, 0.0, 0.0], [0.01, 0.01, 0.0]],
        [[0.0, 0.0, 0.0], [0.01, 0.01, 0.0], [0.0, 0.01, 0.0]],
    ]
)


def test_the_final_rig_becomes_one_vtp_per_mesh_with_its_triangles_in_order(tmp_path):
    from orchestrator.run.paraview import final_rig, write_final_rig

    moved = PLATE + np.array([0.0, 0.0, 0.02])
    (tmp_path / "plate.stl").write_text(stl(PLATE, "plate"))  # the input: not a final rig
    (tmp_path / "final_lower_flange_1_900.stl").write_text(stl(PLATE))
    (tmp_path / "final_lower_flange_1_1200.stl").write_text(stl(moved))  # the later one wins
    (tmp_path / "final_lid_1_1200.stl").write_text(stl(moved[::-1]))
    (tmp_path / f"lift_cylinder_300{RIG_FRAME_SUFFIX}").write_text(stl(PLATE))  # a series frame
    assert set(final_rig(tmp_path)) == {"lower_flange_1", "lid_1"}
    written = write_final_rig(tmp_path)
    assert written == [final_rig_vtp(tmp_path, "lid_1"), final_rig_vtp(tmp_path, "lower_flange_1")]
    assert [p.name for p in written] == ["final_lid_1.vtp", "final_lower_flange_1.vtp"]
    assert_allclose(read_vtp_triangles(written[1]), moved)
    assert_allclose(read_vtp_triangles(written[0]), moved[::-1])
    assert_allclose(read_stl_triangles(tmp_path / "plate.stl"), PLATE)


def test_final_rig_names_are_told_apart_from_inputs_and_frames():
    for name in ("final_drum_29419.stl", "final_lower_flange_1_7.stl", "final_drum.vtp"):
        assert is_final_rig(name), name
    for name in ("drum.stl", FINAL_VTP, FINAL_DUMP, "final_drum.stl", "lift_cylinder_5.rig.stl"):
        assert not is_final_rig(name), name


def test_pruning_keeps_the_rig_at_the_end_and_a_rerun_clears_it(tmp_path):
    import json

    from orchestrator.run.pipeline import clear_outputs
    from orchestrator.run.rundir import RunDir

    run = tmp_path / "run"
    (run / "paraview" / "lift").mkdir(parents=True)
    (run / "inputs.json").write_text(json.dumps({}))
    (run / "drum.stl").write_text(stl(PLATE, "drum"))
    (run / "final_drum_10.stl").write_text(stl(PLATE))
    (run / "final_drum.vtp").write_text("<VTKFile/>")
    (run / "lift_cylinder_10.rig.stl").write_text(stl(PLATE))
    (run / "paraview" / "lift" / "final_drum.vtp").write_text("<VTKFile/>")  # not the run's
    RunDir(run).prune_dumps("final")
    left = sorted(p.relative_to(run).as_posix() for p in run.rglob("*") if p.is_file())
    assert left == ["drum.stl", "final_drum.vtp", "final_drum_10.stl", "inputs.json"]
    clear_outputs(run)
    left = sorted(p.relative_to(run).as_posix() for p in run.rglob("*") if p.is_file())
    assert left == ["drum.stl", "inputs.json"]


def test_a_mesh_with_cells_other_than_triangles_is_refused(tmp_path):
    from vtkmodules.vtkCommonCore import vtkPoints
    from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkPolyData
    from vtkmodules.vtkIOXML import vtkXMLPolyDataWriter

    from orchestrator.errors import ReadError

    points = vtkPoints()
    for p in [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]:
        points.InsertNextPoint(p)
    quads = vtkCellArray()
    quads.InsertNextCell(4, [0, 1, 2, 3])
    poly = vtkPolyData()
    poly.SetPoints(points)
    poly.SetPolys(quads)
    writer = vtkXMLPolyDataWriter()
    writer.SetFileName(str(tmp_path / "quad.vtp"))
    writer.SetInputData(poly)
    writer.Write()
    with pytest.raises(ReadError, match="not triangles"):
        read_vtp_triangles(tmp_path / "quad.vtp")


def test_a_rig_that_cannot_be_converted_is_a_paraview_warning_of_its_kind(tmp_path):
    """The run's pipeline catches the library's errors (Error, OSError) and keeps the
    measures; the report counts the sentence with the missing final.vtp."""
    from orchestrator.errors import Error
    from orchestrator.layout import FINAL_RIG_VTP_NAMES
    from orchestrator.run.paraview import write_final_rig
    from orchestrator.sweep.run_warnings import warning_kind

    (tmp_path / "final_drum_10.stl").write_text("solid LIGGGHTS_STL_EXPORT\nendsolid\n")
    with pytest.raises(Error, match="no triangles"):
        write_final_rig(tmp_path)
    assert warning_kind(f"no {FINAL_RIG_VTP_NAMES} for ParaView: x") == "no_paraview_output"
