"""The P3 robot adaptation runs (outputs of `motorloop.train.adaptation.run_adaptation`, one per
seed): their check, the per-run table and its summary over seeds. Kept apart from :mod:`.robot`
(torch, MuJoCo) so that Figure 8 and the tables load without the simulator."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
import xarray as xr
from scipy import stats

__all__ = ["SUMMARY_COLUMNS", "check_adaptation", "check_runs", "mean_ci", "robot_summary",
           "robot_table"]

#: Per-run columns of :func:`robot_table` that :func:`robot_summary` averages over seeds
SUMMARY_COLUMNS = ("error_pre", "error_post_last", "trials_to_adapt", "mean_abs_roll_pre_deg",
                   "mean_abs_roll_post_deg", "lift_rate_post")


def check_adaptation(ds: xr.Dataset) -> None:
    """Raise ValueError unless ``ds`` is an output of `run_adaptation` (its variables and attrs)."""
    missing = {"model_error", "abs_roll_deg", "trials_to_adapt", "adapt_threshold"} - set(
        ds.data_vars)
    if missing:
        raise ValueError(f"adaptation dataset: missing variables {sorted(missing)}")
    absent = {"switch_trial", "adapt_window", "seed"} - set(ds.attrs)
    if absent:
        raise ValueError(f"adaptation dataset: attrs {sorted(absent)} are required")


def check_runs(runs: Sequence[xr.Dataset]) -> None:
    """Raise ValueError unless ``runs`` are adaptation runs of one design with distinct seeds."""
    if not runs:
        raise ValueError("adaptation runs: expected at least one run")
    for ds in runs:
        check_adaptation(ds)
    first = runs[0]
    seeds = [int(ds.attrs["seed"]) for ds in runs]
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"adaptation runs: seeds must be distinct, got {seeds}")
    for ds in runs[1:]:
        if (ds["arm"].values.tolist() != first["arm"].values.tolist()
                or ds.sizes["trial"] != first.sizes["trial"]
                or ds.sizes["step"] != first.sizes["step"]
                or ds.attrs["switch_trial"] != first.attrs["switch_trial"]):
            raise ValueError(f"adaptation runs: seed {ds.attrs['seed']} has another design "
                             f"(arms, trials, steps or switch) than seed {first.attrs['seed']}")


def mean_ci(values, confidence_level: float = 0.95):
    """Mean over axis 0 of the finite ``values`` and its Student-t confidence interval.

    Parameters
    ----------
    values : array-like, shape (n, ...)
        One entry per seed along axis 0; NaN entries are left out.
    confidence_level : float
        In (0, 1).

    Returns
    -------
    mean, low, high : ndarray or float, shape (...)
        NaN where no value is finite; low and high NaN where fewer than two are.
    n : ndarray or int, shape (...)
        Number of finite values.
    """
    if not 0.0 < confidence_level < 1.0:
        raise ValueError(f"confidence_level: expected a value in (0, 1), got {confidence_level}")
    x = np.asarray(values, dtype=float)
    finite = np.isfinite(x)
    n = finite.sum(0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(finite, x, 0.0).sum(0) / n
        sq = np.where(finite, (x - mean) ** 2, 0.0).sum(0)
        sem = np.sqrt(sq / (n - 1)) / np.sqrt(n)
        half = stats.t.ppf(0.5 + confidence_level / 2, np.maximum(n - 1, 1)) * sem
    half = np.where(n >= 2, half, np.nan)
    mean = np.where(n >= 1, mean, np.nan)
    if x.ndim == 1:
        return float(mean), float(mean - half), float(mean + half), int(n)
    return mean, mean - half, mean + half, n


def robot_table(runs: Sequence[xr.Dataset], priors: xr.Dataset | None = None) -> pd.DataFrame:
    """One row per run (seed) and arm: error before/after, trials to adapt, |roll|, lift rate.

    Parameters
    ----------
    runs : sequence of xarray.Dataset
        Outputs of `motorloop.train.adaptation.run_adaptation`, one per seed.
    priors : xarray.Dataset, optional
        Report of `train_prior_policies`; adds each prior's lift success rate as a column.

    Returns
    -------
    pandas.DataFrame
        Sorted by seed, then in the runs' arm order. ``adapted`` is False where the run never
        came back below its threshold (``trials_to_adapt`` NaN).
    """
    check_runs(runs)
    frames = []
    for ds in sorted(runs, key=lambda d: int(d.attrs["seed"])):
        frames.append(pd.DataFrame({
            "seed": int(ds.attrs["seed"]),
            "arm": [str(a) for a in ds["arm"].values],
            "error_pre": float(ds["error_pre"]),
            "adapt_threshold": float(ds["adapt_threshold"]),
            "error_post_last": ds["error_post_last"].values,
            "trials_to_adapt": ds["trials_to_adapt"].values,
            "adapted": np.isfinite(ds["trials_to_adapt"].values),
            "mean_abs_roll_pre_deg": float(ds["mean_abs_roll_pre_deg"]),
            "mean_abs_roll_post_deg": ds["mean_abs_roll_post_deg"].values,
            "lift_rate_post": ds["lift_rate_post"].values,
        }))
    table = pd.concat(frames, ignore_index=True)
    if priors is not None:
        for name, rate in zip(priors["prior"].values, priors["success_rate"].values):
            table[f"prior_success_{name}"] = float(rate)
    return table


def robot_summary(table: pd.DataFrame, confidence_level: float = 0.95) -> pd.DataFrame:
    """Per arm: the number of runs and of runs that adapted, and the mean and CI over seeds.

    Parameters
    ----------
    table : pandas.DataFrame
        From :func:`robot_table`.
    confidence_level : float
        Of the Student-t interval over seeds (NaN bounds with a single seed).

    Returns
    -------
    pandas.DataFrame
        One row per arm (the table's order): ``n_runs``, ``n_adapted``, ``n_not_adapted`` and,
        per column of :data:`SUMMARY_COLUMNS`, ``<column>_mean``, ``_ci_low``, ``_ci_high`` and
        ``_n`` (the runs it averages: trials to adapt averages the runs that adapted).
    """
    missing = {"arm", "seed", "adapted", *SUMMARY_COLUMNS} - set(table.columns)
    if missing:
        raise ValueError(f"robot table: missing columns {sorted(missing)}")
    rows = []
    for arm in pd.unique(table["arm"]):
        runs = table[table["arm"] == arm]
        row = {"arm": arm, "n_runs": len(runs), "n_adapted": int(runs["adapted"].sum()),
               "n_not_adapted": int((~runs["adapted"]).sum())}
        for column in SUMMARY_COLUMNS:
            mean, low, high, n = mean_ci(runs[column], confidence_level)
            row |= {f"{column}_mean": mean, f"{column}_ci_low": low,
                    f"{column}_ci_high": high, f"{column}_n": n}
        rows.append(row)
    out = pd.DataFrame(rows)
    out["confidence_level"] = confidence_level
    return out
