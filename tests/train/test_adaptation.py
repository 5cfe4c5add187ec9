"""The adaptation experiment end to end at a toy size, and its Figure 8 / table outputs."""

import numpy as np
import pytest
import torch
import xarray as xr

from motorloop.envs.lift import OBS_DIM, LiftEnv
from motorloop.dtdm.adaptation import robot_table
from motorloop.dtdm.robot_figures import fig8_data, plot_dtdm_fig8
from motorloop.train.adaptation import run_adaptation
from motorloop.train.prior_policy import GaussianPolicy

SIZES = {"n_warmup_trials": 2, "n_pre_trials": 2, "n_post_trials": 2, "episode_steps": 6,
         "updates_per_trial": 3, "batch_size": 16, "hidden": 32, "n_candidates": 8, "horizon": 3,
         "reference_trials": 2, "adapt_window": 1}


@pytest.fixture(scope="module")
def env():
    e = LiftEnv()
    yield e
    e.close()


@pytest.fixture(scope="module")
def priors():
    torch.manual_seed(0)
    return [GaussianPolicy(torch.zeros(OBS_DIM), torch.ones(OBS_DIM)) for _ in range(2)]


@pytest.fixture(scope="module")
def result(env, priors):
    return run_adaptation(env, priors, seed=3, **SIZES)


def test_adaptation_returns_every_arm_and_trial(result):
    assert result["arm"].values.tolist() == ["none", "mse", "dtdm"]
    assert result.sizes["trial"] == 6 and result.sizes["step"] == 6
    assert result["phase"].values.tolist() == ["warmup"] * 2 + ["pre"] * 2 + ["post"] * 2
    assert result["com_offset"].values.tolist() == [0, 0, 0, 0, 0.08, 0.08]
    assert np.isfinite(result["model_error"].values).all()
    # Before the switch all arms share one history; after it the frozen arm does not train.
    pre = result["model_error"].isel(trial=slice(0, 4)).values
    assert (pre == pre[0]).all()
    n_pre_iters = 4 * SIZES["updates_per_trial"]
    assert np.isnan(result["loss"].sel(arm="none").values[n_pre_iters:]).all()
    assert np.isfinite(result["loss"].sel(arm="dtdm").values).all()


def test_adaptation_with_the_same_seed_is_reproducible(env, priors, result):
    again = run_adaptation(env, priors, seed=3, **SIZES)
    np.testing.assert_array_equal(again["model_error"].values, result["model_error"].values)
    np.testing.assert_array_equal(again["abs_roll_deg"].values, result["abs_roll_deg"].values)


def test_adaptation_restores_the_centred_centre_of_mass(env, result):
    assert env.com_offset == 0.0


def test_bad_arguments_raise_value_error(env, priors):
    with pytest.raises(ValueError, match="com_offset"):
        run_adaptation(env, priors, com_post=0.5, **SIZES)
    with pytest.raises(ValueError, match="arms"):
        run_adaptation(env, priors, arms=("sgd",), **SIZES)
    with pytest.raises(ValueError, match="priors"):
        run_adaptation(env, priors[:1], **SIZES)


def test_fig8_data_averages_the_last_window_of_each_controller(result):
    data = fig8_data(result)
    assert data["controller"].values.tolist() == ["centred", "none", "mse", "dtdm"]
    switch = result.attrs["switch_trial"]
    expected = result["abs_roll_deg"].sel(arm="none").isel(trial=-1).values
    np.testing.assert_array_equal(data["abs_roll_deg"].sel(controller="none").values, expected)
    centred = result["abs_roll_deg"].isel(arm=0, trial=switch - 1).values
    np.testing.assert_array_equal(data["abs_roll_deg"].sel(controller="centred").values, centred)
    np.testing.assert_allclose(data["time"].values[0], 0.04)


def test_plot_fig8_and_table_have_one_entry_per_arm(result):
    fig = plot_dtdm_fig8(fig8_data(result))
    assert len(fig.axes) == 2
    priors = xr.Dataset({"success_rate": ("prior", [0.9, 0.8])},
                        coords={"prior": ["centred", "off_centre"]})
    table = robot_table(result, priors)
    assert table["arm"].tolist() == ["none", "mse", "dtdm"]
    assert table["prior_success_off_centre"].tolist() == [0.8] * 3
    assert {"error_pre", "error_post_last", "trials_to_adapt", "mean_abs_roll_post_deg",
            "lift_rate_post", "seed"} <= set(table.columns)
