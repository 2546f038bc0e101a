"""The sweep parts of the workflow schema: design, executor, output."""

from pathlib import Path

import pytest

from orchestrator.errors import ConfigError
from orchestrator.workflow.load import load_workflow
from tests.sweep_workflow import workflow_data


def error_of(**changes) -> ConfigError:
    with pytest.raises(ConfigError) as info:
        load_workflow(workflow_data(**changes))
    return info.value


@pytest.mark.parametrize(
    ("design", "field", "words"),
    [
        ({"kind": "grid", "n": 3}, "design.kind", "'full_factorial', 'lhs' or 'sobol'"),
        ({"kind": "full_factorial"}, "design.levels", "needs levels"),
        ({"kind": "lhs"}, "design.n", "needs n"),
        ({"kind": "lhs", "n": 4, "levels": {"x": 2}}, "design.levels", "takes: n, seed"),
        ({"kind": "lhs", "n": 4, "sed": 1}, "design.sed", "did you mean 'seed'"),
        (
            {"kind": "full_factorial", "levels": {"restitution": 3}},
            "design.levels.restitution",
            "has no range",
        ),
        (
            {"kind": "full_factorial", "levels": {"rolling_friction": [0.2, 0.9]}},
            "design.levels.rolling_friction",
            "0.9 lies outside parameters.rolling_friction [0.1, 0.4]",
        ),
        (
            {"kind": "full_factorial", "levels": {"restitution": [0.5, 1.5]}},
            "design.levels.restitution",
            "less than or equal to 1",
        ),
        (
            {"kind": "full_factorial", "levels": {"rolling_friction": 0}},
            "design.levels.rolling_friction",
            "at least 1 level, got 0",
        ),
        (
            {"kind": "full_factorial", "levels": {"rolling_friction": [0.2, 0.2]}},
            "design.levels.rolling_friction",
            "distinct",
        ),
        (
            {"kind": "sobol", "n": 4, "parameters": ["rolling_fricton"]},
            "design.parameters",
            "did you mean 'rolling_friction'",
        ),
        ({"kind": "lhs", "n": 4, "repeats": 0}, "design.repeats", "greater than or equal to 1"),
    ],
)
def test_a_bad_design_names_its_field_and_what_is_allowed(design, field, words):
    error = error_of(design=design)
    assert error.field == field
    assert field in str(error) and words in str(error)


def test_listed_values_need_no_range():
    design = {"kind": "full_factorial", "levels": {"restitution": [0.4, 0.6]}, "repeats": 2}
    workflow = load_workflow(workflow_data(design=design))
    assert workflow.design.levels == {"restitution": [0.4, 0.6]}
    assert workflow.design.repeats == 2


@pytest.mark.parametrize(
    ("executor", "field", "words"),
    [
        ({"kind": "local", "scheduler": "tcp://h:8786"}, "executor.scheduler", "only a dask"),
        ({"kind": "dask", "pool": "process"}, "executor.pool", "only a local"),
        ({"kind": "dask", "cluster": "slurm"}, "executor.workers", "needs the number"),
        (
            {"kind": "dask", "scheduler": "tcp://h:8786", "cluster": "local"},
            "executor.scheduler",
            "not both",
        ),
        ({"kind": "local", "worker": 2}, "executor.worker", "did you mean 'workers'"),
        ({"kind": "local", "workers": 0}, "executor.workers", "greater than or equal to 1"),
    ],
)
def test_a_bad_executor_names_its_field(executor, field, words):
    error = error_of(executor=executor)
    assert error.field == field
    assert words in str(error)


def test_output_takes_a_path_or_a_mapping_with_keep_dumps():
    assert load_workflow(workflow_data(output="somewhere/x")).output_dir == Path("somewhere/x")
    plain = load_workflow(workflow_data())
    assert plain.output_dir == Path("runs/sweep-test") and plain.keep_dumps == "final"
    full = load_workflow(workflow_data(output={"dir": "o", "keep_dumps": "all"}))
    assert (full.output_dir, full.keep_dumps) == (Path("o"), "all")
    error = error_of(output={"dir": "o", "keep_dumps": "some"})
    assert error.field == "output.keep_dumps" and "'final' or 'all'" in str(error)
    assert "did you mean 'dir'" in str(error_of(output={"dri": "o"}))
