"""Robust straight-line fits: RANSAC with an ordinary least-squares line (P3 Fig 7).

:func:`ransac_line` wraps scikit-learn's ``RANSACRegressor(LinearRegression())`` with an explicit
``random_state`` and reports R² twice, because papers rarely say which one they print:

- ``r2_inliers``: R² of the final line on the RANSAC inliers only (the points it was fitted to);
- ``r2_all``: R² of the same line on every point, outliers included (can be negative).
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from sklearn.linear_model import LinearRegression, RANSACRegressor
from sklearn.metrics import r2_score

from motorloop.stats.bootstrap import as_sample
from motorloop.validation import check_integer, check_positive_real, check_seed

__all__ = ["ransac_line"]


def ransac_line(x, y, *, seed: int, residual_threshold: float | None = None,
                max_trials: int = 1000) -> xr.Dataset:
    """Fit ``y = slope * x + intercept`` robustly with RANSAC.

    Parameters
    ----------
    x, y : 1-D array_like
        Paired finite values, at least 3 points; ``x`` must not be constant.
    seed : int
        ``random_state`` of ``RANSACRegressor`` (required).
    residual_threshold : float, optional
        Largest absolute residual of an inlier; None uses scikit-learn's default, the median
        absolute deviation of ``y``.
    max_trials : int, default 1000
        Random minimal subsets tried.

    Returns
    -------
    xarray.Dataset
        ``slope``, ``intercept``, ``r2_inliers`` (R² on the inliers), ``r2_all`` (R² of the same
        line on all points), ``n_inliers`` and the boolean ``inlier`` mask over ``point``.

    Raises
    ------
    ValueError
        On wrong shapes or lengths, NaN/inf, fewer than 3 points, a constant ``x``, bad options,
        a missing seed, or when RANSAC finds no consensus set.
    TypeError
        If ``seed`` is not an int (e.g. a numpy Generator).
    """
    xs = as_sample(x, "x", 3)
    ys = as_sample(y, "y", 3)
    if xs.size != ys.size:
        raise ValueError(f"x and y must have the same length, got {xs.size} and {ys.size}")
    if np.ptp(xs) == 0:
        raise ValueError("x is constant: a line through it is undefined")
    if residual_threshold is not None:
        residual_threshold = check_positive_real(residual_threshold, "residual_threshold")
    # scikit-learn takes an int or a legacy RandomState, not a numpy Generator
    model = RANSACRegressor(LinearRegression(), residual_threshold=residual_threshold,
                            max_trials=check_integer(max_trials, "max_trials", 1),
                            random_state=check_seed(seed, "seed (scikit-learn random_state)"))
    model.fit(xs[:, None], ys)  # raises ValueError when no consensus set is found
    inlier = np.asarray(model.inlier_mask_, dtype=bool)
    predicted = model.predict(xs[:, None])
    ds = xr.Dataset({
        "slope": float(model.estimator_.coef_[0]),
        "intercept": float(model.estimator_.intercept_),
        "r2_inliers": float(r2_score(ys[inlier], predicted[inlier])),
        "r2_all": float(r2_score(ys, predicted)),
        "n_inliers": int(inlier.sum()),
        "inlier": ("point", inlier),
    })
    ds.attrs = {"method": "RANSACRegressor(LinearRegression())", "seed": int(seed),
                "r2_inliers": "R² of the final line on the inliers only",
                "r2_all": "R² of the final line on all points"}
    return ds
