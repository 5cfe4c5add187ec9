import numpy as np
import pytest
import scipy.spatial
from sklearn.decomposition import PCA

from motorloop.analysis.procrustes import procrustes_disparity


def _population(n_unit, seed=0, n_condition=3, n_time=40):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n_condition, n_time, n_unit)).cumsum(axis=1)


def _orthogonal(n, seed):
    return np.linalg.qr(np.random.default_rng(seed).normal(size=(n, n)))[0]


def _scipy_disparities(reference, other):
    return [scipy.spatial.procrustes(r, o)[2] for r, o in zip(reference, other, strict=True)]


def _sklearn_pca(data, n_components):
    n_condition, n_time, n_unit = data.shape
    scores = PCA(n_components=n_components).fit_transform(data.reshape(-1, n_unit))
    return scores.reshape(n_condition, n_time, n_components)


def test_equal_shapes_match_scipy_per_condition():
    reference, other = _population(6, seed=1), _population(6, seed=2)
    expected = _scipy_disparities(reference, other)

    result = procrustes_disparity(reference, other)

    np.testing.assert_allclose(result["disparity"].values, expected, rtol=1e-12)
    assert float(result["mean_disparity"]) == pytest.approx(np.mean(expected))


def test_pooled_disparity_matches_scipy_on_stacked_conditions():
    reference, other = _population(6, seed=1), _population(6, seed=2)
    expected = scipy.spatial.procrustes(reference.reshape(-1, 6), other.reshape(-1, 6))[2]

    assert float(procrustes_disparity(reference, other)["disparity_pooled"]) == pytest.approx(
        expected
    )


def test_rotated_scaled_shifted_copy_has_zero_disparity():
    reference = _population(5, seed=3)
    other = 3.7 * reference @ _orthogonal(5, seed=4) + 2.0

    np.testing.assert_allclose(procrustes_disparity(reference, other)["disparity"], 0.0, atol=1e-12)


def test_disparity_is_invariant_to_rotating_and_scaling_other():
    reference, other = _population(5, seed=5), _population(5, seed=6)

    moved = procrustes_disparity(reference, 0.2 * other @ _orthogonal(5, seed=7))

    np.testing.assert_allclose(
        moved["disparity"], procrustes_disparity(reference, other)["disparity"], rtol=1e-10
    )


def test_zero_padding_appends_columns_to_the_smaller_dataset():
    reference, other = _population(7, seed=8), _population(4, seed=9)
    padded = np.concatenate([other, np.zeros((3, 40, 3))], axis=2)
    expected = _scipy_disparities(reference, padded)

    result = procrustes_disparity(reference, other, equalise="zero")

    np.testing.assert_allclose(result["disparity"].values, expected, rtol=1e-12)
    assert result.attrs["n_units"] == 7


def test_zero_padding_of_a_rotated_subspace_has_zero_disparity():
    signal = _population(3, seed=10)
    reference = np.concatenate([signal, np.zeros((3, 40, 2))], axis=2)

    result = procrustes_disparity(reference, signal @ _orthogonal(3, seed=11), equalise="zero")

    np.testing.assert_allclose(result["disparity"], 0.0, atol=1e-12)


def test_pca_reduces_the_larger_dataset_with_pca_over_all_conditions():
    reference, other = _population(4, seed=12), _population(9, seed=13)
    expected = _scipy_disparities(reference, _sklearn_pca(other, 4))

    result = procrustes_disparity(reference, other, equalise="pca")

    np.testing.assert_allclose(result["disparity"].values, expected, rtol=1e-10)
    assert result.attrs["n_units"] == 4


def test_pca_of_an_orthonormal_embedding_has_zero_disparity():
    reference = _population(3, seed=14)
    embedding = np.linalg.qr(np.random.default_rng(15).normal(size=(10, 3)))[0].T

    result = procrustes_disparity(reference, reference @ embedding, equalise="pca")

    np.testing.assert_allclose(result["disparity"], 0.0, atol=1e-10)


def test_pca_mode_reduces_the_reference_when_it_is_larger():
    reference, other = _population(9, seed=16), _population(4, seed=17)
    expected = _scipy_disparities(_sklearn_pca(reference, 4), other)

    result = procrustes_disparity(reference, other, equalise="pca")

    np.testing.assert_allclose(result["disparity"].values, expected, rtol=1e-10)


@pytest.mark.parametrize(("n_other", "same_as"), [(9, "pca"), (2, "zero")])
def test_auto_changes_only_other(n_other, same_as):
    reference, other = _population(5, seed=18), _population(n_other, seed=19)

    auto = procrustes_disparity(reference, other)

    np.testing.assert_allclose(
        auto["disparity"], procrustes_disparity(reference, other, equalise=same_as)["disparity"]
    )
    assert auto.attrs["n_units"] == 5


def test_rejects_unknown_equalise_method():
    with pytest.raises(ValueError, match=r"equalise: expected one of \('auto', 'pca', 'zero'\)"):
        procrustes_disparity(_population(3), _population(3), equalise="pad")


def test_rejects_unequal_time_counts():
    with pytest.raises(ValueError, match=r"other: expected as many time entries as reference"):
        procrustes_disparity(_population(3), _population(3, n_time=30))


def test_rejects_nan():
    other = _population(3)
    other[0, 5, 1] = np.nan
    with pytest.raises(ValueError, match=r"other: expected finite values"):
        procrustes_disparity(_population(3), other)


def test_rejects_constant_condition():
    reference = _population(3)
    reference[1] = 2.0
    with pytest.raises(ValueError, match=r"reference: condition at position 1 is constant"):
        procrustes_disparity(reference, _population(3, seed=1))


def test_rejects_single_time_point():
    with pytest.raises(ValueError, match=r"reference: expected at least 2 time points"):
        procrustes_disparity(_population(3, n_time=1), _population(3, n_time=1))


def test_rejects_pca_to_more_units_than_samples():
    with pytest.raises(ValueError, match=r"other: expected at least 6 samples"):
        procrustes_disparity(_population(6, n_condition=1, n_time=4),
                             _population(8, n_condition=1, n_time=4))


def test_rejects_wrong_shape():
    with pytest.raises(ValueError, match=r"reference: expected a 3-D array"):
        procrustes_disparity(np.ones((40, 3)), np.ones((40, 3)))
