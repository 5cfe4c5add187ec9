import numpy as np
import pytest
import xarray as xr

from motorloop.analysis.cca import cca_alignment
from motorloop.analysis.procrustes import procrustes_disparity
from motorloop.cross_paradigm.scores import (on_recording, recording_window, score,
                                             trial_halves)
from motorloop.errors import InputError

OPTIONS = {"cca": {"n_components": 4}, "dsa": {"n_delays": 2, "delay_interval": 1, "rank": 4},
           "procrustes": {"equalise": "auto"},
           "lra": {"mode": "leave_one_condition_out", "alpha": 1e-6}}


def _activity(values, start=-0.5, step=0.01):
    time = start + step * np.arange(values.shape[1])
    return xr.DataArray(values, dims=("condition", "time", "unit"), coords={"time": time})


def _latent_pair(seed=0, noise=0.1):
    rng = np.random.default_rng(seed)
    latent = np.sin(np.linspace(0, 3, 60)[None, :, None] * np.arange(1, 5)
                    + rng.uniform(0, 6, size=(6, 1, 4)))
    a = latent @ rng.normal(size=(4, 12)) + noise * rng.normal(size=(6, 60, 12))
    b = latent @ rng.normal(size=(4, 9)) + noise * rng.normal(size=(6, 60, 9))
    return _activity(a), _activity(b)


def test_window_selects_the_recording_times_inside_it():
    recording = _activity(np.zeros((2, 100, 3)))
    times = recording_window(recording, [0.0, 0.2], "rec.nc")
    np.testing.assert_allclose(times, np.arange(0.0, 0.205, 0.01), atol=1e-12)
    np.testing.assert_allclose(recording_window(recording, [None, None], "rec.nc"),
                               recording["time"].values)


def test_window_outside_the_recording_is_an_error_naming_it():
    with pytest.raises(InputError, match=r"rec.nc.*time.*fewer than 2 time points"):
        recording_window(_activity(np.zeros((2, 10, 3))), [5.0, None], "rec.nc")


def test_model_is_taken_at_the_recordings_times_and_unlabelled():
    recording = _activity(np.zeros((3, 50, 4)))
    values = np.random.default_rng(0).normal(size=(3, 80, 5))
    model = _activity(values).assign_coords(condition=["a", "b", "c"])
    times = recording_window(recording, [-0.3, 0.0], "rec")
    out = on_recording(model, recording, times, "model.nc")
    np.testing.assert_array_equal(out.values, values[:, 20:50])  # the recording ends at -0.01
    assert "condition" not in out.coords


def test_model_on_another_condition_count_or_time_grid_is_an_error_naming_it():
    recording = _activity(np.zeros((3, 50, 4)))
    times = recording_window(recording, [None, None], "rec")
    with pytest.raises(InputError, match=r"model.nc.*condition.*2 conditions"):
        on_recording(_activity(np.zeros((2, 50, 4))), recording, times, "model.nc")
    with pytest.raises(InputError, match=r"model.nc.*time.*no time point at"):
        on_recording(_activity(np.zeros((3, 50, 4)), start=-0.495), recording, times,
                     "model.nc")


def test_scores_are_those_of_each_analysis_with_the_same_options():
    a, b = _latent_pair()
    out = score(a, b, OPTIONS)
    assert out["cca_auc"] == pytest.approx(float(cca_alignment(a, b, 4)["auc"]), abs=1e-12)
    assert out["procrustes"] == pytest.approx(
        float(procrustes_disparity(a, b, equalise="auto")["mean_disparity"]), abs=1e-12)
    assert set(out) == {"cca_auc", "dsa", "procrustes", "lra_r2"}


def test_a_recording_against_itself_scores_as_close_as_each_metric_allows():
    a, _ = _latent_pair()
    out = score(a, a, OPTIONS)
    assert out["cca_auc"] == pytest.approx(3.0, abs=1e-9)       # m - 1: every CC is 1
    assert out["procrustes"] == pytest.approx(0.0, abs=1e-9)
    assert out["lra_r2"] > 0.999
    assert out["dsa"] == pytest.approx(0.0, abs=1e-3)


def test_shared_latents_score_closer_than_independent_ones():
    a, b = _latent_pair(noise=0.05)
    rng = np.random.default_rng(9)
    other = _activity(rng.normal(size=(6, 60, 9)).cumsum(axis=1))
    shared, independent = score(a, b, OPTIONS), score(a, other, OPTIONS)
    assert shared["cca_auc"] > independent["cca_auc"]
    assert shared["procrustes"] < independent["procrustes"]
    assert shared["lra_r2"] > independent["lra_r2"]


def test_trial_halves_alternate_within_each_condition():
    conditions = np.array([1, 1, 2, 1, 2, 2, 2, 1, 1])
    first, second = trial_halves(conditions)
    assert not (first & second).any() and (first | second).all()
    np.testing.assert_array_equal(np.flatnonzero(first), [0, 2, 3, 5, 8])
    for condition in (1, 2):
        mine = conditions == condition
        assert abs(first[mine].sum() - second[mine].sum()) <= 1


def test_a_condition_with_one_trial_has_no_halves():
    with pytest.raises(ValueError, match=r"condition 3 has 1 trial"):
        trial_halves([1, 1, 3])
