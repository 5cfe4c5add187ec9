"""Evaluation: behaviour metrics and activity in the (condition, time, unit) schema."""

import numpy as np
import pytest
import xarray as xr

from motorloop.analysis.cca import cca_alignment
from motorloop.models.controller import build_controller
from motorloop.pretrain.similarity import check_activity
from motorloop.tasks.reaching import Timing, center_out_conditions
from motorloop.train.evaluate import (
    activity,
    behaviour,
    movement_onset,
    path_correlation,
)

CO = center_out_conditions()
CO_TIMING = Timing(target_on_s=(0.2, 0.2), delay_s=(0.6, 0.6))


@pytest.fixture(scope="module")
def co_activity():
    return activity(build_controller(seed=0), CO, CO_TIMING)


def test_activity_has_the_recorded_data_schema(co_activity):
    ds = co_activity
    assert ds["rates"].dims == ("condition", "time", "unit")
    assert ds.sizes["condition"] == 8 and ds.sizes["unit"] == 100
    # the bin centres the CO preprocessing resamples recordings to: -495 ... +495 ms
    assert np.allclose(ds["time"].values, -0.5 + 0.005 + 0.01 * np.arange(100))
    assert ds["time"].attrs["units"] == "s"
    assert np.isfinite(ds["rates"].values).all()
    assert np.allclose(ds["rates"].mean(("condition", "time")), 0, atol=1e-6)
    assert (ds["unit_type"].values == "E").sum() == 80


def test_activity_keeps_the_unit_means_it_removed(co_activity):
    raw = activity(build_controller(seed=0), CO, CO_TIMING, mean_centre=False)

    np.testing.assert_allclose(co_activity["rates"] + co_activity["unit_mean"], raw["rates"],
                               atol=1e-6)
    np.testing.assert_allclose(co_activity["unit_mean"], raw["rates"].mean(("condition", "time")),
                               atol=1e-6)
    np.testing.assert_array_equal(raw["unit_mean"], 0.0)


def test_model_activity_goes_through_the_cca_code_unchanged(co_activity):
    rng = np.random.default_rng(0)
    monkey = xr.DataArray(rng.normal(size=(8, 100, 40)), dims=("condition", "time", "unit"))
    result = cca_alignment(co_activity["rates"], monkey, n_components=10)
    assert result["canonical_correlation"].size == 10


def test_fewer_than_10_units_is_a_value_error(co_activity):
    with pytest.raises(ValueError, match="at least 10"):
        check_activity(co_activity.isel(unit=slice(0, 9)))
    check_activity(co_activity)


def test_path_correlation_known_answers():
    t = np.linspace(0, 1, 50)
    ref = np.stack([t, 2 * t], -1)[None]
    mask = np.ones((1, 50), bool)
    assert path_correlation(ref, ref, mask)[0] == pytest.approx(1.0)
    assert path_correlation(3 * ref + 0.2, ref, mask)[0] == pytest.approx(1.0)
    assert path_correlation(-ref, ref, mask)[0] == pytest.approx(-1.0)
    bent = np.stack([t, 2 * t**2], -1)[None]
    assert 0.9 < path_correlation(bent, ref, mask)[0] < 1.0


def test_movement_onset_is_the_first_step_over_10_percent_of_peak():
    vel = np.zeros((1, 20, 2))
    vel[0, 8:14, 0] = [0.05, 0.2, 1.0, 0.6, 0.3, 0.05]
    assert movement_onset(vel, np.array([5]))[0] == 9
    assert movement_onset(np.zeros((1, 20, 2)), np.array([5]))[0] == 5


def test_behaviour_reports_error_and_tracking_per_condition():
    ds = behaviour(build_controller(seed=0), CO, CO_TIMING)
    assert ds["endpoint_error"].dims == ("condition",) and ds.sizes["condition"] == 8
    assert (ds["endpoint_error"] >= 0).all()
    for key in ("median_endpoint_error_m", "median_trajectory_cc", "pooled_trajectory_cc"):
        assert key in ds.attrs
