"""The P2 delay experiment (§2.6): with its feedback ``delay_ms`` old, how well does the µSim RNN
represent the present state?

Ridge regression from the RNN activity at step t to the undelayed observation s_t and to the
delayed one s_{t - Δ} it received, each speed predicted from the others, next to the
controller's kinematic MSE and that of the hand held still at its start.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import xarray as xr

from motorloop.analysis.lra import ridge_lra
from motorloop.errors import InputError
from motorloop.musim.activity import check_finite
from motorloop.musim.cycling import seen_unseen_groups
from motorloop.train.musim_rollout import hold_still_mse, kinematic_mse

__all__ = ["delay_table"]

_NEURAL = ("condition", "time", "unit")


def _standardised(state: np.ndarray, path) -> tuple[np.ndarray, np.ndarray]:
    """The state's features that vary, each scaled to unit variance (so that every feature
    weighs the same in the variance-weighted R²), and which features those are."""
    flat = state.reshape(-1, state.shape[-1])
    sd = flat.std(0)
    keep = sd > 0
    if not keep.any():
        raise InputError(path, "state", "no feature of the observation varies")
    return (state[..., keep] - flat[:, keep].mean(0)) / sd[keep], keep


def delay_table(activity: dict[str, xr.Dataset], delay_steps: dict[str, int], paths: dict,
                ridge_alpha: float) -> pd.DataFrame:
    """Kinematic MSE (beside holding still) and the R² of the present and the delayed state
    from the RNN, per controller and split.

    Parameters
    ----------
    activity : dict of str to xarray.Dataset
        Simulations in the recordings' schema (``rates``, ``state``, ``hand``, ``target``,
        ``hand_start``, ``split``).
    delay_steps : dict of str to int
        Each controller's feedback delay in control steps.
    paths : dict of str to path
        Named in errors.
    ridge_alpha : float
    """
    rows = []
    for name, ds in activity.items():
        rates = ds["rates"].values
        check_finite(rates, paths[name], "rates")
        check_finite(ds["state"].values, paths[name], "state")
        state, _ = _standardised(ds["state"].values, paths[name])
        lag = delay_steps[name]
        # what the RNN received: s_{t - lag}, the start state before the first lag steps
        received = np.concatenate([np.repeat(state[:, :1], lag, axis=1),
                                   state[:, : state.shape[1] - lag]], axis=1)
        source = xr.DataArray(rates, dims=_NEURAL)
        scores = {}
        for key, target in (("r2_present_state", state), ("r2_received_state", received)):
            prediction = ridge_lra(source, xr.DataArray(target, dims=_NEURAL),
                                   "leave_one_condition_out", ridge_alpha)["prediction"].values
            scores[key] = (prediction, target)
        mse, still = kinematic_mse(ds).values, hold_still_mse(ds).values
        for split, index in seen_unseen_groups(ds["split"].values.astype(str)):
            if index.size == 0:
                continue
            row = {"controller": name, "delay_ms": float(ds.attrs["delay_ms"]),
                   "delay_steps": lag, "split": split, "kinematic_mse": float(mse[index].mean()),
                   "hold_still_mse": float(still[index].mean())}
            for key, (prediction, target) in scores.items():
                # variance-weighted over standardised features = their mean R² on the pool
                e = ((prediction[index] - target[index]) ** 2).sum()
                t = ((target[index] - target[index].reshape(-1, target.shape[-1]).mean(0)) ** 2
                     ).sum()
                row[key] = float(1.0 - e / t)
            rows.append(row)
    return pd.DataFrame(rows)
