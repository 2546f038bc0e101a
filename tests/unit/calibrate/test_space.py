"""The parameter box and its unit cube (calibrate/space.py), directly."""

import numpy as np
import pytest

from orchestrator.calibrate.space import Space
from orchestrator.errors import ConfigError
from orchestrator.inputs.parameters import Range

SPACE = Space.of({"sliding_friction": (0.2, 0.8), "rolling_friction": (0.0, 0.5)})


def test_the_unit_cube_maps_each_range_linearly_in_the_names_order():
    unit = SPACE.to_unit([{"rolling_friction": 0.1, "sliding_friction": 0.65}])
    np.testing.assert_allclose(unit, [[0.75, 0.2]])
    np.testing.assert_allclose(SPACE.to_unit(np.array([[0.2, 0.5], [0.8, 0.0]])), [[0, 1], [1, 0]])
    back = SPACE.from_unit(np.array([0.75, 0.2]))
    assert back == [pytest.approx({"sliding_friction": 0.65, "rolling_friction": 0.1})]
    assert list(back[0]) == ["sliding_friction", "rolling_friction"]
    np.testing.assert_allclose(SPACE.span, [0.6, 0.5])
    assert SPACE.dim == 2


def test_workflow_ranges_give_the_same_box_as_pairs():
    ranges = Space.of({"sliding_friction": Range(low=0.2, high=0.8), "rolling_friction": (0, 0.5)})
    assert ranges.names == SPACE.names
    np.testing.assert_array_equal(ranges.low, SPACE.low)
    np.testing.assert_array_equal(ranges.high, SPACE.high)


@pytest.mark.parametrize("bounds", [(0.5, 0.5), (0.6, 0.2)])
def test_an_empty_or_reversed_range_is_refused_naming_the_parameter(bounds):
    with pytest.raises(ConfigError, match=r"parameters\.rolling_friction: low < high") as info:
        Space.of({"sliding_friction": (0.1, 0.9), "rolling_friction": bounds})
    assert info.value.field == "parameters.rolling_friction"


def test_a_calibration_without_free_parameters_is_refused():
    with pytest.raises(ConfigError, match="at least one free parameter"):
        Space.of({})


def test_contains_includes_the_bounds_and_nothing_outside():
    assert SPACE.contains({"sliding_friction": 0.2, "rolling_friction": 0.5})
    assert SPACE.contains({"sliding_friction": 0.5, "rolling_friction": 0.25})
    assert not SPACE.contains({"sliding_friction": 0.19, "rolling_friction": 0.25})
    assert not SPACE.contains({"sliding_friction": 0.5, "rolling_friction": 0.51})


@pytest.mark.parametrize(("dim", "per_axis"), [(1, 401), (2, 121), (3, 41)])
def test_up_to_three_parameters_the_mesh_is_a_full_grid_with_the_corners(dim, per_axis):
    space = Space.of({f"p{k}": (0.0, 1.0 + k) for k in range(dim)})
    mesh = space.mesh()
    assert mesh.shape == (per_axis**dim, dim)
    for axis in range(dim):
        levels = np.unique(mesh[:, axis])
        np.testing.assert_allclose(levels, np.linspace(0, 1, per_axis))
    assert len(np.unique(mesh, axis=0)) == len(mesh)
    assert space.mesh(5).shape == (5**dim, dim)


def test_above_three_parameters_the_mesh_is_a_fixed_space_filling_cloud():
    space = Space.of({f"p{k}": (0.0, 1.0) for k in range(4)})
    mesh = space.mesh()
    assert mesh.shape == (2**14, 4)
    assert mesh.min() >= 0.0 and mesh.max() < 1.0
    np.testing.assert_array_equal(mesh, space.mesh())  # the same cloud every time
    # space filling: every axis' quarters hold a quarter of the points each
    for axis in range(4):
        counts = np.histogram(mesh[:, axis], bins=4, range=(0, 1))[0]
        np.testing.assert_allclose(counts / len(mesh), 0.25, atol=0.01)
