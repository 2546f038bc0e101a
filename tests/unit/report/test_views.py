"""The side and top view of a frame (report/views.py), read back as pixels: drawn to scale,
and the side view's slab keeps only the cross-section."""

import numpy as np
import pytest
from matplotlib import image

from orchestrator.io.frame import ParticleFrame
from orchestrator.report.views import plot_side_view

R = 0.0025


def frame_of(centres) -> ParticleFrame:
    centres = np.asarray(centres, dtype=float)
    n = len(centres)
    return ParticleFrame(
        ids=np.arange(1, n + 1), types=np.ones(n, int), positions=centres, radii=np.full(n, R)
    )


#: A sparse lattice 0.1 m long (x), 0.05 m high (z) and 0.04 m deep (y): the radius is
#: small against the extents, so the views' ratios are those of the lattice.
LATTICE = [
    (x, y, R + z)
    for x in np.linspace(0.0, 0.1, 11)
    for y in np.linspace(-0.02, 0.02, 5)
    for z in np.linspace(0.0, 0.05, 6)
]
#: A column 0.2 m tall in the lattice's middle, 0.1 m behind it.
COLUMN = [(0.05, 0.1, R + z) for z in np.linspace(0.0, 0.2, 21)]
#: Ten touching spheres in a row along x on the floor: 10 d long, 1 d high.
ROW = [(2 * R * k, 0.0, R) for k in range(10)]


def coloured_boxes(path):
    """Width / height (pixels) of what is coloured (the particles, not axes or text) in the
    side and the top view: the two are split at the widest run of uncoloured columns."""
    rgb = image.imread(path)[..., :3]
    coloured = (rgb.max(axis=2) - rgb.min(axis=2)) > 0.2
    used = np.flatnonzero(coloured.any(axis=0))
    gap = int(np.argmax(np.diff(used)))
    split = (used[gap] + used[gap + 1]) // 2
    ratios = []
    for part in (coloured[:, :split], coloured[:, split:]):
        rows, cols = np.nonzero(part)
        assert len(rows) > 50, "no particles drawn"
        ratios.append((cols.max() - cols.min() + 1) / (rows.max() - rows.min() + 1))
    return ratios


def test_both_views_are_drawn_to_scale(tmp_path):
    path = plot_side_view(frame_of(LATTICE), tmp_path / "lattice.png", title="lattice")
    assert path == tmp_path / "lattice.png"
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    side, top = coloured_boxes(path)
    assert side == pytest.approx(0.105 / 0.055, rel=0.12)  # x over z
    assert top == pytest.approx(0.105 / 0.045, rel=0.12)  # x over y


def test_the_slab_drops_particles_off_the_cross_section_from_the_side_view_only(tmp_path):
    frame = frame_of(LATTICE + COLUMN)
    cloud_side, _ = coloured_boxes(plot_side_view(frame, tmp_path / "cloud.png"))
    slab_side, slab_top = coloured_boxes(plot_side_view(frame, tmp_path / "slab.png", slab=0.02))
    assert cloud_side == pytest.approx(0.105 / 0.205, rel=0.12)  # the column stands out
    assert slab_side == pytest.approx(0.105 / 0.055, rel=0.12)  # the cross-section alone
    assert slab_top == pytest.approx(0.105 / 0.125, rel=0.12)  # from above it is still there


def test_a_single_layer_is_drawn_one_diameter_high(tmp_path):
    side, top = coloured_boxes(plot_side_view(frame_of(ROW), tmp_path / "row.png"))
    assert side == pytest.approx(10.0, rel=0.25)
    assert top == pytest.approx(10.0, rel=0.25)
