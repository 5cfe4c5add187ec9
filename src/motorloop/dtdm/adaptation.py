"""The P3 robot adaptation run (the output of `motorloop.train.adaptation.run_adaptation`): its
check and its table. Kept apart from :mod:`.robot` (torch, MuJoCo) so that Figure 8 and the
table load without the simulator."""

from __future__ import annotations

import pandas as pd
import xarray as xr

__all__ = ["check_adaptation", "robot_table"]


def check_adaptation(ds: xr.Dataset) -> None:
    """Raise ValueError unless ``ds`` is an output of `run_adaptation` (its variables and attrs)."""
    missing = {"model_error", "abs_roll_deg", "trials_to_adapt"} - set(ds.data_vars)
    if missing:
        raise ValueError(f"adaptation dataset: missing variables {sorted(missing)}")
    if "switch_trial" not in ds.attrs or "adapt_window" not in ds.attrs:
        raise ValueError("adaptation dataset: attrs switch_trial and adapt_window are required")


def robot_table(ds: xr.Dataset, priors: xr.Dataset | None = None) -> pd.DataFrame:
    """One row per arm: error before/after, trials to adapt, mean |roll| and lift rate after.

    Parameters
    ----------
    ds : xarray.Dataset
        Output of `motorloop.train.adaptation.run_adaptation`.
    priors : xarray.Dataset, optional
        Report of `train_prior_policies`; adds each prior's lift success rate as a column.

    Returns
    -------
    pandas.DataFrame
    """
    check_adaptation(ds)
    table = pd.DataFrame({
        "arm": [str(a) for a in ds["arm"].values],
        "error_pre": float(ds["error_pre"]),
        "error_post_last": ds["error_post_last"].values,
        "trials_to_adapt": ds["trials_to_adapt"].values,
        "mean_abs_roll_pre_deg": float(ds["mean_abs_roll_pre_deg"]),
        "mean_abs_roll_post_deg": ds["mean_abs_roll_post_deg"].values,
        "lift_rate_post": ds["lift_rate_post"].values,
        "seed": int(ds.attrs["seed"]),
    })
    if priors is not None:
        for name, rate in zip(priors["prior"].values, priors["success_rate"].values):
            table[f"prior_success_{name}"] = float(rate)
    return table
