import numpy as np
import pytest
import xarray as xr
from sklearn.cross_decomposition import CCA

from motorloop.analysis.cca import canoncorr, cc_auc, cca_alignment, inverse_cca


def _correlated_pair(n=500, seed=0):
    rng = np.random.default_rng(seed)
    shared = rng.normal(size=(n, 3))
    x = np.column_stack([shared, rng.normal(size=(n, 2))]) @ rng.normal(size=(5, 5))
    y_parts = [shared * [1.0, 0.5, 0.2] + 0.5 * rng.normal(size=(n, 3)), rng.normal(size=(n, 1))]
    y = np.column_stack(y_parts) @ rng.normal(size=(4, 4))
    return x, y


def _latent_datasets(n_latent=10, units=(30, 25), noise=0.0, seed=0):
    """Two populations reading out the same latent dynamics through different linear maps."""
    rng = np.random.default_rng(seed)
    latent = rng.normal(size=(6, 50, n_latent)).cumsum(axis=1)
    return [
        latent @ rng.normal(size=(n_latent, n_unit)) + noise * rng.normal(size=(6, 50, n_unit))
        for n_unit in units
    ]


def test_canonical_correlations_equal_scikit_learn_cca():
    x, y = _correlated_pair()
    model = CCA(n_components=4, max_iter=10_000, tol=1e-14).fit(x, y)
    x_scores, y_scores = model.transform(x, y)
    expected = [np.corrcoef(x_scores[:, i], y_scores[:, i])[0, 1] for i in range(4)]

    np.testing.assert_allclose(canoncorr(x, y).r, expected, atol=1e-6)


def test_canonical_correlations_equal_covariance_eigenproblem():
    x, y = _correlated_pair(seed=1)
    covariance = np.cov(x.T, y.T)
    s_xx, s_yy, s_xy = covariance[:5, :5], covariance[5:, 5:], covariance[:5, 5:]
    product = np.linalg.solve(s_xx, s_xy) @ np.linalg.solve(s_yy, s_xy.T)
    expected = np.sqrt(np.sort(np.linalg.eigvals(product).real)[::-1][:4])

    np.testing.assert_allclose(canoncorr(x, y).r, expected, atol=1e-6)


def test_canonical_variables_are_standardised_and_paired():
    x, y = _correlated_pair(seed=2)

    result = canoncorr(x, y)

    np.testing.assert_allclose(np.cov(result.u.T), np.eye(4), atol=1e-10)
    np.testing.assert_allclose(np.cov(result.v.T), np.eye(4), atol=1e-10)
    cross = np.cov(result.u.T, result.v.T)[:4, 4:]
    np.testing.assert_allclose(cross, np.diag(result.r), atol=1e-10)


def test_canonical_coefficients_are_signed_by_their_largest_entry():
    x, y = _correlated_pair(seed=3)

    result = canoncorr(x, y)
    flipped = canoncorr(-x, -y)  # the same correlations; only the directions' sign is free

    top = result.a[np.argmax(np.abs(result.a), axis=0), np.arange(4)]
    assert np.all(top > 0)
    np.testing.assert_allclose(flipped.r, result.r, atol=1e-12)
    # negating x and y only negates the canonical variables; the signed coefficients stay
    np.testing.assert_allclose(flipped.a, result.a, atol=1e-10)
    np.testing.assert_allclose(flipped.b, result.b, atol=1e-10)
    np.testing.assert_allclose(np.diag(np.cov(result.u.T, result.v.T)[:4, 4:]), result.r,
                               atol=1e-10)


def test_identical_data_give_unit_correlations_and_maximal_auc():
    data = _latent_datasets(units=(30,), noise=0.1)[0]

    result = cca_alignment(data, data, n_components=10)

    np.testing.assert_allclose(result["canonical_correlation"].values, 1.0, atol=1e-8)
    assert float(result["auc"]) == pytest.approx(9.0, abs=1e-7)
    np.testing.assert_array_equal(result["cc"].values, np.arange(1, 11))


def test_shared_latent_dynamics_give_unit_correlations():
    a, b = _latent_datasets()

    cc = cca_alignment(a, b)["canonical_correlation"].values

    np.testing.assert_allclose(cc, 1.0, atol=1e-8)


def test_independent_noise_gives_correlations_near_zero():
    rng = np.random.default_rng(3)
    a = rng.normal(size=(20, 1000, 15))
    b = rng.normal(size=(20, 1000, 12))

    cc = cca_alignment(a, b, n_components=10)["canonical_correlation"].values

    assert cc.max() < 0.08
    assert np.all(np.diff(cc) <= 0)


def test_auc_of_known_curve_is_the_hand_computed_trapezoid():
    # (1 + 0.8) / 2 + (0.8 + 0.5) / 2 + (0.5 + 0.1) / 2
    assert cc_auc(np.array([1.0, 0.8, 0.5, 0.1])) == pytest.approx(1.85)


def test_alignment_auc_is_the_auc_of_its_curve():
    a, b = _latent_datasets(noise=3.0, seed=4)

    result = cca_alignment(a, b)

    assert float(result["auc"]) == pytest.approx(cc_auc(result["canonical_correlation"]))
    assert 0 < float(result["auc"]) < 9


def test_alignment_accepts_dataarrays_with_different_time_labels():
    a, b = _latent_datasets(seed=5)
    labelled_a = xr.DataArray(a, dims=("condition", "time", "unit"),
                              coords={"time": np.arange(50) * 0.01 - 0.25})

    result = cca_alignment(labelled_a, b)

    expected = cca_alignment(a, b)["canonical_correlation"].values
    np.testing.assert_allclose(result["canonical_correlation"].values, expected)


def test_inverse_cca_reconstructs_linear_transform_exactly():
    a, b = _latent_datasets(seed=6)

    result = inverse_cca(a, b, n_components=10, n_reconstructed=3)

    np.testing.assert_allclose(result["r2"].values, 1.0, atol=1e-8)
    assert float(result["r2_total"]) == pytest.approx(1.0, abs=1e-8)
    np.testing.assert_allclose(result["reconstructed"], result["actual"], atol=1e-6)
    assert result["reconstructed"].dims == ("condition", "time", "pc")
    assert result.sizes["pc"] == 3


def test_inverse_cca_of_noisy_transform_is_close():
    a, b = _latent_datasets(noise=0.5, seed=7)

    assert float(inverse_cca(a, b)["r2_total"]) > 0.95


def test_inverse_cca_of_independent_data_explains_nothing():
    rng = np.random.default_rng(8)
    a = rng.normal(size=(10, 300, 15))
    b = rng.normal(size=(10, 300, 15))

    assert float(inverse_cca(a, b)["r2_total"]) < 0.1


def test_inverse_cca_actual_pcs_are_the_targets_leading_pcs():
    a, b = _latent_datasets(noise=0.5, seed=9)
    matrix = b.reshape(-1, b.shape[2])
    _, singular, _ = np.linalg.svd(matrix - matrix.mean(0), full_matrices=False)

    actual = inverse_cca(a, b)["actual"].values.reshape(-1, 3)

    np.testing.assert_allclose(np.linalg.norm(actual, axis=0), singular[:3], rtol=1e-10)


def test_canoncorr_rejects_rank_deficient_matrix():
    x, y = _correlated_pair()
    x = np.column_stack([x, x[:, 0] + x[:, 1]])
    with pytest.raises(ValueError, match=r"x: expected full column rank 6"):
        canoncorr(x, y)


def test_canoncorr_rejects_different_sample_counts():
    x, y = _correlated_pair()
    with pytest.raises(ValueError, match=r"y: expected 500 samples"):
        canoncorr(x, y[:-1])


def test_canoncorr_rejects_too_few_samples():
    with pytest.raises(ValueError, match=r"x: expected at least 6 samples for 5 columns"):
        canoncorr(np.eye(5), np.eye(5))


def test_canoncorr_rejects_nan():
    x, y = _correlated_pair()
    y[3, 1] = np.nan
    with pytest.raises(ValueError, match=r"y: expected finite values"):
        canoncorr(x, y)


def test_alignment_rejects_fewer_units_than_components():
    a, b = _latent_datasets(units=(30, 8))
    with pytest.raises(ValueError, match=r"b: expected at least 10 units"):
        cca_alignment(a, b, n_components=10)


def test_alignment_rejects_unequal_condition_counts():
    a, b = _latent_datasets()
    with pytest.raises(ValueError, match=r"b: expected as many condition entries as a"):
        cca_alignment(a, b[:-1])


def test_alignment_rejects_too_few_samples():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match=r"a: expected at least 11 samples"):
        cca_alignment(rng.normal(size=(2, 5, 12)), rng.normal(size=(2, 5, 12)))


def test_alignment_rejects_nan():
    a, b = _latent_datasets()
    a[0, 0, 0] = np.inf
    with pytest.raises(ValueError, match=r"a: expected finite values"):
        cca_alignment(a, b)


def test_alignment_rejects_wrong_shape():
    with pytest.raises(ValueError, match=r"a: expected a 3-D array"):
        cca_alignment(np.ones((100, 12)), np.ones((100, 12)))


def test_inverse_cca_rejects_more_reconstructed_than_components():
    a, b = _latent_datasets()
    with pytest.raises(ValueError, match=r"n_reconstructed: expected at most n_components = 4"):
        inverse_cca(a, b, n_components=4, n_reconstructed=5)


def test_auc_rejects_out_of_range_correlations():
    with pytest.raises(ValueError, match=r"cc: expected finite correlations in \[0, 1\]"):
        cc_auc([0.5, 1.2])


def test_auc_rejects_single_value():
    with pytest.raises(ValueError, match=r"cc: expected at least 2 canonical correlations"):
        cc_auc([0.5])


def test_alignment_rejects_latent_dynamics_of_lower_dimension_than_m():
    a, b = _latent_datasets(n_latent=6)
    with pytest.raises(ValueError, match=r"a: expected activity spanning at least 10 dimensions"):
        cca_alignment(a, b, n_components=10)


def _exact_alignment(a, b, m):
    """The MATLAB-exact path: PCA by the full SVD (scikit-learn), then canoncorr of the scores."""
    from motorloop.analysis.pca import fit_pca

    fits = [fit_pca(x.reshape(-1, x.shape[-1]), m) for x in (a, b)]
    return canoncorr(fits[0].scores, fits[1].scores).r, fits


@pytest.mark.parametrize("units", [(30, 25), (400, 350)], ids=["units<samples", "units>samples"])
def test_alignment_equals_canoncorr_of_full_svd_pca(units):
    # units > samples (6 x 50 = 300) takes the samples x samples Gram matrix
    a, b = _latent_datasets(n_latent=12, units=units, noise=0.3, seed=3)
    result = cca_alignment(a, b, n_components=10)
    expected, fits = _exact_alignment(a, b, 10)
    np.testing.assert_allclose(result["canonical_correlation"].values, expected, atol=1e-10)
    np.testing.assert_allclose(result["explained_variance_ratio_a"].values,
                               fits[0].explained_variance_ratio, rtol=1e-10)
    np.testing.assert_allclose(result["explained_variance_ratio_b"].values,
                               fits[1].explained_variance_ratio, rtol=1e-10)


def test_alignment_with_a_faint_mth_component_equals_the_exact_path():
    # the 10th latent carries 1e-12 of the first's variance, the 11th 1e-14: the Gram matrix's
    # rounding (1e-16 of the first) would mix them, so the basis comes from the SVD
    rng = np.random.default_rng(4)
    latent = rng.normal(size=(6, 50, 11)) * np.r_[np.ones(9), 1e-6, 1e-7]
    a = latent @ rng.normal(size=(11, 20))
    b = latent @ rng.normal(size=(11, 15)) + 1e-3 * rng.normal(size=(6, 50, 15))
    expected, _ = _exact_alignment(a, b, 10)
    np.testing.assert_allclose(cca_alignment(a, b)["canonical_correlation"].values, expected,
                               atol=1e-10)
