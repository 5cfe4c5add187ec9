"""The adaptation experiment end to end at a toy size, and its Figure 8 / table outputs."""

import numpy as np
import pytest
import torch
import xarray as xr
from scipy import stats

from motorloop.envs.lift import OBS_DIM, LiftEnv
from motorloop.dtdm.adaptation import mean_ci, robot_summary, robot_table
from motorloop.dtdm.robot_figures import fig8_data, plot_dtdm_fig8
from motorloop.train.adaptation import adapt_threshold, run_adaptation, trials_to_adapt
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


@pytest.fixture(scope="module")
def second(env, priors):
    return run_adaptation(env, priors, seed=4, **SIZES)


def test_fig8_data_averages_the_last_window_of_each_controller(result):
    data = fig8_data([result])
    assert data["controller"].values.tolist() == ["centred", "none", "mse", "dtdm"]
    switch = result.attrs["switch_trial"]
    expected = result["abs_roll_deg"].sel(arm="none").isel(trial=-1).values
    np.testing.assert_array_equal(data["abs_roll_deg"].sel(controller="none").values, expected)
    centred = result["abs_roll_deg"].isel(arm=0, trial=switch - 1).values
    np.testing.assert_array_equal(data["abs_roll_deg"].sel(controller="centred").values, centred)
    np.testing.assert_allclose(data["time"].values[0], 0.04)
    assert np.isnan(data["abs_roll_ci_low"].values).all()  # one seed: no interval


def test_fig8_data_is_the_mean_and_t_interval_over_seeds(result, second):
    data = fig8_data([result, second], confidence_level=0.9)
    both = np.stack([result["model_error"].values, second["model_error"].values])
    np.testing.assert_allclose(data["model_error"].values, both.mean(0))
    half = stats.t.ppf(0.95, 1) * both.std(0, ddof=1) / np.sqrt(2)
    np.testing.assert_allclose(data["model_error_ci_high"].values, both.mean(0) + half)
    np.testing.assert_allclose(data["model_error_ci_low"].values,
                               np.maximum(both.mean(0) - half, 0.0))  # cut at 0
    assert data.attrs["n_seeds"] == 2
    with pytest.raises(ValueError, match="distinct"):
        fig8_data([result, result])


def test_plot_fig8_and_tables_have_one_entry_per_run_and_arm(result, second):
    fig = plot_dtdm_fig8(fig8_data([result, second]))
    assert len(fig.axes) == 2
    priors = xr.Dataset({"success_rate": ("prior", [0.9, 0.8])},
                        coords={"prior": ["centred", "off_centre"]})
    table = robot_table([second, result], priors)
    assert table["arm"].tolist() == ["none", "mse", "dtdm"] * 2
    assert table["seed"].tolist() == [3, 3, 3, 4, 4, 4]
    assert table["prior_success_off_centre"].tolist() == [0.8] * 6
    assert {"error_pre", "adapt_threshold", "error_post_last", "trials_to_adapt", "adapted",
            "mean_abs_roll_post_deg", "lift_rate_post"} <= set(table.columns)
    assert (table["adapted"] == np.isfinite(table["trials_to_adapt"])).all()
    summary = robot_summary(table)
    assert summary["arm"].tolist() == ["none", "mse", "dtdm"]
    assert (summary["n_runs"] == 2).all()
    assert (summary["n_adapted"] + summary["n_not_adapted"] == 2).all()
    dtdm = table[table.arm == "dtdm"]["mean_abs_roll_post_deg"]
    row = summary.set_index("arm").loc["dtdm"]
    assert row["mean_abs_roll_post_deg_mean"] == pytest.approx(dtdm.mean())
    assert row["mean_abs_roll_post_deg_ci_high"] - row["mean_abs_roll_post_deg_mean"] == \
        pytest.approx(stats.t.ppf(0.975, 1) * dtdm.std(ddof=1) / np.sqrt(2))


def test_trials_to_adapt_uses_the_threshold_of_the_pre_switch_errors(result):
    switch, window = result.attrs["switch_trial"], result.attrs["adapt_window"]
    pre = result["model_error"].isel(arm=0, trial=slice(switch - SIZES["reference_trials"],
                                                         switch)).values
    assert float(result["adapt_threshold"]) == pytest.approx(
        adapt_threshold(pre, window, result.attrs["adapt_tolerance"]))
    for arm in result["arm"].values:
        post = result["model_error"].sel(arm=arm).values[switch:]
        expected = trials_to_adapt(post, float(result["adapt_threshold"]), window)
        got = float(result["trials_to_adapt"].sel(arm=arm))
        assert got == expected or (np.isnan(got) and np.isnan(expected))


def test_mean_ci_leaves_out_nan_and_needs_two_values():
    mean, low, high, n = mean_ci([1.0, np.nan, 3.0])
    assert (mean, n) == (2.0, 2)
    assert high - mean == pytest.approx(stats.t.ppf(0.975, 1) * np.sqrt(2) / np.sqrt(2))
    assert mean - low == pytest.approx(high - mean)
    mean, low, high, n = mean_ci([np.nan, 5.0])
    assert (mean, n) == (5.0, 1) and np.isnan(low) and np.isnan(high)
    assert np.isnan(mean_ci([np.nan])[0])
    with pytest.raises(ValueError, match="confidence_level"):
        mean_ci([1.0, 2.0], 1.5)
