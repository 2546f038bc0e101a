"""``demcal view RUN_DIR``: the final frame drawn to a PNG, on a real engine dump."""

import shutil

import numpy as np
import pytest
from matplotlib import image

from orchestrator.cli.commands import main
from orchestrator.io.dump import read_dump
from orchestrator.layout import FINAL_DUMP

HEAP = "heap_363.dump"


@pytest.fixture
def run_dir(tmp_path, data_dir):
    folder = tmp_path / "0123456789abcdef"
    folder.mkdir()
    shutil.copy(data_dir / HEAP, folder / FINAL_DUMP)
    return folder


def side_view_ratio(path) -> float:
    """Width over height of the coloured pixels (the particles) of the left (side) view."""
    rgb = image.imread(path)[..., :3]
    coloured = (rgb.max(axis=2) - rgb.min(axis=2)) > 0.2
    rows, cols = np.nonzero(coloured[:, : coloured.shape[1] // 2])
    return (cols.max() - cols.min() + 1) / (rows.max() - rows.min() + 1)


def test_view_draws_the_final_frame_beside_it_by_default_and_prints_the_path(run_dir, capsys):
    assert main(["view", str(run_dir)]) == 0
    written = run_dir / "final.png"
    assert capsys.readouterr().out.strip() == str(written)
    assert written.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the heap to scale: as wide against its height as the frame's spheres, edge to edge
    frame = read_dump(run_dir / FINAL_DUMP)
    x, z, r = frame.positions[:, 0], frame.positions[:, 2], frame.radii
    width, height = np.ptp(np.r_[x - r, x + r]), np.ptp(np.r_[z - r, z + r])
    assert side_view_ratio(written) == pytest.approx(width / height, rel=0.15)


def test_view_writes_where_out_says(run_dir, tmp_path, capsys):
    target = tmp_path / "elsewhere.png"
    assert main(["view", str(run_dir), "--out", str(target)]) == 0
    assert capsys.readouterr().out.strip() == str(target)
    assert target.stat().st_size > 10_000
    assert not (run_dir / "final.png").exists()


def test_view_of_a_folder_without_a_final_frame_is_an_error_naming_it(tmp_path, capsys):
    assert main(["view", str(tmp_path)]) != 0
    err = capsys.readouterr().err
    assert err.startswith("error:") and FINAL_DUMP in err
