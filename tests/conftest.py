from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture
def repo() -> Path:
    return REPO


@pytest.fixture
def data_dir() -> Path:
    return REPO / "tests" / "data"


@pytest.fixture
def smoke_workflow(repo) -> Path:
    return repo / "workflows" / "lifting_cylinder_smoke.yaml"
