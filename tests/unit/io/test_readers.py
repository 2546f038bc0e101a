import numpy as np
import pytest
from numpy.testing import assert_allclose

from orchestrator.errors import ReadError
from orchestrator.io.dump import read_dump, read_dump_frames
from orchestrator.io.series import read_series
from orchestrator.io.vtk import read_vtk


def test_reads_a_real_liggghts_dump(data_dir):
    frame = read_dump(data_dir / "heap_363.dump")
    assert len(frame) == 363
    assert frame.timestep == 54001
    assert_allclose(frame.radii, 0.0025)
    assert frame.masses is not None and frame.velocities is not None
    assert_allclose(frame.masses, 2500 * 4 / 3 * np.pi * 0.0025**3, rtol=1e-4)
    assert (frame.positions[:, 2] - frame.radii).min() > -1e-4


def test_vtk_and_dump_of_the_same_frame_agree(data_dir):
    dump = read_dump(data_dir / "heap_363.dump")
    vtk = read_vtk(data_dir / "heap_363.vtk")
    a = dump.positions[np.argsort(dump.ids)]
    b = vtk.positions[np.argsort(vtk.ids)]
    assert_allclose(a, b, atol=1e-6)
    assert_allclose(np.sort(vtk.radii), np.sort(dump.radii))


def test_several_frames_are_read_in_order(data_dir, tmp_path):
    text = (data_dir / "heap_363.dump").read_text()
    path = tmp_path / "two.dump"
    path.write_text(text + text.replace("54001", "60000", 1))
    frames = read_dump_frames(path)
    assert [f.timestep for f in frames] == [54001, 60000]


def test_a_truncated_dump_is_a_clear_error(data_dir, tmp_path):
    lines = (data_dir / "heap_363.dump").read_text().splitlines()
    path = tmp_path / "cut.dump"
    path.write_text("\n".join(lines[:200]) + "\n")
    with pytest.raises(
        ReadError, match="truncated: frame at step 54001 announces 363 atoms, has 191"
    ):
        read_dump(path)


@pytest.mark.parametrize("reader", [read_dump, read_vtk])
def test_empty_and_missing_files_are_clear_errors(reader, tmp_path):
    empty = tmp_path / "empty"
    empty.write_text("")
    with pytest.raises(ReadError, match="is empty"):
        reader(empty)
    with pytest.raises(ReadError, match="does not exist"):
        reader(tmp_path / "nothing")


def test_series_reader_takes_names_from_the_header(tmp_path):
    path = tmp_path / "mass.txt"
    path.write_text("# time mass_lower\n0.0 0.0\n0.1 0.5\n0.2 1.0\n0.3")
    series = read_series(path)
    assert_allclose(series["time"], [0.0, 0.1, 0.2])
    assert_allclose(series["mass_lower"], [0.0, 0.5, 1.0])
