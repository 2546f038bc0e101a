"""Run identity on the machine's engine: the version it reports is part of every run id."""

import re

import pytest

from orchestrator.run.engine import engine_version
from orchestrator.run.runspec import build_specs
from orchestrator.workflow.load import load_workflow
from tests.sweep_workflow import workflow_data

pytestmark = pytest.mark.engine


def test_a_run_id_hashes_the_installed_engines_version():
    data = workflow_data()
    (spec,) = build_specs(load_workflow(data))
    version = engine_version(data["engine"]["executable"])
    assert re.fullmatch(r"LIGGGHTS\S* \d+\.\d+(\.\d+)?.*", version), version
    assert spec.engine_version == version
    assert spec.canonical()["engine"]["version"] == version
