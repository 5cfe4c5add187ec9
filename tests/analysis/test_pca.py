import numpy as np
import pytest
import xarray as xr

from motorloop.analysis.pca import (
    fit_pca,
    n_components_for_variance,
    pca_explained_variance_ratio,
    pca_project,
)


def _activity(seed=0, n_condition=4, n_time=30, n_unit=8):
    rng = np.random.default_rng(seed)
    mixing = rng.normal(size=(n_unit, n_unit)) * np.linspace(3.0, 0.1, n_unit)[:, None]
    return rng.normal(size=(n_condition, n_time, n_unit)) @ mixing


def test_explained_variance_ratio_equals_covariance_eigenvalues():
    data = _activity()
    eigenvalues = np.linalg.eigvalsh(np.cov(data.reshape(-1, data.shape[2]).T))[::-1]

    ratio = pca_explained_variance_ratio(data)

    np.testing.assert_allclose(ratio.values, eigenvalues / eigenvalues.sum(), rtol=1e-10)
    assert ratio.dims == ("pc",)
    np.testing.assert_array_equal(ratio["pc"].values, np.arange(1, 9))


def test_data_in_a_plane_has_two_components_with_all_variance():
    rng = np.random.default_rng(1)
    data = rng.normal(size=(3, 40, 2)) @ rng.normal(size=(2, 6))

    ratio = pca_explained_variance_ratio(data, n_components=4)

    assert ratio.values[:2].sum() == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(ratio.values[2:], 0.0, atol=1e-12)


def test_projection_with_all_components_reconstructs_data():
    data = _activity(seed=2)

    result = pca_project(data, n_components=8)

    rebuilt = result["scores"].values @ result["components"].values + result["mean"].values
    np.testing.assert_allclose(rebuilt, data, atol=1e-10)
    assert result["scores"].dims == ("condition", "time", "pc")


def test_components_are_orthonormal():
    result = pca_project(_activity(seed=3), n_components=5)

    components = result["components"].values
    np.testing.assert_allclose(components @ components.T, np.eye(5), atol=1e-12)


def test_component_signs_do_not_depend_on_the_data_sign():
    # an axis's sign is free; scikit-learn fixes it (largest |loading| positive), so the same
    # data give the same axes whatever sign the SVD returned on this CPU
    matrix = np.random.default_rng(3).normal(size=(60, 6)) @ np.diag([5, 4, 3, 2, 1, 0.5])

    fit, flipped = fit_pca(matrix, 4), fit_pca(-matrix, 4)

    np.testing.assert_allclose(flipped.components, fit.components, atol=1e-12)
    top = fit.components[np.arange(4), np.argmax(np.abs(fit.components), axis=1)]
    assert np.all(top > 0)


def test_dataarray_dims_are_matched_by_name_not_position():
    data = _activity(seed=4)
    labelled = xr.DataArray(data, dims=("condition", "time", "unit"))

    transposed = pca_explained_variance_ratio(labelled.transpose("unit", "condition", "time"))

    np.testing.assert_allclose(transposed.values, pca_explained_variance_ratio(data).values)


def test_projection_keeps_input_coordinates():
    times = np.arange(30) * 0.01 - 0.1
    data = xr.DataArray(
        _activity(seed=5),
        dims=("condition", "time", "unit"),
        coords={"time": ("time", times, {"units": "s"}), "condition": list("abcd")},
    )

    result = pca_project(data, n_components=3)

    np.testing.assert_array_equal(result["time"].values, times)
    assert list(result["condition"].values) == list("abcd")


def test_fit_pca_scores_are_centred_projections():
    matrix = _activity(seed=6).reshape(-1, 8)

    fit = fit_pca(matrix, 3)

    np.testing.assert_allclose(fit.scores, (matrix - matrix.mean(0)) @ fit.components.T)


@pytest.mark.parametrize(
    ("fraction", "expected"), [(0.5, 1), (0.8, 2), (0.81, 3), (1.0, 3)]
)
def test_components_needed_for_variance_fraction(fraction, expected):
    assert n_components_for_variance(np.array([0.5, 0.3, 0.2]), fraction) == expected


def test_rejects_two_dimensional_array():
    with pytest.raises(ValueError, match=r"data: expected a 3-D array"):
        pca_explained_variance_ratio(np.ones((10, 3)))


def test_rejects_wrong_dim_names():
    data = xr.DataArray(_activity(), dims=("trial", "time", "unit"))
    with pytest.raises(ValueError, match=r"data: expected a DataArray with dims"):
        pca_project(data, 2)


def test_rejects_nan():
    data = _activity()
    data[0, 0, 0] = np.nan
    with pytest.raises(ValueError, match=r"data: expected finite values"):
        pca_project(data, 2)


def test_rejects_more_components_than_units():
    with pytest.raises(ValueError, match=r"data: expected at least n_components = 9 units"):
        pca_project(_activity(), 9)


def test_rejects_more_components_than_samples():
    with pytest.raises(ValueError, match=r"n_components: expected at most"):
        fit_pca(np.ones((3, 8)) + np.eye(3, 8), 5)


def test_rejects_too_few_samples():
    with pytest.raises(ValueError, match=r"matrix: expected at least 2 samples"):
        fit_pca(np.ones((1, 4)))


def test_rejects_non_integer_component_count():
    with pytest.raises(ValueError, match=r"n_components: expected an integer >= 1"):
        pca_project(_activity(), 2.5)


def test_rejects_unreachable_variance_fraction():
    with pytest.raises(ValueError, match=r"fraction: the given components capture only"):
        n_components_for_variance([0.5, 0.2], 0.9)


def test_rejects_fraction_above_one():
    with pytest.raises(ValueError, match=r"fraction: expected a number in \(0, 1\]"):
        n_components_for_variance([0.5, 0.5], 1.5)


def test_rejects_nan_ratios():
    with pytest.raises(ValueError, match=r"explained_variance_ratio: expected finite"):
        n_components_for_variance([0.5, np.nan], 0.5)
