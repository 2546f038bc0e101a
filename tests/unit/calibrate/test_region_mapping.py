"""While the verdict is ambiguous, GSMC spends part of each batch on the region's undecided
edge (acquire.py, ``map_region``), so the region ends where the bands do, not where the
runs near the answer end."""

import numpy as np
from scipy.stats import qmc

from orchestrator.calibrate import acquire
from orchestrator.calibrate.gsmc import GSMC
from orchestrator.calibrate.space import Space
from orchestrator.calibrate.surrogate import Surface, believed
from orchestrator.workflow.targets import Target
from tests.unit.analytic import SPACE, TRUTH, angle, drive, twin_angle

ONE_MEASURE = {"aor_deg": Target(value=angle(TRUTH), error=0.7)}


def strip_surfaces(runs: int = 8) -> tuple[dict, np.ndarray]:
    """The angle alone over both frictions, from a Sobol start: its band is a strip."""
    space = Space.of(SPACE)
    unit = qmc.Sobol(2, scramble=True, seed=3).random(runs)
    values = np.array([angle(p) for p in space.from_unit(unit)])
    return {"aor_deg": Surface(unit, values)}, unit


def propose(surfaces, observed, map_region: int) -> acquire.Proposal:
    return acquire.propose(
        surfaces,
        ONE_MEASURE,
        {},
        observed=observed,
        ok=np.ones(len(observed), bool),
        complete=observed,
        centre=np.full(2, 0.5),
        q=2,
        rng=np.random.default_rng(5),
        map_region=map_region,
    )


def test_a_mapping_point_is_where_membership_of_the_region_is_least_certain():
    surfaces, observed = strip_surfaces()
    improving = propose(surfaces, observed, map_region=0)
    mapping = propose(surfaces, observed, map_region=1)
    assert (improving.mode, mapping.mode) == ("ei", "ei+map")
    np.testing.assert_allclose(mapping.points[0], improving.points[0])
    first = mapping.points[:1]
    after = {n: believed(s, first, s.predict(first)[0]) for n, s in surfaces.items()}
    cloud = qmc.Sobol(2, scramble=True, seed=11).random(4096)
    doubt = acquire.uncertainty(after, ONE_MEASURE, cloud).max()
    mapped, improved = (
        acquire.uncertainty(after, ONE_MEASURE, p.points[1:])[0] for p in (mapping, improving)
    )
    assert mapped >= 0.9 * doubt
    assert mapped > improved


def test_half_of_each_batch_maps_the_region_only_while_the_verdict_is_ambiguous():
    cal = GSMC(SPACE, ONE_MEASURE, budget=20, batch=2, seed=0)
    assert cal._mapping(2, {"verdict": "ambiguous"}) == 1
    assert cal._mapping(4, {"verdict": "ambiguous"}) == 2
    assert cal._mapping(2, {"verdict": "unique"}) == 0
    assert cal._mapping(2, {"verdict": "no_overlap"}) == 0
    alternating = []
    for _ in range(4):
        alternating.append(cal._mapping(1, {"verdict": "ambiguous"}))
        cal.history.append({})
    assert alternating == [0, 1, 0, 1]


def test_an_ill_posed_pair_maps_its_valley_while_it_is_ambiguous():
    targets = {
        "aor_deg": Target(value=angle(TRUTH), error=0.7),
        "twin_deg": Target(value=twin_angle(TRUTH), error=0.5),
    }
    cal = GSMC(SPACE, targets, budget=16, batch=2, seed=0)
    result = drive(cal)
    assert result.verdict == "ambiguous"
    modes = [h["mode"] for h in cal.history if "mode" in h]
    assert modes and all(m.endswith("+map") or m == "explore" for m in modes), modes
