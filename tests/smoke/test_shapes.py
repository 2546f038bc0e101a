"""Shapes and size distributions on the real engine (issue 10)."""

from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from orchestrator.experiments.base import with_sphere_masses
from orchestrator.io.dump import read_dump
from orchestrator.workflow.load import load_workflow
from tests.conftest import REPO
from tests.smoke.cli_run import run_workflow

pytestmark = pytest.mark.engine

TRI = REPO / "workflows" / "tri_pyramid_smoke.yaml"
SPHERES = REPO / "workflows" / "lifting_cylinder_smoke.yaml"
#: The tri_pyramid smoke deck as spheres without rolling resistance, all else equal.
AS_SPHERES = (
    "material.shape=sphere",
    "material.overlap=null",
    "contact.rolling_friction=0",
    "contact.wall_rolling_friction=0",
)


@pytest.fixture(scope="module")
def heaps(tmp_path_factory) -> dict[str, dict]:
    """200 tri_pyramid clumps and 200 spheres, both without rolling friction, sliding 0.5."""
    return {
        "clumps": run_workflow(TRI, tmp_path_factory.mktemp("clumps"))[0],
        "spheres": run_workflow(TRI, tmp_path_factory.mktemp("spheres"), *AS_SPHERES)[0],
    }


def test_tri_pyramid_clumps_heap_steeper_than_spheres_without_rolling_friction(heaps):
    """One seed suffices. Measured (bench/trend_scatter.py, paired seeds 1-5): clumps
    13.2, 10.3, 14.4, 11.7, 10.9 deg steeper, 12.1 +- 1.7 deg (sd): 5 <= 12.1 - 3 sd = 7.1."""
    clumps, spheres = heaps["clumps"], heaps["spheres"]
    assert clumps["status"] == spheres["status"] == "complete", (clumps, spheres)
    assert clumps["measures"]["heap_formed"] is True
    assert clumps["measures"]["aor_deg"] > spheres["measures"]["aor_deg"] + 5.0, (
        f"clumps {clumps['measures']['aor_deg']:.1f} deg, "
        f"spheres {spheres['measures']['aor_deg']:.1f} deg"
    )


def test_every_clump_reaches_the_final_frame_rigid_with_its_mass_counted_once(heaps):
    material = load_workflow(TRI).material
    frame = read_dump(Path(heaps["clumps"]["run_dir"]) / "final.dump")
    assert len(frame) == 3 * 200
    order = np.argsort(frame.ids)
    triples = frame.positions[order].reshape(200, 3, 3)
    sides = np.linalg.norm(triples - np.roll(triples, 1, axis=1), axis=2)
    assert_allclose(sides, 0.0025, rtol=1e-4)  # 2 (1 - overlap) r apart, still rigid
    masses = with_sphere_masses(frame, material).masses
    clump_mass = material.density * material.clump.volume * material.radius**3
    assert_allclose(masses.sum(), 200 * clump_mass, rtol=0.01)
    assert np.all(frame.positions[:, 2] > 0.0)


@pytest.mark.parametrize(("basis", "fractions"), [("mass", (0.3, 0.7)), ("number", (0.6, 0.4))])
def test_a_two_size_distribution_inserts_the_requested_fractions(tmp_path, basis, fractions):
    classes = ", ".join(
        f"{{radius: {r}, fraction: {f}}}" for r, f in zip((0.002, 0.003), fractions, strict=True)
    )
    (entry,) = run_workflow(
        SPHERES,
        tmp_path,
        "material.radius=null",
        f"material.size_distribution=[{classes}]",
        f"material.size_basis={basis}",
        "experiments.0.geometry.particles=400",
        "experiments.0.geometry.lift_speed=1.0",
    )
    assert entry["status"] == "complete", entry
    frame = read_dump(Path(entry["run_dir"]) / "final.dump")
    assert len(frame) == 400
    small = np.isclose(frame.radii, 0.002)
    assert np.all(small | np.isclose(frame.radii, 0.003))
    weights = frame.masses if basis == "mass" else np.ones(len(frame))
    share = weights[small].sum() / weights.sum()
    assert share == pytest.approx(fractions[0], abs=0.03)
