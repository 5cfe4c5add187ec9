"""Ridge linear regression analysis (LRA, P2 §3.16): predict each recorded unit from a model."""

from __future__ import annotations

import numpy as np
import xarray as xr
from sklearn.linear_model import Ridge

from motorloop.validation import (
    as_neural_data,
    check_at_least,
    check_choice,
    check_positive_real,
    check_same_samples,
    r2_per_column,
    stack_samples,
)

LRA_MODES = ("leave_one_condition_out", "per_condition")


def ridge_lra(
    source: xr.DataArray | np.ndarray,
    target: xr.DataArray | np.ndarray,
    mode: str = "leave_one_condition_out",
    alpha: float = 5e-2,
) -> xr.Dataset:
    """Ridge regression from ``source`` activity to every unit of ``target``, scored by R².

    Parameters
    ----------
    source : xarray.DataArray or numpy.ndarray
        Predictor activity (e.g. network units), dims ``("condition", "time", "unit")``.
    target : xarray.DataArray or numpy.ndarray
        Recorded activity to predict, same condition and time counts (paired by position).
    mode : {"leave_one_condition_out", "per_condition"}
        ``"leave_one_condition_out"`` (P2 cycling): each condition is predicted by a model fitted
        on all the other conditions concatenated over time. ``"per_condition"`` (P2 reaching):
        a model is fitted on each condition and scored on that same condition.
    alpha : float
        Ridge penalty (scikit-learn ``Ridge``, with intercept); 5e-2 in P2.

    Returns
    -------
    xarray.Dataset
        ``prediction`` (condition, time, unit); ``r2`` (condition): variance-weighted R² over
        units within each condition; ``r2_per_neuron`` (condition, unit); ``r2_pooled`` and
        ``r2_per_neuron_pooled`` (unit): the same over all conditions stacked. A unit with no
        variance gets NaN and weight zero.
    """
    source_data = as_neural_data(source, "source")
    target_data = as_neural_data(target, "target")
    check_same_samples(source_data, target_data, "source", "target")
    mode = check_choice(mode, LRA_MODES, "mode")
    alpha = check_positive_real(alpha, "alpha")
    check_at_least(source_data.sizes["time"], 2, "time points per condition", "source")
    if mode == "leave_one_condition_out":
        check_at_least(source_data.sizes["condition"], 2, "conditions to leave one out", "source")
        prediction = _predict_held_out(source_data.values, target_data.values, alpha)
    else:
        prediction = _predict_within(source_data.values, target_data.values, alpha)

    per_condition = [r2_per_column(actual, predicted)
                     for actual, predicted in zip(target_data.values, prediction, strict=True)]
    per_neuron_pooled, pooled = r2_per_column(
        stack_samples(target_data), prediction.reshape(-1, target_data.sizes["unit"])
    )
    return xr.Dataset(
        {
            "prediction": (("condition", "time", "unit"), prediction),
            "r2": ("condition", np.array([weighted for _, weighted in per_condition])),
            "r2_per_neuron": (("condition", "unit"), np.stack([per for per, _ in per_condition])),
            "r2_pooled": ((), pooled),
            "r2_per_neuron_pooled": ("unit", per_neuron_pooled),
        },
        coords={
            "condition": target_data["condition"],
            "time": target_data["time"],
            "unit": target_data["unit"],
        },
        attrs={"analysis": "ridge_lra", "mode": mode, "alpha": alpha},
    )


def _predict_held_out(source: np.ndarray, target: np.ndarray, alpha: float) -> np.ndarray:
    prediction = np.empty_like(target)
    conditions = np.arange(source.shape[0])
    for held_out in conditions:
        train = conditions != held_out
        model = _fit(source[train], target[train], alpha)
        prediction[held_out] = model.predict(source[held_out])
    return prediction


def _predict_within(source: np.ndarray, target: np.ndarray, alpha: float) -> np.ndarray:
    prediction = np.empty_like(target)
    for index in range(source.shape[0]):
        model = _fit(source[index : index + 1], target[index : index + 1], alpha)
        prediction[index] = model.predict(source[index])
    return prediction


def _fit(source: np.ndarray, target: np.ndarray, alpha: float) -> Ridge:
    """Fit one ridge model on ``(condition, time, unit)`` blocks concatenated over time."""
    n_in, n_out = source.shape[2], target.shape[2]
    return Ridge(alpha=alpha).fit(source.reshape(-1, n_in), target.reshape(-1, n_out))
