"""Weibull fits, the closed-form KL (Bauckhage 2013), DTDM/TDM/CVaR errors and d_p distances."""

import numpy as np
import pytest
import torch
from scipy import integrate, stats

from motorloop.analysis import weibull as wb

PAIRS = [
    ((2.047, 1.062), (4.947, 1.504)),  # the paper's fits (beta, gamma reordered as shape, scale)
    ((1.062, 2.047), (1.504, 4.947)),
    ((0.7, 1.0), (1.3, 2.5)),
    ((3.0, 0.5), (0.9, 0.8)),
]


def _numerical_kl(p1, p2):
    d1 = stats.weibull_min(p1[0], scale=p1[1])
    d2 = stats.weibull_min(p2[0], scale=p2[1])

    def integrand(x):
        return d1.pdf(x) * (d1.logpdf(x) - d2.logpdf(x))

    upper = d1.ppf(1 - 1e-16)
    return integrate.quad(
        integrand, 0, upper, points=[d1.ppf(0.5)], limit=500, epsabs=1e-12, epsrel=1e-12
    )[0]


def test_fit_recovers_known_shape_and_scale():
    rng = np.random.default_rng(1)
    x = stats.weibull_min.rvs(1.5, scale=4.9, size=20000, random_state=rng)
    shape, scale = wb.fit_weibull(x)
    # standard errors at n = 20000: about 0.008 (shape) and 0.024 (scale); allow 4 SE
    assert shape == pytest.approx(1.5, abs=0.035)
    assert scale == pytest.approx(4.9, abs=0.1)


def test_fit_equals_scipy_with_location_zero():
    x = stats.weibull_min.rvs(2.0, scale=1.0, size=300, random_state=np.random.default_rng(2))
    shape, _, scale = stats.weibull_min.fit(x, floc=0)
    assert wb.fit_weibull(x) == (pytest.approx(shape), pytest.approx(scale))


def test_fit_rejects_zero_distances():
    with pytest.raises(ValueError, match="1 of 3 distances are <= 0"):
        wb.fit_weibull([0.0, 1.0, 2.0])


def test_fit_rejects_nan():
    with pytest.raises(ValueError, match="NaN"):
        wb.fit_weibull([1.0, np.nan, 2.0])


def test_fit_rejects_2d():
    with pytest.raises(ValueError, match="1-D"):
        wb.fit_weibull(np.ones((3, 2)))


def test_fit_rejects_too_few_samples():
    with pytest.raises(ValueError, match="at least two distinct values"):
        wb.fit_weibull([1.0])


@pytest.mark.parametrize(("p1", "p2"), PAIRS)
def test_kl_closed_form_equals_numerical_integration(p1, p2):
    assert wb.weibull_kl(p1, p2) == pytest.approx(_numerical_kl(p1, p2), abs=1e-6)


@pytest.mark.parametrize(("p1", "p2"), PAIRS)
def test_kl_reverse_direction_also_matches_integration(p1, p2):
    assert wb.weibull_kl(p2, p1) == pytest.approx(_numerical_kl(p2, p1), abs=1e-6)


def test_kl_is_zero_for_identical_parameters():
    assert wb.weibull_kl((1.7, 3.2), (1.7, 3.2)) == pytest.approx(0.0, abs=1e-14)


def test_kl_grows_as_scales_separate():
    kls = [wb.weibull_kl((1.5, 1.0), (1.5, s)) for s in (1.0, 1.2, 1.5, 2.0, 3.0)]
    assert np.all(np.diff(kls) > 0)


def test_kl_grows_as_shapes_separate():
    kls = [wb.weibull_kl((1.5, 1.0), (k, 1.0)) for k in (1.5, 1.8, 2.2, 3.0)]
    assert np.all(np.diff(kls) > 0)


def test_kl_rejects_nonpositive_parameters():
    with pytest.raises(ValueError, match="p2: scale must be positive"):
        wb.weibull_kl((1.0, 1.0), (1.0, 0.0))


def test_kl_rejects_nan_parameters():
    with pytest.raises(ValueError, match="p1: shape must be positive and finite"):
        wb.weibull_kl((np.nan, 1.0), (1.0, 1.0))


def test_kl_rejects_wrong_parameter_count():
    with pytest.raises(ValueError, match=r"expected \(shape, scale\)"):
        wb.weibull_kl((1.0, 1.0, 0.0), (1.0, 1.0))


@pytest.mark.parametrize(("p1", "p2"), PAIRS)
def test_torch_kl_equals_numpy_kl(p1, p2):
    value = wb.weibull_kl_torch(*p1, *p2)
    assert value.dtype == torch.float64
    assert value.item() == pytest.approx(wb.weibull_kl(p1, p2), rel=1e-12, abs=1e-14)


def test_torch_kl_has_finite_gradients_matching_finite_differences():
    params = torch.tensor([2.047, 1.062, 4.947, 1.504], dtype=torch.float64, requires_grad=True)
    wb.weibull_kl_torch(*params).backward()
    assert torch.all(torch.isfinite(params.grad))
    assert torch.autograd.gradcheck(
        lambda p: wb.weibull_kl_torch(*p), (params.detach().requires_grad_(),)
    )


def test_torch_kl_rejects_nonpositive():
    with pytest.raises(ValueError, match="scale2: must be positive"):
        wb.weibull_kl_torch(1.0, 1.0, 1.0, -1.0)


def test_torch_fit_agrees_with_scipy_fit():
    x = stats.weibull_min.rvs(1.3, scale=2.5, size=500, random_state=np.random.default_rng(3))
    shape, scale = wb.fit_weibull_torch(torch.tensor(x))
    ref = wb.fit_weibull(x)
    # scipy's optimiser stops about 1e-5 from the root; the Newton solve goes to it
    assert shape.item() == pytest.approx(ref.shape, rel=1e-4)
    assert scale.item() == pytest.approx(ref.scale, rel=1e-4)


def test_torch_fit_solves_the_likelihood_equation():
    x = stats.weibull_min.rvs(1.3, scale=2.5, size=500, random_state=np.random.default_rng(3))
    k, lam = (v.item() for v in wb.fit_weibull_torch(torch.tensor(x)))
    score = 1 / k + np.log(x).mean() - np.sum(x**k * np.log(x)) / np.sum(x**k)
    assert score == pytest.approx(0.0, abs=1e-12)
    assert lam == pytest.approx(np.mean(x**k) ** (1 / k), rel=1e-12)


def test_torch_fit_gradient_matches_finite_differences():
    x = stats.weibull_min.rvs(1.8, scale=1.2, size=40, random_state=np.random.default_rng(4))
    d = torch.tensor(x, requires_grad=True)
    assert torch.autograd.gradcheck(lambda v: wb.fit_weibull_torch(v), (d,))


def test_torch_fit_rejects_nan():
    with pytest.raises(ValueError, match="NaN"):
        wb.fit_weibull_torch(torch.tensor([1.0, float("nan"), 2.0]))


def test_torch_fit_rejects_2d():
    with pytest.raises(ValueError, match=r"expected shape \(n,\)"):
        wb.fit_weibull_torch(torch.ones(3, 2))


def test_torch_fit_rejects_too_few_samples():
    with pytest.raises(ValueError, match="at least two distinct values"):
        wb.fit_weibull_torch(torch.tensor([1.0]))


def test_dtdm_error_is_kl_of_ideal_to_error():
    ideal, error = (2.047, 1.062), (4.947, 1.504)
    assert wb.dtdm_error(ideal, error) == wb.weibull_kl(ideal, error)


def test_tdm_error_is_difference_of_weibull_means():
    ideal, error = (2.0, 1.0), (1.0, 3.0)  # means sqrt(pi)/2 and 3
    assert wb.tdm_error(ideal, error) == pytest.approx(3.0 - np.sqrt(np.pi) / 2)


def test_upper_tail_mean_matches_numerical_tail_expectation():
    k, lam, alpha = 1.504, 4.947, 0.1
    dist = stats.weibull_min(k, scale=lam)
    q = dist.ppf(1 - alpha)
    numeric = integrate.quad(lambda x: x * dist.pdf(x), q, np.inf, epsabs=1e-12)[0] / alpha
    assert wb.weibull_upper_tail_mean((k, lam), alpha) == pytest.approx(numeric, rel=1e-9)


def test_upper_tail_mean_at_alpha_one_is_the_mean():
    assert wb.weibull_upper_tail_mean((1.3, 2.0), 1.0) == pytest.approx(wb.weibull_mean((1.3, 2.0)))


def test_cvar_error_is_difference_of_upper_tail_distances():
    ideal, error = (2.047, 1.062), (1.504, 4.947)
    expected = wb.weibull_upper_tail_mean(error, 0.05) - wb.weibull_upper_tail_mean(ideal, 0.05)
    assert wb.cvar_error(ideal, error, alpha=0.05) == pytest.approx(expected)
    assert expected > 0


def test_cvar_error_rejects_alpha_outside_unit_interval():
    with pytest.raises(ValueError, match=r"alpha must lie in \(0, 1\]"):
        wb.cvar_error((1.0, 1.0), (1.0, 2.0), alpha=0.0)


def test_distributional_errors_dataset_has_both_fits_and_errors():
    rng = np.random.default_rng(5)
    d_i = stats.weibull_min.rvs(2.0, scale=1.0, size=400, random_state=rng)
    d_e = stats.weibull_min.rvs(1.5, scale=5.0, size=300, random_state=rng)
    ds = wb.distributional_errors(d_i, d_e, alpha=0.2)
    assert list(ds["distribution"].values) == ["ideal", "error"]
    ideal = wb.fit_weibull(d_i)
    error = wb.fit_weibull(d_e)
    assert ds["dtdm_error"].item() == pytest.approx(wb.weibull_kl(ideal, error))
    assert ds["cvar_error"].item() == pytest.approx(wb.cvar_error(ideal, error, 0.2))
    assert ds["n_samples"].values.tolist() == [400, 300]


def test_pairwise_distances_within_one_set_counts_each_pair_once():
    d = wb.pairwise_distances(np.array([0.0, 1.0, 3.0]))
    np.testing.assert_allclose(d, [1.0, 3.0, 2.0])


def test_pairwise_distances_between_sets_are_euclidean():
    x = np.array([[0.0, 0.0], [1.0, 1.0]])
    y = np.array([[3.0, 4.0]])
    np.testing.assert_allclose(wb.pairwise_distances(x, y), [5.0, np.sqrt(13.0)])


def test_pairwise_distances_l1():
    np.testing.assert_allclose(wb.pairwise_distances([[0.0, 0.0]], [[3.0, 4.0]], p=1), [7.0])


def test_pairwise_distances_rejects_feature_mismatch():
    with pytest.raises(ValueError, match="x has 2 features but y has 3"):
        wb.pairwise_distances(np.zeros((2, 2)), np.zeros((2, 3)))


def test_pairwise_distances_rejects_nan():
    with pytest.raises(ValueError, match="y: contains NaN"):
        wb.pairwise_distances([1.0, 2.0], [np.nan])


def test_pairwise_distances_rejects_3d():
    with pytest.raises(ValueError, match=r"expected shape \(sample,\) or \(sample, feature\)"):
        wb.pairwise_distances(np.zeros((2, 2, 2)))


def test_pairwise_distances_rejects_single_sample_within_set():
    with pytest.raises(ValueError, match="at least 2 samples"):
        wb.pairwise_distances([1.0])
