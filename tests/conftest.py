from pathlib import Path

import pytest
from hypothesis import settings
from threadpoolctl import threadpool_limits

REPO = Path(__file__).resolve().parents[1]

# Hypothesis keeps no example database (tests never write into the repo), draws the same
# examples on every run (derandomize: a failure in CI reproduces, and no run finds a new
# one by chance beside the engine runs), and has no per-example deadline (a loaded
# 2-core machine runs engine decks beside the unit tests; time is the suite's budget).
settings.register_profile("demcal", database=None, derandomize=True, deadline=None)
settings.load_profile("demcal")


@pytest.fixture(scope="session", autouse=True)
def one_blas_thread():
    """One BLAS/OpenMP thread per test process (set once the test modules, and so numpy,
    scipy and scikit-learn, are imported). The GP fits and predictions are on matrices of
    a few dozen rows, too small for threads to help; with two pytest workers and engine
    runs beside them on 2 cores, OpenBLAS's threads only contend (the GSMC unit tests ran
    1.5-2x slower). Results are bit-identical. threadpoolctl is scikit-learn's dependency."""
    with threadpool_limits(1):
        yield


@pytest.fixture
def repo() -> Path:
    return REPO


@pytest.fixture
def data_dir() -> Path:
    return REPO / "tests" / "data"


@pytest.fixture
def smoke_workflow(repo) -> Path:
    return repo / "workflows" / "lifting_cylinder_smoke.yaml"
