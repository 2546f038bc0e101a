from pathlib import Path

import pytest
from hypothesis import settings

REPO = Path(__file__).resolve().parents[1]

# Hypothesis keeps no example database: tests never write into the repo.
settings.register_profile("demcal", database=None)
settings.load_profile("demcal")


@pytest.fixture
def repo() -> Path:
    return REPO


@pytest.fixture
def data_dir() -> Path:
    return REPO / "tests" / "data"


@pytest.fixture
def smoke_workflow(repo) -> Path:
    return repo / "workflows" / "lifting_cylinder_smoke.yaml"
