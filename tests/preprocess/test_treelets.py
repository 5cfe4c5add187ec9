"""Treelet Transform: orthonormal bases, Jacobi rotations, energy and the block-covariance case."""

import numpy as np
import pytest
from scipy.linalg import block_diag

from motorloop.preprocess.treelets import TreeletTransform, treelet_decomposition


def _random_cov(p=8, seed=0):
    a = np.random.default_rng(seed).normal(size=(3 * p, p))
    return np.cov(a, rowvar=False)


def _block(size, rho, var=1.0):
    return var * ((1 - rho) * np.eye(size) + rho * np.ones((size, size)))


def test_every_level_basis_is_orthonormal():
    tree = treelet_decomposition(_random_cov())
    for basis in tree.bases:
        np.testing.assert_allclose(basis.T @ basis, np.eye(basis.shape[0]), atol=1e-12)


def test_rotated_covariance_equals_basis_projection():
    cov = _random_cov()
    tree = treelet_decomposition(cov)
    for basis, rotated in zip(tree.bases, tree.covariances, strict=True):
        np.testing.assert_allclose(basis.T @ cov @ basis, rotated, atol=1e-12)


def test_energy_is_preserved_at_every_level():
    cov = _random_cov()
    tree = treelet_decomposition(cov)
    np.testing.assert_allclose(np.trace(tree.covariances, axis1=1, axis2=2), np.trace(cov))


def test_merged_pair_is_decorrelated_and_sum_has_larger_variance():
    tree = treelet_decomposition(_random_cov())
    for level, (keep, drop) in enumerate(tree.merges, start=1):
        rotated = tree.covariances[level]
        assert rotated[keep, drop] == 0.0
        assert rotated[keep, keep] >= rotated[drop, drop]
        assert np.abs(tree.angles[level - 1]) <= np.pi / 4 + 1e-15


def test_difference_variables_leave_the_merging():
    tree = treelet_decomposition(_random_cov(p=6))
    drops = tree.merges[:, 1]
    assert len(set(drops.tolist())) == 5
    assert tree.sum_masks[-1].sum() == 1
    for level, (keep, drop) in enumerate(tree.merges, start=1):
        assert tree.sum_masks[level - 1, keep] and tree.sum_masks[level - 1, drop]
        assert not tree.sum_masks[level, drop]


def test_first_merge_is_most_correlated_pair():
    cov = np.array([[1.0, 0.2, 0.1], [0.2, 4.0, 1.8], [0.1, 1.8, 1.0]])  # corr(1, 2) = 0.9
    tree = treelet_decomposition(cov)
    assert sorted(tree.merges[0].tolist()) == [1, 2]
    assert tree.similarities[0] == pytest.approx(0.9)


def test_equal_variance_perfect_correlation_merges_at_pi_over_4():
    tree = treelet_decomposition(np.ones((2, 2)))
    assert tree.angles[0] == pytest.approx(np.pi / 4)
    keep, drop = tree.merges[0]
    np.testing.assert_allclose(tree.bases[1][:, keep], [1 / np.sqrt(2), 1 / np.sqrt(2)])
    assert tree.covariances[1][keep, keep] == pytest.approx(2.0)
    assert tree.covariances[1][drop, drop] == pytest.approx(0.0, abs=1e-15)


def test_block_covariance_gives_block_average_basis_vectors():
    cov = block_diag(_block(3, 0.8, 2.0), _block(4, 0.5, 1.0))
    tree = treelet_decomposition(cov)
    level = 2 + 3  # every within-block pair merged, the blocks not yet joined
    sums = np.flatnonzero(tree.sum_masks[level])
    vectors = np.abs(tree.bases[level][:, sums].T)
    expected = np.array([[1 / np.sqrt(3)] * 3 + [0] * 4, [0] * 3 + [0.5] * 4])
    np.testing.assert_allclose(vectors[np.argsort(-vectors[:, 0])], expected, atol=1e-12)


def test_uncorrelated_blocks_are_joined_without_rotation():
    cov = block_diag(_block(2, 0.9), _block(2, 0.9, 3.0))
    tree = treelet_decomposition(cov)
    assert tree.angles[-1] == 0.0
    np.testing.assert_allclose(tree.bases[-1], tree.bases[-2])


def test_decomposition_rejects_non_square():
    with pytest.raises(ValueError, match=r"square \(p, p\)"):
        treelet_decomposition(np.ones((2, 3)))


def test_decomposition_rejects_nan():
    cov = np.eye(3)
    cov[0, 1] = cov[1, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        treelet_decomposition(cov)


def test_decomposition_rejects_zero_variance():
    with pytest.raises(ValueError, match=r"variables \[1\] have zero variance"):
        treelet_decomposition(np.diag([1.0, 0.0, 2.0]))


def test_decomposition_rejects_asymmetric():
    with pytest.raises(ValueError, match="not symmetric"):
        treelet_decomposition(np.array([[1.0, 0.5], [0.1, 1.0]]))


def test_transform_returns_highest_variance_features_of_last_level():
    x = np.random.default_rng(1).normal(size=(60, 12)) @ np.random.default_rng(2).normal(
        size=(12, 12)
    )
    model = TreeletTransform(n_components=4).fit(x)
    assert model.level_ == 11
    energy = np.diag(model.tree_.covariances[-1])
    np.testing.assert_allclose(model.explained_variance_, np.sort(energy)[::-1][:4])
    features = model.transform(x)
    assert features.shape == (60, 4)
    np.testing.assert_allclose(features.var(axis=0, ddof=1), model.explained_variance_)


def test_transform_of_all_components_preserves_pairwise_distances():
    x = np.random.default_rng(3).normal(size=(20, 6))
    features = TreeletTransform(n_components=6).fit_transform(x)
    d_in = np.linalg.norm(x[:, None] - x[None], axis=-1)
    d_out = np.linalg.norm(features[:, None] - features[None], axis=-1)
    np.testing.assert_allclose(d_out, d_in, atol=1e-12)


def test_level_zero_selects_original_coordinates_by_variance():
    x = np.random.default_rng(4).normal(size=(100, 3)) * np.array([1.0, 5.0, 2.0])
    model = TreeletTransform(n_components=2, level=0).fit(x)
    assert model.component_indices_.tolist() == [1, 2]
    np.testing.assert_allclose(model.transform(x), x[:, [1, 2]] - x[:, [1, 2]].mean(axis=0))


def test_estimator_exposes_scikit_learn_params():
    assert TreeletTransform(n_components=3, level=2).get_params() == {"n_components": 3, "level": 2}


def test_fit_rejects_too_few_samples():
    with pytest.raises(ValueError, match="at least 2 samples"):
        TreeletTransform(n_components=1).fit(np.ones((1, 3)))


def test_fit_rejects_nan():
    x = np.ones((5, 3))
    x[2, 1] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        TreeletTransform(n_components=1).fit(x)


def test_fit_rejects_constant_feature():
    x = np.random.default_rng(0).normal(size=(6, 3))
    x[:, 2] = 1.0
    with pytest.raises(ValueError, match=r"features \[2\] are constant"):
        TreeletTransform(n_components=1).fit(x)


def test_fit_rejects_1d():
    with pytest.raises(ValueError, match=r"expected shape \(sample, feature\)"):
        TreeletTransform(n_components=1).fit(np.ones(5))


def test_fit_rejects_more_components_than_features():
    with pytest.raises(ValueError, match=r"n_components must be an integer in \[1, 3\]"):
        TreeletTransform(n_components=10).fit(np.random.default_rng(0).normal(size=(5, 3)))


def test_fit_rejects_level_beyond_tree():
    with pytest.raises(ValueError, match=r"level must be an integer in \[0, 2\]"):
        TreeletTransform(n_components=1, level=3).fit(np.random.default_rng(0).normal(size=(5, 3)))


def test_transform_rejects_wrong_feature_count():
    model = TreeletTransform(n_components=2).fit(np.random.default_rng(0).normal(size=(5, 3)))
    with pytest.raises(ValueError, match="expected 3 features, got 4"):
        model.transform(np.zeros((2, 4)))


def test_transform_before_fit_is_an_error():
    with pytest.raises(ValueError, match="call fit before transform"):
        TreeletTransform().transform(np.zeros((2, 3)))
