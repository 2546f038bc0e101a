import importlib.util

from tests.conftest import REPO


def load_script():
    spec = importlib.util.spec_from_file_location("make_meshes", REPO / "meshes" / "make_meshes.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_writes_each_rig_mesh_as_ascii_stl_under_its_kind(tmp_path, capsys):
    script = load_script()
    assert script.main(["draw_down", "shear_box", "discharge", "--out", str(tmp_path)]) == 0
    written = sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*.stl"))
    assert written == [
        "discharge/bottom.stl",
        "discharge/shutter.stl",
        "draw_down/door.stl",
        "draw_down/plate.stl",
        "shear_box/ledge.stl",
    ]
    for path in tmp_path.rglob("*.stl"):
        text = path.read_text()
        assert text.startswith("solid ") and "facet normal" in text
    assert str(tmp_path / "draw_down" / "plate.stl") in capsys.readouterr().out


def test_the_committed_meshes_are_what_the_script_writes(tmp_path):
    load_script().main(["draw_down", "shear_box", "discharge", "--out", str(tmp_path)])
    for path in tmp_path.rglob("*.stl"):
        committed = REPO / "meshes" / path.relative_to(tmp_path)
        assert committed.read_text() == path.read_text(), f"run meshes/make_meshes.py: {committed}"
