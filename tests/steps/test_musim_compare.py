"""P2 µSim neural fit: CCA reconstruction, leave-one-condition-out LRA and Procrustes of network
activity against recorded neurons, on constructed data with known answers; bad inputs."""

import numpy as np
import pandas as pd
import pytest
import xarray as xr
from scipy.stats import special_ortho_group
from snakemake.iocontainers import Namedlist

from motorloop.errors import InputError
from motorloop.io.artifacts import read_artifact, write_artifact
from motorloop.steps._common import attrs_for
from motorloop.steps.musim import compare_musim
from motorloop.musim.cycling import neural_fit_table

SPLITS = ["train", "train", "interpolated", "train", "train", "extrapolated", "extrapolated",
          "extrapolated"]
DIMS = ("condition", "time", "unit")
SETTINGS = {"n_pcs": 10, "n_reconstructed": 3, "ridge_alpha": 5e-2, "procrustes_equalise": "auto",
            "baselines": {"emg": ["emg"], "kinematics": ["hand_pos", "hand_vel"]}}


def _activity(values):
    n_condition, n_time, _ = values.shape
    return xr.DataArray(values, dims=DIMS, coords={"condition": np.arange(n_condition),
                                                   "time": np.arange(n_time) * 0.01})


def _recorded(seed=0, n_condition=8, n_time=50, n_latent=10, n_units=20, noise=1e-3):
    """Rates driven by ``n_latent`` random latents per condition and time, plus a little noise."""
    rng = np.random.default_rng(seed)
    latents = rng.standard_normal((n_condition, n_time, n_latent))
    rates = latents @ rng.standard_normal((n_latent, n_units))
    return _activity(rates + noise * rng.standard_normal(rates.shape)), latents


def _table(rates, recorded, baselines=None, splits=SPLITS, **settings):
    kwargs = {"n_pcs": 10, "n_reconstructed": 3, "ridge_alpha": 5e-2, **settings}
    table = neural_fit_table(rates, recorded, baselines or {}, splits, **kwargs)
    return table.set_index(["analysis", "model", "split"]).score


def test_a_rotated_scaled_shifted_copy_of_the_recording_fits_perfectly():
    recorded, _ = _recorded()
    rotation = special_ortho_group.rvs(20, random_state=1)
    score = _table(_activity(3.0 * recorded.values @ rotation + 2.0), recorded)
    np.testing.assert_allclose(score["cca_r2"], 1.0, atol=1e-6)
    np.testing.assert_allclose(score["lra_r2"], 1.0, atol=1e-3)
    np.testing.assert_allclose(score["procrustes_disparity"], 0.0, atol=1e-12)


def test_a_linear_map_of_the_latents_to_more_units_gives_cca_and_lra_r2_near_1():
    recorded, latents = _recorded()
    rates = _activity(np.tanh(0.1 * latents @ np.random.default_rng(2).standard_normal((10, 32))))
    score = _table(rates, recorded)
    assert (score["cca_r2"] > 0.99).all()
    assert (score["lra_r2"] > 0.99).all()
    assert (score["procrustes_disparity"] > 0.01).all()  # PCA to 20 units is no rotation of it


def test_independent_noise_explains_nothing():
    # inverse CCA maps unit-variance canonical variables back at the recorded PCs' scale: noise
    # reconstructs them with their variance but no correlation, so R² tends to 1 - 2 = -1
    recorded, _ = _recorded()
    noise = _activity(np.random.default_rng(3).standard_normal((8, 50, 32)))
    score = _table(noise, recorded)
    assert (score["cca_r2"] < 0.0).all()
    assert (score["lra_r2"] < 0.0).all()
    assert (score["procrustes_disparity"] > 0.5).all()


def test_leave_one_condition_out_predicts_each_condition_from_the_others_only():
    # the same network activity in both conditions, the neurons' response flipped in the second:
    # a model fitted on one condition predicts the other's negation, R² = 1 - 4 = -3 (centred
    # over time, so the squared error is 4 times the variance)
    source = np.random.default_rng(4).standard_normal((1, 40, 6)).repeat(2, axis=0)
    source -= source.mean(axis=1, keepdims=True)
    target = source @ np.random.default_rng(5).standard_normal((6, 4)) * [[[1.0]], [[-1.0]]]
    score = _table(_activity(source), _activity(target), splits=["train", "extrapolated"],
                   n_pcs=3, n_reconstructed=1, ridge_alpha=1e-9)
    np.testing.assert_allclose(score["lra_r2"], -3.0, rtol=1e-6)


def test_rows_cover_each_analysis_model_and_present_split_then_overall():
    recorded, _ = _recorded()
    emg = _activity(np.random.default_rng(6).standard_normal((8, 50, 6)))
    table = neural_fit_table(recorded, recorded, {"emg": emg, "kinematics": recorded}, SPLITS,
                             n_pcs=10, n_reconstructed=3, ridge_alpha=5e-2)
    splits = ["train", "interpolated", "extrapolated", "overall"]
    assert list(zip(table.analysis, table.model, table.split)) == [
        (analysis, model, split)
        for analysis, models in (("cca_r2", ["musim"]), ("lra_r2", ["musim", "emg", "kinematics"]),
                                 ("procrustes_disparity", ["musim"]))
        for model in models for split in splits]
    assert table.n_conditions.tolist()[:4] == [4, 1, 3, 8]
    lra = table[table.analysis == "lra_r2"].set_index(["model", "split"]).score
    assert (lra["kinematics"] > 0.999).all() and (lra["emg"] < 0).all()


# ---------------------------------------------------------------------------------------------
# the step: files in, table out; bad inputs name the file and field


def _files(tmp_path, rates_nan=None, recorded_nan=None, time_shift=0.0, conditions=None,
           drop=None, openloop_time=50, openloop_conditions=None, openloop_nan=None):
    recorded, latents = _recorded()
    rng = np.random.default_rng(7)
    time = recorded.time.values
    coords = {"condition": np.arange(8), "time": ("time", time, {"units": "s"})}
    behaviour = {name: (("condition", "time", f"{name}_channel"),
                        rng.standard_normal((8, 50, n))) for name, n in
                 (("emg", 6), ("hand_pos", 2), ("hand_vel", 2)) if name != drop}
    rec_rates = recorded.values.copy()
    if recorded_nan is not None:
        rec_rates[recorded_nan] = np.nan
    recordings = xr.Dataset({"rates": (DIMS, rec_rates), **behaviour}, coords=coords)
    rates = np.tanh(0.1 * latents @ rng.standard_normal((10, 32)))[:, :45]
    if rates_nan is not None:
        rates[rates_nan] = np.nan
    activity = xr.Dataset({"rates": (DIMS, rates), "split": ("condition", SPLITS)},
                          coords={"condition": np.arange(8) if conditions is None else conditions,
                                  "time": time[:45] + time_shift})
    # the open-loop RNN runs on the recordings' whole grid, the simulation on its first 45 points
    openloop = latents[:, :openloop_time] @ rng.standard_normal((10, 16))
    if openloop_nan is not None:
        openloop[openloop_nan] = np.nan
    openloop = xr.Dataset({"rates": (DIMS, openloop), "split": ("condition", SPLITS)},
                          coords={"condition": np.arange(8) if openloop_conditions is None
                                  else openloop_conditions, "time": time[:openloop_time]})
    paths = Namedlist(fromdict={"activity": str(tmp_path / "musim.nc"),
                                "openloop": str(tmp_path / "openloop.nc"),
                                "recordings": str(tmp_path / "D_cycling.nc")})
    write_artifact(activity, paths.activity, attrs_for("simulate_musim", {}, []))
    write_artifact(openloop, paths.openloop, attrs_for("train_openloop", {}, []))
    write_artifact(recordings, paths.recordings, attrs_for("preprocess_session", {}, []))
    return paths


def _compare(tmp_path, inputs, settings=SETTINGS):
    outputs = Namedlist(fromdict={"csv": str(tmp_path / "neural_fit.csv"),
                                  "nc": str(tmp_path / "neural_fit.nc")})
    compare_musim(inputs, outputs, {"analysis": settings, "code": "test"})
    return outputs


def test_the_step_scores_the_simulation_on_the_first_time_points_of_the_recordings(tmp_path):
    outputs = _compare(tmp_path, _files(tmp_path))
    table = pd.read_csv(outputs.csv)
    assert set(table.model) == {"musim", "openloop", "emg", "kinematics"}
    musim = table[(table.model == "musim") & (table.analysis != "procrustes_disparity")]
    assert (musim.score > 0.99).all()
    # the open-loop rates are a linear map of the recordings' latents: LRA fits them, on every
    # split; random EMG does not
    lra = table[table.analysis == "lra_r2"].set_index(["model", "split"]).score
    assert lra["openloop"].index.tolist() == ["train", "interpolated", "extrapolated", "overall"]
    assert (lra["openloop"] > 0.99).all() and (lra["emg"] < 0.5).all()
    assert list(dict.fromkeys(table.model)) == ["musim", "openloop", "emg", "kinematics"]
    stored = read_artifact(outputs.nc, dims={"score": ("row",)})
    np.testing.assert_allclose(stored.score.values, table.score.values, rtol=1e-5)


@pytest.mark.parametrize("case, source, field", [
    ({"conditions": np.arange(8) + 1}, "activity", "condition"),
    ({"time_shift": 0.005}, "activity", "time"),
    ({"rates_nan": (2, 7, 0)}, "activity", "rates"),
    ({"recorded_nan": (3, 1, 4)}, "recordings", "rates"),
    ({"drop": "emg"}, "recordings", "emg"),
    ({"openloop_conditions": np.arange(8) + 1}, "openloop", "condition"),
    ({"openloop_time": 40}, "openloop", "time"),
    ({"openloop_nan": (0, 44, 3)}, "openloop", "rates"),
])
def test_bad_input_stops_with_the_file_and_field_and_writes_nothing(tmp_path, case, source,
                                                                     field):
    inputs = _files(tmp_path, **case)
    with pytest.raises(InputError, match=rf"^{inputs[source]}: {field}: "):
        _compare(tmp_path, inputs)
    assert not list(tmp_path.glob("neural_fit.*"))


def test_nan_values_are_located_by_condition_and_time(tmp_path):
    inputs = _files(tmp_path, recorded_nan=(3, 1, 4))
    with pytest.raises(InputError, match="1 NaN/inf values, first at condition position 3, "
                                         "time index 1"):
        _compare(tmp_path, inputs)


def test_more_pcs_than_units_names_both_files(tmp_path):
    inputs = _files(tmp_path)
    with pytest.raises(InputError, match=rf"{inputs.activity} vs {inputs.recordings}: rates: "
                                         ".*n_components = 25"):
        _compare(tmp_path, inputs, {**SETTINGS, "n_pcs": 25})


def test_open_loop_values_beyond_the_simulated_window_are_not_read(tmp_path):
    # the simulation covers the first 45 time points: a NaN at point 47 of the open-loop run
    # lies outside the compared window
    outputs = _compare(tmp_path, _files(tmp_path, openloop_nan=(0, 47, 3)))
    assert pd.read_csv(outputs.csv).score.notna().all()


def test_a_recorded_baseline_named_openloop_is_a_config_error(tmp_path):
    settings = {**SETTINGS, "baselines": {"openloop": ["emg"]}}
    with pytest.raises(InputError, match="^config: musim.analysis.baselines.openloop: "):
        _compare(tmp_path, _files(tmp_path), settings)
