"""Principal component analysis of population activity (scikit-learn PCA, exact SVD)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import xarray as xr
from sklearn.decomposition import PCA

from motorloop.validation import (
    as_matrix,
    as_neural_data,
    check_integer,
    check_real,
    labels_from_one,
    stack_samples,
)


class PCAFit(NamedTuple):
    """Result of :func:`fit_pca` on a samples x features matrix."""

    scores: np.ndarray
    """Projections of the centred samples, shape ``(samples, n_components)``."""
    components: np.ndarray
    """Orthonormal principal axes as rows, shape ``(n_components, features)``."""
    explained_variance_ratio: np.ndarray
    """Fraction of the total variance along each axis, shape ``(n_components,)``."""
    mean: np.ndarray
    """Feature means removed before projecting, shape ``(features,)``."""


def fit_pca(matrix: np.ndarray, n_components: int | None = None) -> PCAFit:
    """Fit PCA to a samples x features matrix.

    Parameters
    ----------
    matrix : numpy.ndarray
        Data shaped ``(samples, features)``, finite.
    n_components : int, optional
        Number of components to keep, at most ``min(samples, features)``. Default: all of them.

    Returns
    -------
    PCAFit
        Scores, components, explained variance ratios and the feature means.
    """
    values = as_matrix(matrix, "matrix")
    limit = min(values.shape)
    if n_components is None:
        n_components = limit
    n_components = check_integer(n_components, "n_components", 1)
    if n_components > limit:
        raise ValueError(
            f"n_components: expected at most min(samples, features) = {limit}, got {n_components}"
        )
    # The full LAPACK SVD is exact and deterministic; the randomised solvers are neither.
    model = PCA(n_components=n_components, svd_solver="full")
    scores = model.fit_transform(values)
    return PCAFit(scores, model.components_, model.explained_variance_ratio_, model.mean_)


def pca_explained_variance_ratio(
    data: xr.DataArray | np.ndarray, n_components: int | None = None
) -> xr.DataArray:
    """Explained variance ratio of the principal components of population activity.

    Samples are all (condition, time) pairs; features are units.

    Parameters
    ----------
    data : xarray.DataArray or numpy.ndarray
        Activity with dims ``("condition", "time", "unit")``.
    n_components : int, optional
        Number of components, at most ``min(condition * time, unit)``. Default: all.

    Returns
    -------
    xarray.DataArray
        Ratios with dim ``pc`` (coordinates 1, 2, ...), non-increasing, summing to at most 1.
    """
    fit = _fit_neural_pca(data, n_components)
    return xr.DataArray(
        fit.explained_variance_ratio,
        dims="pc",
        coords={"pc": labels_from_one(fit.explained_variance_ratio.size)},
        name="explained_variance_ratio",
        attrs={"description": "fraction of total variance captured by each principal component"},
    )


def pca_project(data: xr.DataArray | np.ndarray, n_components: int) -> xr.Dataset:
    """Project population activity onto its leading principal components.

    Parameters
    ----------
    data : xarray.DataArray or numpy.ndarray
        Activity with dims ``("condition", "time", "unit")``.
    n_components : int
        Number of components, at most ``min(condition * time, unit)``.

    Returns
    -------
    xarray.Dataset
        ``scores`` (condition, time, pc), ``components`` (pc, unit),
        ``explained_variance_ratio`` (pc) and ``mean`` (unit).
    """
    activity = as_neural_data(data, "data")
    fit = _fit_neural_pca(activity, n_components)
    pcs = labels_from_one(n_components)
    n_condition, n_time, _ = activity.shape
    scores = fit.scores.reshape(n_condition, n_time, n_components)
    return xr.Dataset(
        {
            "scores": (("condition", "time", "pc"), scores),
            "components": (("pc", "unit"), fit.components),
            "explained_variance_ratio": ("pc", fit.explained_variance_ratio),
            "mean": ("unit", fit.mean),
        },
        coords={
            "condition": activity["condition"],
            "time": activity["time"],
            "unit": activity["unit"],
            "pc": pcs,
        },
        attrs={"n_components": n_components, "analysis": "pca"},
    )


def n_components_for_variance(explained_variance_ratio: xr.DataArray | np.ndarray,
                              fraction: float) -> int:
    """Smallest number of leading components whose ratios add up to at least ``fraction``.

    Parameters
    ----------
    explained_variance_ratio : xarray.DataArray or numpy.ndarray
        1-D explained variance ratios in component order (e.g. from
        :func:`pca_explained_variance_ratio` with all components).
    fraction : float
        Target fraction of variance, in (0, 1].

    Returns
    -------
    int
        Number of components needed.
    """
    ratios = np.asarray(explained_variance_ratio, dtype=np.float64)
    if ratios.ndim != 1 or ratios.size == 0:
        raise ValueError(
            f"explained_variance_ratio: expected a non-empty 1-D array, got shape {ratios.shape}"
        )
    if not np.all(np.isfinite(ratios)) or np.any(ratios < 0):
        raise ValueError("explained_variance_ratio: expected finite, non-negative ratios")
    fraction = check_real(fraction, "fraction", 0, 1, exclusive_minimum=True)
    cumulative = np.cumsum(ratios)
    # A small tolerance so that ratios summing to exactly the target count as reaching it.
    reached = np.nonzero(cumulative >= fraction - 1e-12)[0]
    if reached.size == 0:
        raise ValueError(
            f"fraction: the given components capture only {cumulative[-1]:.4f} of the variance, "
            f"less than {fraction}"
        )
    return int(reached[0] + 1)


def _fit_neural_pca(data: xr.DataArray | np.ndarray, n_components: int | None) -> PCAFit:
    activity = as_neural_data(data, "data")
    if n_components is None:
        return fit_pca(stack_samples(activity))
    n_components = check_integer(n_components, "n_components", 1)
    if activity.sizes["unit"] < n_components:
        raise ValueError(
            f"data: expected at least n_components = {n_components} units, "
            f"got {activity.sizes['unit']}"
        )
    return fit_pca(stack_samples(activity), n_components)
