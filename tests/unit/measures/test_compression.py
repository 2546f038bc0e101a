import numpy as np
import pytest
from numpy.testing import assert_allclose

from orchestrator.errors import ConfigError, MeasureError
from orchestrator.measures.compression import compression_curve
from orchestrator.workflow.load import load_workflow
from tests.unit.synthetic import compression_series

AREA = np.pi * 0.025**2
HEIGHT = 0.05


def measure(series, **window):
    return compression_curve(
        series["travel"], series["force"], series["phase"], area=AREA, bed_height=HEIGHT, **window
    )


def test_recovers_both_moduli_peak_and_residual_strain_of_straight_branches():
    series = compression_series(2e5, 8e5, peak_stress=5e3, area=AREA, bed_height=HEIGHT)
    curve = measure(series)
    assert_allclose(curve.bulk_stiffness_loading_pa, 2e5, rtol=1e-9)
    assert_allclose(curve.bulk_stiffness_unloading_pa, 8e5, rtol=1e-9)
    assert_allclose(curve.max_stress_pa, 5e3)
    assert_allclose(curve.max_strain, 5e3 / 2e5)
    assert_allclose(curve.residual_strain, 5e3 / 2e5 - 5e3 / 8e5, atol=1e-4)


def test_the_fit_window_picks_the_tangent_of_a_curved_branch():
    # sigma = A eps^2 on loading: the tangent at stress s is 2 sqrt(A s).
    strain = np.linspace(0.0, 0.1, 2001)
    stress = 5e5 * strain**2
    series = {"travel": strain * HEIGHT, "force": stress * AREA, "phase": np.ones_like(strain)}
    peak = stress.max()
    curve = measure(series, fit_from=0.49, fit_to=0.51)
    assert_allclose(curve.bulk_stiffness_loading_pa, 2 * np.sqrt(5e5 * 0.5 * peak), rtol=1e-3)
    assert curve.bulk_stiffness_unloading_pa is None
    assert curve.residual_strain is None


def test_a_piston_that_never_touched_is_an_error():
    series = compression_series(2e5, 8e5, peak_stress=5e3, area=AREA, bed_height=HEIGHT)
    with pytest.raises(MeasureError, match="never carried a load"):
        measure({**series, "force": np.zeros_like(series["force"])})


def test_fit_from_above_fit_to_names_the_field(repo):
    with pytest.raises(ConfigError, match="fit_from < fit_to") as info:
        load_workflow(
            repo / "workflows" / "confined_compression_smoke.yaml",
            ["experiments.0.geometry.fit_from=0.8", "experiments.0.geometry.fit_to=0.5"],
        )
    assert "fit_from" in (info.value.field or "")
