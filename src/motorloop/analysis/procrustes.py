"""Procrustes disparity between two populations' activity (P2 §3.17), via scipy."""

from __future__ import annotations

import numpy as np
import scipy.spatial
import xarray as xr

from motorloop.validation import (
    as_neural_data,
    check_at_least,
    check_choice,
    check_same_samples,
    stack_samples,
)
from motorloop.analysis.pca import fit_pca

EQUALISE_METHODS = ("auto", "pca", "zero")


def procrustes_disparity(
    reference: xr.DataArray | np.ndarray,
    other: xr.DataArray | np.ndarray,
    equalise: str = "auto",
) -> xr.Dataset:
    """Procrustes disparity per condition after bringing both datasets to one unit count.

    For each condition, the ``(time, unit)`` matrices are compared with
    ``scipy.spatial.procrustes``: both are centred and scaled to unit Frobenius norm, ``other`` is
    optimally rotated, reflected and scaled onto ``reference``, and the disparity is the remaining
    sum of squared differences (0 = same shape up to those transforms, at most 1).

    Parameters
    ----------
    reference : xarray.DataArray or numpy.ndarray
        Activity with dims ``("condition", "time", "unit")``, e.g. the recording.
    other : xarray.DataArray or numpy.ndarray
        Activity with the same condition and time counts (paired by position), e.g. a network.
    equalise : {"auto", "pca", "zero"}
        How unequal unit counts are made equal. ``"pca"``: the dataset with more units is reduced
        to the other's count by PCA (fitted over all its conditions and times); ``"zero"``: the
        dataset with fewer units gets zero columns appended; ``"auto"`` (P2's rule): only
        ``other`` is changed, by PCA when it has more units and by zero columns when it has fewer.

    Returns
    -------
    xarray.Dataset
        ``disparity`` (condition), ``mean_disparity`` and ``disparity_pooled`` (all conditions
        stacked into one matrix); attrs record the method and the common unit count.
    """
    reference_data = as_neural_data(reference, "reference")
    other_data = as_neural_data(other, "other")
    check_same_samples(reference_data, other_data, "reference", "other")
    equalise = check_choice(equalise, EQUALISE_METHODS, "equalise")
    check_at_least(reference_data.sizes["time"], 2, "time points per condition", "reference")
    reference_values, other_values = _equalise_units(reference_data, other_data, equalise)
    _check_not_constant(reference_values, "reference")
    _check_not_constant(other_values, "other")

    disparity = np.array(
        [_disparity(ref, oth) for ref, oth in zip(reference_values, other_values, strict=True)]
    )
    n_units = reference_values.shape[2]
    pooled = _disparity(reference_values.reshape(-1, n_units), other_values.reshape(-1, n_units))
    return xr.Dataset(
        {
            "disparity": ("condition", disparity),
            "mean_disparity": ((), float(disparity.mean())),
            "disparity_pooled": ((), pooled),
        },
        coords={"condition": reference_data["condition"]},
        attrs={
            "analysis": "procrustes",
            "equalise": equalise,
            "n_units": n_units,
            "n_units_reference": reference_data.sizes["unit"],
            "n_units_other": other_data.sizes["unit"],
        },
    )


def _equalise_units(
    reference: xr.DataArray, other: xr.DataArray, method: str
) -> tuple[np.ndarray, np.ndarray]:
    n_reference, n_other = reference.sizes["unit"], other.sizes["unit"]
    if n_reference == n_other:
        return reference.values, other.values
    if method == "auto":
        if n_other > n_reference:
            return reference.values, _reduce_by_pca(other, n_reference, "other")
        return reference.values, _pad_with_zeros(other.values, n_reference)
    if method == "pca":
        if n_other > n_reference:
            return reference.values, _reduce_by_pca(other, n_reference, "other")
        return _reduce_by_pca(reference, n_other, "reference"), other.values
    if n_other < n_reference:
        return reference.values, _pad_with_zeros(other.values, n_reference)
    return _pad_with_zeros(reference.values, n_other), other.values


def _reduce_by_pca(data: xr.DataArray, n_units: int, name: str) -> np.ndarray:
    n_samples = data.sizes["condition"] * data.sizes["time"]
    check_at_least(n_samples, n_units, f"samples (condition x time) for a PCA to {n_units} units",
                   name)
    scores = fit_pca(stack_samples(data), n_units).scores
    return scores.reshape(data.sizes["condition"], data.sizes["time"], n_units)


def _pad_with_zeros(values: np.ndarray, n_units: int) -> np.ndarray:
    padding = np.zeros(values.shape[:2] + (n_units - values.shape[2],))
    return np.concatenate([values, padding], axis=2)


def _check_not_constant(values: np.ndarray, name: str) -> None:
    for index, matrix in enumerate(values):
        if np.all(matrix == matrix[0]):
            raise ValueError(
                f"{name}: condition at position {index} is constant over time; "
                "Procrustes needs at least two distinct states"
            )


def _disparity(reference: np.ndarray, other: np.ndarray) -> float:
    return float(scipy.spatial.procrustes(reference, other)[2])
