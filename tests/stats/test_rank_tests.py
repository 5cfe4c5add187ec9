"""Tests for motorloop.stats.rank_tests: scipy/statsmodels as references, textbook known answers."""

import numpy as np
import pytest
import xarray as xr
from scipy import stats
from statsmodels.stats.multitest import multipletests

from motorloop.stats.rank_tests import (
    anderson_darling,
    anderson_darling_resampled,
    friedman,
    holm,
    holm_near_alpha,
    iman_davenport,
    kruskal_wallis,
    weibull_goodness_of_fit,
)


def _scores(seed=0, shape=(6, 2, 5)):
    rng = np.random.default_rng(seed)
    return xr.DataArray(rng.normal(size=shape), dims=("model", "monkey", "session"),
                        coords={"monkey": ["C", "M"]})


# --------------------------------------------------------------------------- Friedman


def test_friedman_chi2_and_p_equal_scipy_per_monkey():
    scores = _scores()
    ds = friedman(scores)
    for monkey in ("C", "M"):
        ref = stats.friedmanchisquare(*scores.sel(monkey=monkey).values)
        assert float(ds["chi2"].sel(monkey=monkey)) == pytest.approx(ref.statistic)
        assert float(ds["p_chi2"].sel(monkey=monkey)) == pytest.approx(ref.pvalue)


def test_friedman_on_hand_ranked_example():
    # Block rankings (1,2,3), (1,2,3), (1,3,2), (2,1,3): rank sums 5, 8, 11, so
    # chi2 = 12 / (4 * 3 * 4) * (25 + 64 + 121) - 3 * 4 * 4 = 4.5 and
    # F = (4 - 1) * 4.5 / (4 * 2 - 4.5) = 27 / 7 on (2, 6) df.
    values = xr.DataArray([[1, 1, 1, 2], [2, 2, 3, 1], [3, 3, 2, 3]],
                          dims=("model", "session")).astype(float)
    ds = friedman(values)
    assert float(ds["chi2"]) == pytest.approx(4.5)
    assert float(ds["f_id"]) == pytest.approx(27 / 7)
    assert float(ds["p_f_id"]) == pytest.approx(stats.f.sf(27 / 7, 2, 6))
    assert (int(ds["df1_f_id"]), int(ds["df2_f_id"])) == (2, 6)


def test_iman_davenport_reproduces_demsar_2006_example():
    # Demšar (2006), section 3.2.2: k = 4 classifiers, N = 14 data sets, chi2_F = 9.28,
    # F_F = 13 * 9.28 / (14 * 3 - 9.28) = 3.69 on (3, 39) df, above the 5 % critical value 2.85.
    f, p = iman_davenport(9.28, n_blocks=14, n_treatments=4)
    assert float(f) == pytest.approx(3.69, abs=0.005)
    assert stats.f.ppf(0.95, 3, 39) == pytest.approx(2.85, abs=0.01)
    assert float(p) < 0.05


def test_identical_rankings_give_infinite_f_and_zero_p():
    values = xr.DataArray(np.tile(np.arange(4.0)[:, None], (1, 5)), dims=("model", "session"))
    ds = friedman(values)
    assert float(ds["chi2"]) == pytest.approx(5 * 3)
    assert np.isinf(float(ds["f_id"])) and float(ds["p_f_id"]) == 0.0


def test_friedman_rejects_fewer_than_three_treatments():
    with pytest.raises(ValueError, match="at least 3 values along 'model'"):
        friedman(_scores(shape=(2, 2, 5)))


def test_friedman_rejects_nan():
    scores = _scores()
    scores[0, 0, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        friedman(scores)


def test_friedman_rejects_missing_block_dim():
    with pytest.raises(ValueError, match="expected a 'session' dimension"):
        friedman(_scores().rename(session="run"))


def test_friedman_rejects_all_ties():
    with pytest.raises(ValueError, match="all values tie"):
        friedman(xr.DataArray(np.ones((3, 4)), dims=("model", "session")))


def test_iman_davenport_rejects_impossible_chi2():
    with pytest.raises(ValueError, match="cannot exceed"):
        iman_davenport(36.6, n_blocks=5, n_treatments=6)


# --------------------------------------------------------------------------- Holm


def test_holm_equals_statsmodels_multipletests():
    p = np.array([0.021, 0.362, 0.655, 0.004, 0.049])
    ds = holm(p)
    reject, adjusted, _, _ = multipletests(p, alpha=0.05, method="holm")
    np.testing.assert_allclose(ds["p_holm"], adjusted)
    np.testing.assert_array_equal(ds["reject"], reject)
    np.testing.assert_array_equal(ds["p_raw"], p)


def test_holm_step_down_stops_at_first_non_rejection():
    # Sorted: 0.01 <= 0.05/3 (reject), 0.03 > 0.05/2 (stop); 0.04 <= 0.05/1 is NOT rejected.
    ds = holm([0.01, 0.04, 0.03])
    np.testing.assert_array_equal(ds["reject"], [True, False, False])
    np.testing.assert_allclose(ds["p_holm"], [0.03, 0.06, 0.06])


def test_holm_corrects_each_family_separately():
    p = xr.DataArray([[0.01, 0.04, 0.03], [0.001, 0.2, 0.5]], dims=("monkey", "model"))
    ds = holm(p, dim="model")
    np.testing.assert_allclose(ds["p_holm"].isel(monkey=1), [0.003, 0.4, 0.5])
    assert ds["p_holm"].dims == ("monkey", "model")


def _holm_reject(p, alpha=0.05):
    return multipletests(np.clip(p, 0, 1), alpha=alpha, method="holm")[0]


def test_holm_near_alpha_agrees_with_statsmodels_at_the_ends_of_every_band():
    # sorted thresholds 0.05/3, 0.05/2, 0.05: the first p sits at its threshold, so the first
    # and, by the step-down, the ones after it may go either way
    p = np.array([0.016, 0.02, 0.3])
    se = np.full(3, 0.001)
    near = holm_near_alpha(xr.DataArray(p, dims="comparison"),
                           xr.DataArray(se, dims="comparison"))
    expected = _holm_reject(p - 2 * se) != _holm_reject(p + 2 * se)
    np.testing.assert_array_equal(near, expected)
    assert near.values.tolist() == [True, True, False]


def test_holm_near_alpha_is_false_far_from_every_threshold():
    p = xr.DataArray([[0.001, 0.2, 0.5], [0.0, 0.004, 0.9]], dims=("monkey", "comparison"))
    near = holm_near_alpha(p, xr.full_like(p, 0.001), alpha=0.05)
    assert not near.any() and near.dims == ("monkey", "comparison")


def test_holm_rejects_p_outside_unit_interval():
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        holm([0.2, 1.5])


def test_holm_rejects_nan():
    with pytest.raises(ValueError, match="NaN"):
        holm([0.2, np.nan])


def test_holm_rejects_empty_and_2d_input():
    with pytest.raises(ValueError, match="at least 1 values"):
        holm([])
    with pytest.raises(ValueError, match="must be 1-D"):
        holm(np.zeros((2, 2)))


# --------------------------------------------------------------------------- Kruskal-Wallis


def test_kruskal_equals_scipy():
    groups = {"SR": [0.045, 0.050, 0.041, 0.055, 0.060, 0.071], "CO": [0.076, 0.080, 0.069, 0.090]}
    ds = kruskal_wallis(groups)
    ref = stats.kruskal(*groups.values())
    assert float(ds["h"]) == pytest.approx(ref.statistic)
    assert float(ds["p"]) == pytest.approx(ref.pvalue)
    assert list(ds["n"].values) == [6, 4] and int(ds["df"]) == 1


def test_kruskal_rejects_a_single_group():
    with pytest.raises(ValueError, match="at least 2 samples"):
        kruskal_wallis([[1.0, 2.0, 3.0]])


def test_kruskal_rejects_too_small_group():
    with pytest.raises(ValueError, match="at least 2 values"):
        kruskal_wallis([[1.0, 2.0, 3.0], [4.0]])


def test_kruskal_rejects_a_bare_array_of_groups():
    with pytest.raises(TypeError, match="mapping or sequence"):
        kruskal_wallis(np.zeros((2, 5)))


def test_kruskal_rejects_nan():
    with pytest.raises(ValueError, match="NaN"):
        kruskal_wallis([[1.0, 2.0, np.nan], [4.0, 5.0]])


# --------------------------------------------------------------------------- Anderson-Darling


def _states(seed=0, shift=0.0):
    rng = np.random.default_rng(seed)
    return rng.normal(0.0, 1.0, 120), rng.normal(shift, 1.0, 30)


@pytest.mark.filterwarnings("ignore:p-value floored:UserWarning")
def test_ad_statistic_equals_scipy():
    pre_post, rot = _states(shift=1.0)
    ds = anderson_darling({"pre_post": pre_post, "rot": rot}, n_resamples=199, seed=1)
    ref = stats.anderson_ksamp([pre_post, rot], variant="midrank")
    assert float(ds["statistic"]) == pytest.approx(ref.statistic)


def test_ad_permutation_p_is_small_for_shifted_samples():
    ds = anderson_darling(_states(shift=1.5), n_resamples=999, seed=2)
    assert float(ds["p"]) == pytest.approx(1 / 1000)


def test_ad_permutation_p_is_large_for_samples_of_one_distribution():
    ds = anderson_darling(_states(shift=0.0), n_resamples=999, seed=3)
    assert 0.05 < float(ds["p"]) <= 1.0


def test_ad_is_reproducible_with_a_seed():
    a = anderson_darling(_states(shift=0.3), n_resamples=199, seed=4)
    b = anderson_darling(_states(shift=0.3), n_resamples=199, seed=4)
    xr.testing.assert_identical(a, b)


def test_ad_requires_an_explicit_seed():
    with pytest.raises(ValueError, match="explicit seed"):
        anderson_darling(_states(), seed=None)


def test_ad_rejects_2d_sample():
    with pytest.raises(ValueError, match="must be 1-D"):
        anderson_darling([np.zeros((3, 3)), np.arange(3.0)], seed=0)


def test_ad_rejects_identical_values():
    with pytest.raises(ValueError, match="all values are identical"):
        anderson_darling([np.ones(5), np.ones(4)], seed=0)


@pytest.mark.filterwarnings("ignore:p-value floored:UserWarning")
def test_resampled_ad_draws_target_sized_resamples():
    pre_post, rot = _states(shift=1.5)
    ds = anderson_darling_resampled(pre_post, rot, n_repeats=50, seed=5)
    draws = np.random.default_rng(5).choice(pre_post, size=(50, rot.size), replace=True)
    expected = stats.anderson_ksamp([draws[7], rot], variant="midrank").statistic
    assert float(ds["statistic"][7]) == pytest.approx(expected)
    assert float(ds["statistic_median"]) == pytest.approx(np.median(ds["statistic"]))


def test_resampled_ad_stays_large_for_shifted_samples():
    ds = anderson_darling_resampled(*_states(shift=1.5), n_repeats=100, seed=6)
    assert float(ds["statistic_median"]) > 5
    assert float(ds["p_tabulated_median"]) == pytest.approx(0.001)


def test_resampled_ad_rejects_a_smaller_sample():
    pre_post, rot = _states()
    with pytest.raises(ValueError, match="at least as long as target"):
        anderson_darling_resampled(rot, pre_post, seed=0)


# --------------------------------------------------------------------------- Weibull


def _weibull(shape, scale, n, seed):
    return stats.weibull_min.rvs(shape, scale=scale, size=n, random_state=seed)


@pytest.mark.parametrize("shape, scale", [(2.047, 1.062), (4.947, 1.504)])
def test_weibull_mle_recovers_shape_and_scale(shape, scale):
    ds = weibull_goodness_of_fit(_weibull(shape, scale, 4000, seed=7), n_mc_samples=9, seed=0)
    # Asymptotic sd of the MLE: shape 0.78 c / sqrt(n), scale 1.05 s / (c sqrt(n)).
    assert float(ds["shape"]) == pytest.approx(shape, abs=4 * 0.78 * shape / np.sqrt(4000))
    scale_sd = 1.05 * scale / (shape * np.sqrt(4000))
    assert float(ds["scale"]) == pytest.approx(scale, abs=4 * scale_sd)


def test_weibull_fit_equals_scipy_mle_with_fixed_location():
    x = _weibull(2.0, 1.5, 200, seed=8)
    c, _, scale = stats.weibull_min.fit(x, floc=0)
    ds = weibull_goodness_of_fit(x, n_mc_samples=9, seed=0)
    assert (float(ds["shape"]), float(ds["scale"])) == pytest.approx((c, scale))


def test_weibull_gof_accepts_weibull_data():
    ds = weibull_goodness_of_fit(_weibull(2.047, 1.062, 300, seed=9), n_mc_samples=99, seed=10)
    assert float(ds["p"]) > 0.05


def test_weibull_gof_statistic_equals_scipy_goodness_of_fit():
    x = _weibull(1.5, 2.0, 100, seed=13)
    ref = stats.goodness_of_fit(stats.weibull_min, x, known_params={"loc": 0}, statistic="ad",
                                n_mc_samples=49, rng=np.random.default_rng(14))
    ds = weibull_goodness_of_fit(x, n_mc_samples=49, seed=14)
    assert (float(ds["statistic"]), float(ds["p"])) == pytest.approx((ref.statistic, ref.pvalue))


def test_weibull_gof_rejects_bimodal_data():
    rng = np.random.default_rng(11)
    x = np.r_[rng.normal(1.0, 0.05, 150), rng.normal(5.0, 0.05, 150)]
    ds = weibull_goodness_of_fit(x, n_mc_samples=99, seed=12)
    assert float(ds["p"]) <= 1 / (99 + 1)  # no simulated A² as large as the observed one


def test_weibull_rejects_non_positive_values():
    with pytest.raises(ValueError, match="strictly positive"):
        weibull_goodness_of_fit([1.0, 2.0, 0.0, 3.0], seed=0)


def test_weibull_rejects_too_few_values():
    with pytest.raises(ValueError, match="at least 3 values"):
        weibull_goodness_of_fit([1.0, 2.0], seed=0)


def test_weibull_gof_rejects_nan():
    with pytest.raises(ValueError, match="NaN"):
        weibull_goodness_of_fit([1.0, 2.0, np.nan, 3.0], seed=0)
