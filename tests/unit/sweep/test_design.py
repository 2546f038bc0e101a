"""Designs: full factorial, Latin hypercube, Sobol, repeats."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from orchestrator.sweep.design import (
    full_factorial,
    latin_hypercube,
    levels_of,
    parameter_sets,
    repeat_seeds,
    sobol,
)
from orchestrator.workflow.load import load_workflow
from tests.sweep_workflow import workflow_data

NAMES = ["sliding_friction", "rolling_friction", "restitution", "density"]


@st.composite
def bounds_and_levels(draw):
    names = draw(st.lists(st.sampled_from(NAMES), min_size=1, max_size=4, unique=True))
    bounds, levels = {}, {}
    for name in names:
        low = draw(st.floats(-1e3, 1e3, allow_nan=False))
        width = draw(st.floats(1e-3, 1e3, allow_nan=False))
        bounds[name] = (low, low + width)
        levels[name] = draw(st.integers(1, 6))
    return bounds, levels


@given(bounds_and_levels())
def test_a_factorial_is_the_product_of_its_levels_all_inside_the_bounds(case):
    bounds, levels = case
    sets = full_factorial(levels, bounds)
    assert len(sets) == math.prod(levels.values())
    assert len({tuple(sorted(s.items())) for s in sets}) == len(sets)  # all distinct
    for s in sets:
        assert set(s) == set(levels)
        for name, value in s.items():
            low, high = bounds[name]
            assert low <= value <= high
    for name, count in levels.items():  # every level of every parameter is used
        assert len({s[name] for s in sets}) == count


@given(st.lists(st.floats(0, 1, allow_nan=False), min_size=1, max_size=5, unique=True))
def test_a_factorial_takes_listed_values_as_they_are(values):
    sets = full_factorial({"restitution": values, "density": 2}, {"density": (1000.0, 3000.0)})
    assert len(sets) == 2 * len(values)
    assert sorted({s["restitution"] for s in sets}) == pytest.approx(sorted(values), abs=1e-11)


def test_levels_span_the_range_and_one_level_is_the_middle():
    assert levels_of((0.0, 0.5), 4) == [0.0, 0.166666666667, 0.333333333333, 0.5]
    assert levels_of((0.1, 0.3), 1) == [0.2]
    assert levels_of((0.1, 0.7), 3) == [0.1, 0.4, 0.7]  # not 0.39999999999999997


@pytest.mark.parametrize("sample", [latin_hypercube, sobol])
@settings(deadline=None)  # the first call imports scipy.stats
@given(n=st.integers(1, 40), seed=st.integers(0, 2**31))
def test_sampled_designs_have_n_points_inside_the_bounds_and_follow_their_seed(sample, n, seed):
    bounds = {"sliding_friction": (0.2, 0.8), "density": (1500.0, 3000.0)}
    points = sample(bounds, n, seed)
    assert len(points) == n
    for p in points:
        assert 0.2 <= p["sliding_friction"] <= 0.8
        assert 1500.0 <= p["density"] <= 3000.0
    assert sample(bounds, n, seed) == points


@pytest.mark.parametrize("sample", [latin_hypercube, sobol])
def test_another_seed_gives_other_points(sample):
    bounds = {"sliding_friction": (0.0, 1.0)}
    assert sample(bounds, 8, 1) != sample(bounds, 8, 2)


@settings(deadline=None)
@given(n=st.integers(2, 30), seed=st.integers(0, 1000))
def test_a_latin_hypercube_puts_one_point_in_each_stratum_of_every_parameter(n, seed):
    bounds = {"a": (0.0, 1.0), "b": (-2.0, 2.0)}
    points = latin_hypercube(bounds, n, seed)
    for name, (low, high) in bounds.items():
        unit = (np.array([p[name] for p in points]) - low) / (high - low)
        strata = np.minimum((unit * n).astype(int), n - 1)
        assert sorted(strata) == list(range(n))


def test_a_sobol_design_of_a_power_of_two_is_balanced():
    points = sobol({"a": (0.0, 1.0)}, 16, seed=3)
    halves = [p["a"] < 0.5 for p in points]
    assert sum(halves) == 8


def test_repeats_give_distinct_consecutive_seeds():
    assert repeat_seeds(7, 3) == [7, 8, 9]
    assert repeat_seeds(1, 1) == [1]


def test_a_workflow_design_becomes_parameter_sets():
    levels = {"sliding_friction": 2, "rolling_friction": 3}
    workflow = load_workflow(workflow_data(design={"kind": "full_factorial", "levels": levels}))
    sets = parameter_sets(workflow.design, workflow.parameters)
    assert len(sets) == 6
    assert {s["sliding_friction"] for s in sets} == {0.3, 0.6}
    assert {s["rolling_friction"] for s in sets} == {0.1, 0.25, 0.4}


def test_no_design_is_the_single_workflow_point():
    workflow = load_workflow(workflow_data(design=None))
    assert parameter_sets(workflow.design, workflow.parameters) == [{}]


def test_an_lhs_design_samples_every_declared_range_unless_told_which():
    every = load_workflow(workflow_data(design={"kind": "lhs", "n": 5, "seed": 7}))
    sets = parameter_sets(every.design, every.parameters)
    assert len(sets) == 5
    assert all(set(s) == {"sliding_friction", "rolling_friction"} for s in sets)
    design = {"kind": "sobol", "n": 4, "parameters": ["rolling_friction"]}
    one = load_workflow(workflow_data(design=design))
    assert all(set(s) == {"rolling_friction"} for s in parameter_sets(one.design, one.parameters))
