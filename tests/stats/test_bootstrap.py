"""Tests for motorloop.stats.bootstrap: scipy as reference, hand-computed known answers."""

import numpy as np
import pytest
import xarray as xr
from scipy import stats

from motorloop.stats.bootstrap import (
    bootstrap_mean,
    bootstrap_p_value,
    near_alpha,
    p_mc_se,
    p_resolution,
    p_text,
    paired_bootstrap,
    unpaired_bootstrap,
)

# Irregular values, so the bootstrap distribution of the mean has no large atoms.
SESSIONS = np.random.default_rng(42).normal(7.3, 0.35, size=8)


def _table(seed=0, n_model=6, n_monkey=2, n_session=5):
    rng = np.random.default_rng(seed)
    return xr.DataArray(
        rng.normal(7.0, 0.3, size=(n_model, n_monkey, n_session)),
        dims=("model", "monkey", "session"),
        coords={"model": ["Monkey", "Dense", "Moderate", "Sparse", "Multi", "Single"][:n_model],
                "monkey": ["C", "M"][:n_monkey], "session": np.arange(n_session)},
    )


def _sessions(values):
    return xr.DataArray(np.asarray(values, dtype=float), dims=("session",))


def _mc_tolerance(samples, n_boot):
    """About 4 standard errors of the difference of two independent 2.5 % quantile estimates."""
    sd = np.std(samples, ddof=0) / np.sqrt(len(samples))
    return 6 * np.sqrt(0.025 * 0.975 / n_boot) / stats.norm.pdf(1.96) * sd


# --------------------------------------------------------------------------- agreement with scipy


def test_mean_ci_agrees_with_scipy_percentile_bootstrap():
    n_boot = 200_000
    ours = bootstrap_mean(_sessions(SESSIONS), n_boot=n_boot, seed=1)
    ref = stats.bootstrap((SESSIONS,), np.mean, n_resamples=n_boot, method="percentile",
                          rng=np.random.default_rng(2)).confidence_interval
    tol = _mc_tolerance(SESSIONS, n_boot)
    assert float(ours["ci_low"]) == pytest.approx(ref.low, abs=tol)
    assert float(ours["ci_high"]) == pytest.approx(ref.high, abs=tol)


def test_paired_delta_ci_agrees_with_scipy_paired_bootstrap():
    n_boot = 200_000
    reference = SESSIONS - np.random.default_rng(43).normal(0.2, 0.2, size=8)
    ours = paired_bootstrap(_sessions(SESSIONS), _sessions(reference), n_boot=n_boot, seed=1)
    ref = stats.bootstrap((SESSIONS, reference), lambda a, b, axis: np.mean(a - b, axis=axis),
                          paired=True, n_resamples=n_boot, method="percentile",
                          rng=np.random.default_rng(2)).confidence_interval
    tol = _mc_tolerance(SESSIONS - reference, n_boot)
    assert float(ours["delta_ci_low"]) == pytest.approx(ref.low, abs=tol)
    assert float(ours["delta_ci_high"]) == pytest.approx(ref.high, abs=tol)


def test_unpaired_delta_ci_agrees_with_scipy_independent_bootstrap():
    n_boot = 200_000
    other = np.random.default_rng(44).normal(7.0, 0.25, size=5)
    ours = unpaired_bootstrap(xr.DataArray(SESSIONS, dims="seed"), xr.DataArray(other, dims="seed"),
                              n_boot=n_boot, seed=1)
    ref = stats.bootstrap((SESSIONS, other),
                          lambda a, b, axis: np.mean(a, axis=axis) - np.mean(b, axis=axis),
                          n_resamples=n_boot, method="percentile",
                          rng=np.random.default_rng(2)).confidence_interval
    tol = 2 * _mc_tolerance(np.r_[SESSIONS, other], n_boot)
    assert float(ours["delta_ci_low"]) == pytest.approx(ref.low, abs=tol)
    assert float(ours["delta_ci_high"]) == pytest.approx(ref.high, abs=tol)


def test_mean_is_the_sample_mean_of_each_cell():
    table = _table()
    ds = bootstrap_mean(table, n_boot=100, seed=0)
    np.testing.assert_allclose(ds["mean"], table.mean("session"))


# --------------------------------------------------------------------------- known answers


def test_two_sessions_give_the_exact_percentile_interval():
    # Bootstrap means of (0, 1) are 0, 0.5, 1 with probabilities 1/4, 1/2, 1/4.
    ds = bootstrap_mean(_sessions([0.0, 1.0]), n_boot=20_000, seed=3)
    assert (float(ds["ci_low"]), float(ds["ci_high"])) == (0.0, 1.0)


def test_paired_p_matches_hand_computed_probability():
    # d = (1, -3): mean -1; bootstrap means 1 (p 1/4), -1 (1/2), -3 (1/4); opposite sign 1/4.
    ds = paired_bootstrap(_sessions([1.0, -3.0]), _sessions([0.0, 0.0]), n_boot=100_000, seed=4)
    assert float(ds["delta"]) == -1.0
    assert float(ds["p"]) == pytest.approx(0.5, abs=0.01)


def test_paired_p_is_small_for_a_clear_effect():
    monkey = np.array([7.0, 7.4, 7.2, 7.6, 7.1])
    model = monkey + np.array([0.5, 0.6, 0.4, 0.55, 0.45])
    ds = paired_bootstrap(_sessions(model), _sessions(monkey), seed=5)
    assert float(ds["p"]) < 0.01
    assert float(ds["delta_ci_low"]) > 0


def test_paired_p_is_large_for_a_null_effect():
    monkey = np.array([7.0, 7.4, 7.2, 7.6, 7.1])
    model = monkey + np.array([-0.4, 0.3, -0.1, 0.4, -0.15])
    ds = paired_bootstrap(_sessions(model), _sessions(monkey), seed=5)
    assert float(ds["p"]) > 0.5


def test_reference_row_compared_with_itself_has_zero_delta_and_p_one():
    table = _table()
    ds = paired_bootstrap(table, table.sel(model="Monkey"), n_boot=1000, seed=6)
    assert np.all(ds["delta"].sel(model="Monkey") == 0)
    assert np.all(ds["p"].sel(model="Monkey") == 1)


def test_p_value_counts_opposite_signs_and_clips_at_one():
    boot = np.array([[1.0, 2.0, -1.0, 3.0], [-1.0, 1.0, -1.0, 1.0]])
    np.testing.assert_allclose(bootstrap_p_value(boot, np.array([1.0, -0.5])), [0.5, 1.0])


def test_one_resample_on_the_other_side_gives_the_resolution_of_p():
    # 2 x 1/100: no positive p is smaller, so a p of 0 means p < p_min, not p = 0
    boot = np.array([[-1.0] + [1.0] * 99])
    assert float(bootstrap_p_value(boot, np.array([1.0]))[0]) == p_resolution(100) == 0.02


@pytest.mark.parametrize("design", [paired_bootstrap, unpaired_bootstrap])
def test_every_resample_on_one_side_is_reported_below_the_resolution(design):
    # every session (seed) of values is above every one of the reference: no resampled delta
    # can reach zero, so p = 0, which is p < 2 / n_boot
    values, reference = _sessions([7.5, 7.8, 7.6, 7.9]), _sessions([7.0, 7.1, 7.2, 7.05])
    ds = design(values, reference, dim="session", n_boot=10_000, seed=8)
    assert float(ds["p"]) == 0.0
    assert float(ds["p_min"]) == 2 / 10_000
    assert str(p_text(ds["p"], float(ds["p_min"])).values) == "< 0.0002"


def test_p_text_prints_p_below_its_resolution_as_a_bound():
    p = xr.DataArray([0.0, 0.0001, 0.0002, 0.0342, 1.0, np.nan], dims=("model",))
    assert p_text(p, 0.0002).values.tolist() == ["< 0.0002", "< 0.0002", "0.0002", "0.034", "1",
                                                 ""]
    assert p_text(p, 0.0002).dims == ("model",)


def test_paired_resamples_sessions_jointly():
    # Identical per-session offsets: a joint resample gives a delta of exactly 0.3 every time.
    monkey = np.array([5.0, 9.0, 6.0, 8.0, 7.0])
    ds = paired_bootstrap(_sessions(monkey + 0.3), _sessions(monkey), n_boot=500, seed=7)
    assert float(ds["delta_ci_low"]) == pytest.approx(0.3)
    assert float(ds["delta_ci_high"]) == pytest.approx(0.3)


# --------------------------------------------------------------------------- table shape, seeds


def test_table_output_keeps_named_dims_and_coords():
    table = _table()
    ds = paired_bootstrap(table, table.sel(model="Monkey"), n_boot=200, seed=8)
    assert set(ds.data_vars) == {"mean", "ci_low", "ci_high", "delta", "delta_ci_low",
                                 "delta_ci_high", "p", "p_min"}
    assert ds["p"].dims == ("model", "monkey") and ds["p_min"].dims == ()
    assert list(ds["model"].values) == list(table["model"].values)


def test_keeps_coords_of_table_dims_and_drops_those_of_the_sample_dim():
    table = _table().assign_coords(family=("model", list("MSSSCC")),
                                   date=("session", list("abcde")))
    ds = bootstrap_mean(table, n_boot=100, seed=8)
    assert list(ds["family"].values) == list("MSSSCC")
    assert "date" not in ds.coords and "session" not in ds.coords


def test_transposed_input_gives_the_same_numbers_per_cell():
    table = _table()
    a = bootstrap_mean(table, n_boot=300, seed=9)
    b = bootstrap_mean(table.transpose("session", "model", "monkey"), n_boot=300, seed=9)
    xr.testing.assert_identical(a, b)


def test_same_seed_gives_identical_output():
    table = _table()
    a = paired_bootstrap(table, table.sel(model="Monkey"), n_boot=500, seed=10)
    b = paired_bootstrap(table, table.sel(model="Monkey"), n_boot=500, seed=10)
    xr.testing.assert_identical(a, b)


def test_different_seeds_give_different_intervals():
    table = _table()
    a = bootstrap_mean(table, n_boot=500, seed=10)
    b = bootstrap_mean(table, n_boot=500, seed=11)
    assert not np.allclose(a["ci_low"], b["ci_low"])


def test_unpaired_accepts_groups_of_different_size():
    values = xr.DataArray(np.arange(30.0).reshape(3, 10), dims=("model", "seed"))
    reference = xr.DataArray(np.arange(7.0), dims="seed")
    ds = unpaired_bootstrap(values, reference, n_boot=200, seed=12)
    np.testing.assert_allclose(ds["delta"], values.mean("seed") - 3.0)
    assert ds.attrs["n_samples"] == 10 and ds.attrs["n_reference"] == 7


# --------------------------------------------------------------------------- validation


def test_rejects_non_dataarray_input():
    with pytest.raises(TypeError, match="xarray.DataArray"):
        bootstrap_mean(SESSIONS, seed=0)


def test_rejects_missing_sample_dim():
    with pytest.raises(ValueError, match="expected a 'session' dimension"):
        bootstrap_mean(xr.DataArray(SESSIONS, dims="seed"), seed=0)


@pytest.mark.parametrize("func", [bootstrap_mean, paired_bootstrap, unpaired_bootstrap])
def test_rejects_nan(func):
    values = _sessions([7.0, np.nan, 7.2]).rename(session="seed")
    args = (values,) if func is bootstrap_mean else (values, values.fillna(0))
    with pytest.raises(ValueError, match="NaN"):
        func(*args, dim="seed", seed=0)


@pytest.mark.parametrize("func", [bootstrap_mean, paired_bootstrap, unpaired_bootstrap])
def test_rejects_a_single_sample(func):
    values = _sessions([7.0])
    args = (values,) if func is bootstrap_mean else (values, values)
    with pytest.raises(ValueError, match="at least 2 values"):
        func(*args, dim="session", seed=0)


def test_paired_rejects_different_session_counts():
    with pytest.raises(ValueError, match="same length"):
        paired_bootstrap(_sessions([1.0, 2.0, 3.0]), _sessions([1.0, 2.0]), seed=0)


def test_paired_rejects_mismatched_coordinates():
    a = _sessions([1.0, 2.0, 3.0]).assign_coords(session=[0, 1, 2])
    b = _sessions([1.0, 2.0, 3.0]).assign_coords(session=[0, 1, 3])
    with pytest.raises(ValueError, match="coordinates differ"):
        paired_bootstrap(a, b, seed=0)


def test_rejects_reference_with_extra_dims():
    table = _table()
    with pytest.raises(ValueError, match="that values"):
        paired_bootstrap(table.sel(model="Dense"), table, seed=0)


def test_requires_an_explicit_seed():
    with pytest.raises(ValueError, match="explicit seed"):
        bootstrap_mean(_sessions(SESSIONS), seed=None)


@pytest.mark.parametrize("kwargs, match", [({"n_boot": 0}, "n_boot"),
                                           ({"confidence_level": 1.0}, "confidence_level")])
def test_rejects_bad_options(kwargs, match):
    with pytest.raises(ValueError, match=match):
        bootstrap_mean(_sessions(SESSIONS), seed=0, **kwargs)


def test_p_value_rejects_mismatched_shapes():
    with pytest.raises(ValueError, match="shaped"):
        bootstrap_p_value(np.zeros((2, 10)), np.zeros(3))


# --------------------------------------------------------------------------- Monte-Carlo error of p


def test_p_mc_se_is_the_binomial_error_of_twice_a_fraction():
    # p = 2 q with q a fraction of n_boot draws: SE = 2 sqrt(q (1 - q) / n_boot)
    p = xr.DataArray([0.05, 0.4, 1.0], dims="row")
    q = p.values / 2
    np.testing.assert_allclose(p_mc_se(p, 10_000), 2 * np.sqrt(q * (1 - q) / 10_000))


def test_p_mc_se_of_p_zero_is_that_of_the_resolution():
    se = p_mc_se(xr.DataArray([0.0, 2 / 500], dims="row"), 500)
    assert float(se[0]) == float(se[1]) > 0


def test_p_mc_se_matches_the_spread_of_p_over_seeds():
    # values whose bootstrap p is near 0.1: its SD over 300 seeds estimates its Monte-Carlo SE
    values = xr.DataArray(SESSIONS[None, :] - SESSIONS.mean() + 0.2, dims=("row", "session"))
    reference = xr.zeros_like(values)
    ps = np.array([float(paired_bootstrap(values, reference, n_boot=400, seed=s)["p"][0])
                   for s in range(300)])
    se = float(p_mc_se(xr.DataArray([ps.mean()]), 400)[0])
    assert 0.05 < ps.mean() < 0.5
    assert np.std(ps, ddof=1) == pytest.approx(se, rel=0.2)


def test_near_alpha_flags_p_within_the_band_around_alpha():
    p = xr.DataArray([0.045, 0.055, 0.03, 0.08, np.nan], dims="row")
    se = xr.DataArray([0.003, 0.003, 0.003, 0.003, np.nan], dims="row")
    assert near_alpha(p, se, 0.05).values.tolist() == [True, True, False, False, False]
    assert near_alpha(p, se, 0.05, width=0.5).values.tolist() == [False] * 5
