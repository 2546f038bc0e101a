"""The correlation judge on constructed seed values: whether a rung's change from the low
to the high set follows its reference's, and the fidelities block chosen from it."""

import math

import pytest

from orchestrator.fidelity.correlation import (
    FOLLOWS,
    OUT_OF_SCALE,
    REFERENCE_UNRESOLVED,
    UNRESOLVED,
    WRONG_SIGN,
    Change,
    as_given_verdicts,
    choose_fidelities,
    correlate,
    following,
    level_name,
)
from orchestrator.fidelity.judge import SeedValues
from orchestrator.fidelity.ladder import Rung
from orchestrator.fidelity.recommend import judge_ladder
from orchestrator.workflow.configs import FidelityLadderConfig

SCATTER = (-0.2, 0.0, 0.2)  # three seeds: standard error of a mean 0.2 / sqrt(3)


def seeds(mean: float, steps: float = 1000.0, scatter=SCATTER, complete=None) -> SeedValues:
    values = [mean + d for d in scatter]
    n = len(values) if complete is None else complete
    return SeedValues(
        complete=n,
        failures={} if n == len(values) else {"lost_atoms": len(values) - n},
        wall_time_s=[1.0] * n,
        loop_time_s=[1.0] * n,
        particle_steps=[steps] * n,
        measures={"aor_deg": values[:n], "max_overlap_ratio": [0.01] * n},
    )


REFERENCE = (seeds(20.0), seeds(30.0))  # change +10, se ~0.16


def judged(low: float, high: float, reference=REFERENCE, scatter=SCATTER):
    return following(
        "aor_deg", seeds(low, scatter=scatter), seeds(high, scatter=scatter), *reference
    )


def test_a_change_and_its_standard_error_come_from_the_seeds():
    change = Change.of([19.8, 20.0, 20.2], [29.8, 30.0, 30.2])
    assert change.delta == pytest.approx(10.0)
    assert change.se == pytest.approx(math.sqrt(2 * 0.04 / 3))
    assert change.resolved
    assert not Change.of([20.0], [30.0]).resolved  # one seed: no standard error


def test_a_rung_with_a_smaller_change_of_the_same_sign_follows():
    f = judged(21.0, 28.0)
    assert f.rho == pytest.approx(0.7)
    assert (f.status, f.follows) == (FOLLOWS, "yes")


def test_a_rung_whose_change_has_the_wrong_sign_does_not_follow():
    f = judged(30.0, 25.0)
    assert f.rho == pytest.approx(-0.5)
    assert (f.status, f.follows) == (WRONG_SIGN, "no")


def test_a_rung_with_rho_0_3_does_not_follow_though_resolved_and_of_the_right_sign():
    f = judged(20.0, 23.0)
    assert f.rung.resolved and f.rho == pytest.approx(0.3)
    assert (f.status, f.follows) == (OUT_OF_SCALE, "no")
    assert judged(20.0, 45.0).status == OUT_OF_SCALE  # rho 2.5: too steep as well


def test_an_unresolved_reference_is_reported_as_such_never_as_a_pass():
    noisy = (-2.0, 0.0, 2.0)  # se of the change 1.6
    reference = (seeds(20.0, scatter=noisy), seeds(20.5, scatter=noisy))
    f = judged(20.0, 20.5, reference=reference)  # rho 1.0, yet nothing is resolved
    assert f.rho == pytest.approx(1.0)
    assert (f.status, f.follows) == (REFERENCE_UNRESOLVED, "unresolved")
    assert "reference unresolved" in f.shown()


def test_an_unresolved_rung_is_not_a_pass_either():
    f = judged(20.0, 27.0, scatter=(-5.0, 0.0, 5.0))  # change 7 +- 4.1
    assert (f.status, f.follows) == (UNRESOLVED, "unresolved")


RUNGS = [
    Rung(f"p{n}", "particles", {"experiment.geometry.particles": n}, reference=n == 800)
    for n in (100, 200, 400, 800)
]
REFERENCES = {"particles": "p800"}
#: Each rung's mean (low, high): p100's change is 2 (rho 0.2), p200's and p400's follow.
MEANS = {"p100": (21.0, 23.0), "p200": (20.5, 27.5), "p400": (20.2, 29.2), "p800": (20.0, 30.0)}


def ladder_values(**means):
    """(set, rung) -> seed values at MEANS changed by ``means``; cost ~ particles."""
    out = {}
    for name, (low, high) in (MEANS | means).items():
        steps = float(name[1:]) * 1000
        out[("low", name)] = seeds(low, steps)
        out[("high", name)] = seeds(high, steps)
    return out


def correlations(**means):
    return correlate(RUNGS, ladder_values(**means), REFERENCES, ["aor_deg"], 3)


def test_the_cheap_level_is_the_cheapest_rung_that_follows_and_the_faithful_the_deck_as_given():
    found = correlations()
    assert [c.follows for c in found] == [False, True, True, True]
    assert found[0].measures["aor_deg"].status == OUT_OF_SCALE
    choice = choose_fidelities(found, as_given={"particles": "p800"}, rejected={})
    cheap, faithful = choice.levels
    assert (cheap.name, cheap.overrides) == ("p200", {"experiment.geometry.particles": 200})
    assert cheap.particle_steps == 200_000
    assert (faithful.name, faithful.overrides) == ("p800", {"experiment.geometry.particles": 800})


def test_the_faithful_level_is_the_reference_when_the_ladder_rejected_the_deck_as_given():
    kept = choose_fidelities(correlations(), as_given={"particles": "p400"}, rejected={})
    assert [lv.rung for lv in kept.levels] == ["p200", "p400"]
    choice = choose_fidelities(
        correlations(),
        as_given={"particles": "p400"},
        rejected={"particles": "p400 at high: aor_deg -1.5 +- 0.16"},
    )
    assert [lv.rung for lv in choice.levels] == ["p200", "p800"]
    assert "rejected" in choice.notes[0]


def test_without_a_rung_that_is_cheaper_and_follows_the_reason_names_measure_and_rho():
    found = correlations(p200=(30.0, 25.0), p400=(20.0, 21.0))
    choice = choose_fidelities(found, as_given={"particles": "p400"}, rejected={})
    assert choice.levels is None
    assert "p100: aor_deg: rho out of range" in choice.reason and "rho 0.2" in choice.reason
    assert "p200: aor_deg: wrong sign" in choice.reason
    assert "p400: aor_deg: rho out of range" not in choice.reason  # it is the faithful level


def test_a_rung_with_failed_seeds_is_not_a_cheap_level():
    values = ladder_values()
    values[("high", "p200")] = seeds(27.5, 200_000.0, complete=2)
    found = correlate(RUNGS, values, REFERENCES, ["aor_deg"], 3)
    choice = choose_fidelities(found, as_given={"particles": "p800"}, rejected={})
    assert not found[1].complete and found[1].follows  # it follows, but on two seeds
    assert choice.cheap.rung == "p400"


def test_the_as_given_rung_is_rejected_when_it_is_out_of_tolerance_at_any_set():
    values = ladder_values(p400=(20.1, 31.5))  # 1.5 deg off the reference at high
    judgements = {
        s: judge_ladder(
            RUNGS,
            {r.name: values[(s, r.name)] for r in RUNGS},
            None,
            measures={"aor_deg": "deg"},
            targets={"aor_deg": 1.0},
            ladder=FidelityLadderConfig(),
            seeds=3,
            as_given={"p400"},
        )
        for s in ("low", "high")
    }
    as_given, rejected = as_given_verdicts(judgements)
    assert as_given == {"particles": "p400"}
    assert list(rejected) == ["particles"] and rejected["particles"].startswith("p400 at high")


def test_a_rung_name_becomes_a_level_token():
    assert level_name("youngs_modulus=1e+08") == "youngs_modulus_1e_08"
    assert level_name("lift=0.0125") == "lift_0.0125"


def test_a_deck_as_given_that_is_no_rung_is_the_faithful_level_with_no_overrides_and_a_note():
    choice = choose_fidelities(correlations(), as_given={}, rejected={})
    cheap, faithful = choice.levels
    assert cheap.rung == "p200"
    assert (faithful.name, faithful.overrides, faithful.rung) == ("as_given", {}, None)
    assert "no rung is the deck as given" in choice.notes[0]
