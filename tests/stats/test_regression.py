"""Tests for motorloop.stats.regression: a known line with outliers, scikit-learn as reference."""

import numpy as np
import pytest
from sklearn.linear_model import LinearRegression, RANSACRegressor

from motorloop.stats.regression import ransac_line


def _line_with_outliers(seed=0, n=60, n_outliers=12):
    rng = np.random.default_rng(seed)
    x = rng.uniform(0.0, 10.0, n)
    y = 2.0 * x + 1.0 + rng.normal(0.0, 0.1, n)
    outliers = rng.choice(n, n_outliers, replace=False)
    y[outliers] += rng.uniform(8.0, 15.0, n_outliers) * rng.choice([-1, 1], n_outliers)
    return x, y, outliers


def test_recovers_known_line_despite_outliers():
    x, y, _ = _line_with_outliers()
    ds = ransac_line(x, y, seed=0)
    assert float(ds["slope"]) == pytest.approx(2.0, abs=0.03)
    assert float(ds["intercept"]) == pytest.approx(1.0, abs=0.15)


def test_flags_the_outliers():
    x, y, outliers = _line_with_outliers()
    ds = ransac_line(x, y, seed=0)
    assert not ds["inlier"].values[outliers].any()
    assert int(ds["n_inliers"]) == ds["inlier"].values.sum() >= len(x) - len(outliers) - 2


def test_r2_on_inliers_is_high_and_on_all_points_lower():
    x, y, _ = _line_with_outliers()
    ds = ransac_line(x, y, seed=0)
    assert float(ds["r2_inliers"]) > 0.99
    assert float(ds["r2_all"]) < float(ds["r2_inliers"])


def test_matches_scikit_learn_with_the_same_random_state():
    x, y, _ = _line_with_outliers(seed=1)
    ref = RANSACRegressor(LinearRegression(), max_trials=1000, random_state=3).fit(x[:, None], y)
    ds = ransac_line(x, y, seed=3)
    assert float(ds["slope"]) == pytest.approx(ref.estimator_.coef_[0])
    np.testing.assert_array_equal(ds["inlier"], ref.inlier_mask_)


def test_same_seed_gives_identical_fit():
    x, y, _ = _line_with_outliers(seed=2)
    assert ransac_line(x, y, seed=5).identical(ransac_line(x, y, seed=5))


def test_rejects_different_lengths():
    with pytest.raises(ValueError, match="same length"):
        ransac_line([1.0, 2.0, 3.0], [1.0, 2.0, 3.0, 4.0], seed=0)


def test_rejects_nan():
    with pytest.raises(ValueError, match="NaN"):
        ransac_line([1.0, 2.0, 3.0, 4.0], [1.0, np.nan, 3.0, 4.0], seed=0)


def test_rejects_too_few_points():
    with pytest.raises(ValueError, match="at least 3 values"):
        ransac_line([1.0, 2.0], [1.0, 2.0], seed=0)


def test_rejects_2d_input():
    with pytest.raises(ValueError, match="must be 1-D"):
        ransac_line(np.zeros((4, 2)), np.zeros(4), seed=0)


def test_rejects_constant_x():
    with pytest.raises(ValueError, match="x is constant"):
        ransac_line([1.0, 1.0, 1.0], [1.0, 2.0, 3.0], seed=0)


def test_requires_an_explicit_seed():
    with pytest.raises(ValueError, match="explicit seed"):
        ransac_line([1.0, 2.0, 3.0], [1.0, 2.0, 3.0], seed=None)


def test_rejects_a_generator_seed_that_scikit_learn_cannot_take():
    with pytest.raises(TypeError, match="scikit-learn random_state"):
        ransac_line([1.0, 2.0, 3.0], [1.0, 2.0, 3.0], seed=np.random.default_rng(0))
