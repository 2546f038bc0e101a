import pytest

from orchestrator.calibrate.density import (
    DensityRun,
    calibrate_density,
    next_density,
    solve_density,
)
from orchestrator.errors import ConfigError


def bed(packing):
    """A fake bulk-density run whose packing fraction follows ``packing(density)``."""
    calls = []

    def measure(density):
        calls.append(density)
        phi = packing(density)
        return DensityRun(density=density, bulk_density=density * phi, packing_fraction=phi)

    return measure, calls


def test_next_density_is_exact_for_a_constant_packing():
    assert next_density(2500.0, 1500.0, 1800.0) == pytest.approx(3000.0)


def test_a_constant_packing_converges_in_two_runs():
    measure, calls = bed(lambda rho: 0.6)
    solution = solve_density(measure, 2500.0, 1650.0, 5.0)
    assert solution.converged
    assert calls == [2500.0, pytest.approx(2750.0)]
    assert solution.density == pytest.approx(2750.0)


def test_a_weakly_density_dependent_packing_converges_within_the_band():
    measure, calls = bed(lambda rho: 0.6 - 1e-5 * (rho - 2500.0))
    solution = solve_density(measure, 2000.0, 1700.0, 2.0)
    assert solution.converged
    assert abs(solution.runs[-1].bulk_density - 1700.0) <= 2.0
    assert len(calls) <= 4


def test_starting_inside_the_band_needs_one_run():
    measure, calls = bed(lambda rho: 0.6)
    assert solve_density(measure, 2500.0, 1502.0, 5.0).converged
    assert len(calls) == 1


def test_the_bounds_clip_the_next_density_and_the_solution_reports_no_convergence():
    measure, calls = bed(lambda rho: 0.6)
    solution = solve_density(measure, 2500.0, 3000.0, 5.0, max_runs=3, bounds=(1000.0, 4000.0))
    assert calls == [2500.0, 4000.0, 4000.0]
    assert not solution.converged
    assert solution.to_json()["converged"] is False
    assert "NOT converged" in solution.describe()


def test_max_runs_below_one_is_refused():
    measure, _ = bed(lambda rho: 0.6)
    with pytest.raises(ConfigError, match="at least 1"):
        solve_density(measure, 2500.0, 1500.0, 5.0, max_runs=0)


def test_a_workflow_without_a_bulk_density_target_is_refused_before_any_run(repo):
    source = repo / "workflows" / "lifting_cylinder_smoke.yaml"
    with pytest.raises(ConfigError, match="needs exactly one bulk_density experiment"):
        calibrate_density(source)
