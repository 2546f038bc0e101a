"""Run identity: a hash of everything that changes the result, and nothing else."""

import dataclasses
import random

from hypothesis import assume, given, settings
from hypothesis import strategies as st

from orchestrator.run.runspec import build_specs, content_id
from orchestrator.workflow.load import load_workflow
from tests.sweep_workflow import workflow_data

leaves = st.one_of(
    st.integers(-(10**6), 10**6),
    st.floats(allow_nan=False, allow_infinity=False),
    st.text(max_size=8),
    st.booleans(),
    st.none(),
)
documents = st.recursive(
    st.dictionaries(st.text(min_size=1, max_size=6), leaves, min_size=1, max_size=5),
    lambda children: st.dictionaries(
        st.text(min_size=1, max_size=6), st.one_of(leaves, children), min_size=1, max_size=5
    ),
    max_leaves=20,
)


def reordered(data, rng: random.Random):
    """The same document with the keys of every mapping in another order."""
    if not isinstance(data, dict):
        return data
    keys = list(data)
    rng.shuffle(keys)
    return {k: reordered(data[k], rng) for k in keys}


def leaf_paths(data, prefix=()):
    for key, value in data.items():
        if isinstance(value, dict):
            yield from leaf_paths(value, (*prefix, key))
        else:
            yield (*prefix, key)


def changed(value):
    if isinstance(value, bool):
        return not value
    if isinstance(value, int | float):
        return value + 1 if abs(value) < 1e15 else value / 2 + 1
    if isinstance(value, str):
        return value + "x"
    return 0  # None


@given(documents, st.integers(0, 2**32))
def test_key_order_never_changes_the_id(document, shuffle_seed):
    assert content_id(reordered(document, random.Random(shuffle_seed))) == content_id(document)


@given(documents, st.data())
def test_any_value_change_changes_the_id(document, data):
    path = data.draw(st.sampled_from(list(leaf_paths(document))))
    other = reordered(document, random.Random(0))
    node = other
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = changed(node[path[-1]])
    assert content_id(other) != content_id(document)


def spec_of(data: dict, **build):
    (spec,) = build_specs(load_workflow(data), **build)
    return spec


def test_a_run_id_hashes_the_engine_version_and_every_canonical_field():
    # that the version is the installed engine's is tests/smoke/test_run_id.py's to say
    spec = dataclasses.replace(spec_of(workflow_data()), engine_version="LIGGGHTS-PUBLIC 3.8.0")
    canonical = spec.canonical()
    assert canonical["engine"]["version"] == "LIGGGHTS-PUBLIC 3.8.0"
    assert set(canonical) == {
        "run_id_version",
        "experiment",
        "experiment_version",
        "template_sha256",
        "material",
        "contact",
        "geometry",
        "fidelity",
        "seed",
        "engine",
    }
    assert spec.run_id == content_id(canonical)
    assert dataclasses.replace(spec, engine_version="LIGGGHTS-PUBLIC 3.9.9").run_id != spec.run_id
    assert dataclasses.replace(spec, experiment_version=2).run_id != spec.run_id
    assert dataclasses.replace(spec, template_sha256="0" * 64).run_id != spec.run_id


def test_the_label_and_the_order_of_values_do_not_change_the_id():
    values = {"sliding_friction": 0.4, "rolling_friction": 0.2}
    a = spec_of(workflow_data(), values=values)
    b = spec_of(workflow_data(), values=dict(reversed(values.items())))
    data = workflow_data()
    data["experiments"][0]["name"] = "renamed"
    c = spec_of(data, values=values)
    assert a.run_id == b.run_id == c.run_id


@settings(deadline=None, max_examples=40)
@given(
    name=st.sampled_from(["sliding_friction", "rolling_friction", "restitution", "density"]),
    fraction=st.floats(0.05, 0.95),
)
def test_any_parameter_value_changes_the_id(name, fraction):
    scale = (lambda f: 1000.0 + 3000.0 * f) if name == "density" else (lambda f: f)
    assume(scale(fraction) != scale(0.5))
    base = spec_of(workflow_data(), values={name: scale(0.5)})
    other = spec_of(workflow_data(), values={name: scale(fraction)})
    assert other.run_id != base.run_id


def test_seed_geometry_and_fidelity_change_the_id():
    base = spec_of(workflow_data())
    assert spec_of(workflow_data(), seed=2).run_id != base.run_id
    data = workflow_data(fidelity={"timestep_fraction": 0.15, "settle_max_time_s": 1.0})
    assert spec_of(data).run_id != base.run_id
    data = workflow_data()
    data["experiments"][0]["geometry"]["particles"] = 151
    assert spec_of(data).run_id != base.run_id
