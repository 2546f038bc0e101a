import pytest
from numpy.testing import assert_allclose

from orchestrator.errors import ConfigError, MeasureError
from orchestrator.measures.inclined import sliding_onset
from orchestrator.workflow.load import load_workflow
from tests.unit.synthetic import tilt_series

D = 0.005
WINDOW = {"fit_from": 0.01 * D, "fit_to": 0.5 * D}


@pytest.mark.parametrize("onset", [11.31, 21.8, 34.99])
def test_the_cube_root_fit_recovers_the_onset_without_threshold_lag(onset):
    s = tilt_series(onset)
    result = sliding_onset(s["tilt"], s["displacement"], **WINDOW)
    assert result.slid
    assert_allclose(result.onset_deg, onset, atol=0.02)
    assert result.threshold_deg > onset + 0.1  # the plain threshold lags


@pytest.mark.parametrize("rate", [1.0, 5.0, 20.0])
def test_the_onset_does_not_depend_on_the_tilt_rate(rate):
    s = tilt_series(25.0, rate_deg_s=rate)
    assert_allclose(
        sliding_onset(s["tilt"], s["displacement"], **WINDOW).onset_deg, 25.0, atol=0.02
    )


def test_a_body_that_never_slides_is_reported_not_raised():
    s = tilt_series(50.0, end_deg=40.0)
    result = sliding_onset(s["tilt"], s["displacement"], **WINDOW)
    assert not result.slid
    assert result.onset_deg is None


def test_a_slide_too_fast_to_fit_falls_back_to_the_threshold():
    s = tilt_series(20.0, sample_deg=2.0)
    result = sliding_onset(s["tilt"], s["displacement"], **WINDOW)
    assert result.slid
    assert result.onset_deg == result.threshold_deg


def test_bad_windows_and_shapes_are_refused():
    s = tilt_series(20.0)
    with pytest.raises(MeasureError, match="fit_from < fit_to"):
        sliding_onset(s["tilt"], s["displacement"], fit_from=1e-3, fit_to=1e-4)
    with pytest.raises(MeasureError, match="same length"):
        sliding_onset(s["tilt"], s["displacement"][:-1], **WINDOW)


def test_a_max_tilt_below_the_start_names_the_field(repo):
    source = repo / "workflows" / "inclined_wall_smoke.yaml"
    with pytest.raises(ConfigError, match="max_tilt_deg must exceed start_tilt_deg") as info:
        load_workflow(
            source,
            ["experiments.0.geometry.start_tilt_deg=30", "experiments.0.geometry.max_tilt_deg=20"],
        )
    assert "max_tilt_deg" in (info.value.field or "")
