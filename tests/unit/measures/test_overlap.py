import numpy as np
import pytest
from numpy.testing import assert_allclose

from orchestrator.io.frame import ParticleFrame
from orchestrator.measures.overlap import (
    OVERLAP_WARNING_RATIO,
    max_overlap_ratio,
    overlap_ratios,
    overlap_warning,
)
from orchestrator.run.checks import final_frame_checks


def lattice(spacing: float, radius: float, n: int = 4) -> ParticleFrame:
    """A cubic lattice: every neighbour pair overlaps by 2 r - spacing."""
    axis = np.arange(n) * spacing
    points = np.array(np.meshgrid(axis, axis, axis, indexing="ij")).reshape(3, -1).T
    return ParticleFrame.from_arrays(points, radius)


def test_a_lattice_overlap_is_the_known_ratio():
    r = 0.001
    frame = lattice(spacing=1.96 * r, radius=r)
    assert_allclose(max_overlap_ratio(frame), 0.04, rtol=1e-9)
    # every lattice neighbour touches, diagonals do not: 3 n^2 (n - 1) pairs
    assert len(overlap_ratios(frame)) == 3 * 16 * 3


def test_spheres_that_do_not_touch_give_zero():
    assert max_overlap_ratio(lattice(spacing=2.01e-3, radius=1e-3)) == 0.0
    assert max_overlap_ratio(ParticleFrame.from_arrays(np.zeros((1, 3)), 1e-3)) == 0.0


def test_the_smaller_radius_is_the_scale():
    big, small = 2e-3, 0.5e-3
    overlap = 0.1e-3
    frame = ParticleFrame.from_arrays(
        [[0, 0, 0], [big + small - overlap, 0, 0]], np.array([big, small])
    )
    assert_allclose(max_overlap_ratio(frame), overlap / small)


def test_invariant_to_particle_order_and_translation():
    rng = np.random.default_rng(3)
    points = rng.uniform(0, 0.02, size=(300, 3))
    radii = rng.uniform(0.8e-3, 1.2e-3, size=300)
    frame = ParticleFrame.from_arrays(points, radii)
    order = rng.permutation(300)
    shuffled = ParticleFrame.from_arrays(points[order] + [0.3, -1.0, 0.0], radii[order])
    assert max_overlap_ratio(frame) > 0
    assert_allclose(max_overlap_ratio(shuffled), max_overlap_ratio(frame), rtol=1e-12)


def test_spheres_of_one_body_are_not_contacts():
    frame = ParticleFrame.from_arrays([[0, 0, 0], [1e-3, 0, 0], [3.1e-3, 0, 0]], 1e-3)
    assert_allclose(max_overlap_ratio(frame), 1.0)
    # spheres 0 and 1 form one clump; 1 and 2 do not touch
    assert max_overlap_ratio(frame, bodies=np.array([7, 7, 8])) == 0.0


def test_the_warning_names_the_flag_and_the_threshold():
    assert overlap_warning(OVERLAP_WARNING_RATIO) is None
    text = overlap_warning(0.08)
    assert text.startswith("overlap_too_large")
    assert "8.0 %" in text and "5 %" in text


def write_dump(path, frame: ParticleFrame) -> None:
    rows = "\n".join(
        f"{k + 1} 1 {x:.9g} {y:.9g} {z:.9g} {r:.9g}"
        for k, ((x, y, z), r) in enumerate(zip(frame.positions, frame.radii, strict=True))
    )
    path.write_text(
        f"ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n{len(frame)}\nITEM: BOX BOUNDS ff ff ff\n"
        f"-1 1\n-1 1\n-1 1\nITEM: ATOMS id type x y z radius\n{rows}\n"
    )


@pytest.mark.parametrize(("spacing", "flagged"), [(1.96e-3, False), (1.8e-3, True)])
def test_every_run_gets_the_ratio_and_a_flag_above_five_percent(tmp_path, spacing, flagged):
    write_dump(tmp_path / "final.dump", lattice(spacing, 1e-3, n=3))
    checks = final_frame_checks(tmp_path)
    assert_allclose(checks.measures["max_overlap_ratio"], 2 - spacing / 1e-3, rtol=1e-6)
    assert bool(checks.warnings) is flagged


def test_a_run_without_a_final_frame_gets_no_check(tmp_path):
    checks = final_frame_checks(tmp_path)
    assert checks.measures == {} and checks.warnings == []


def test_clumps_are_not_checked_their_spheres_overlap_by_construction(tmp_path):
    from types import SimpleNamespace

    write_dump(tmp_path / "final.dump", lattice(1.0e-3, 1e-3, n=2))
    clumps = SimpleNamespace(material=SimpleNamespace(shape="tri_pyramid"))
    spheres = SimpleNamespace(material=SimpleNamespace(shape="sphere"))
    assert final_frame_checks(tmp_path, clumps).measures == {}
    assert final_frame_checks(tmp_path, spheres).warnings
