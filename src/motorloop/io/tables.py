"""Readers of the tidy P3 tables: FIR betas and lift kinematics, into validated xarray."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from motorloop.errors import InputError

BETA_COLUMNS = ("subject", "run", "condition", "fir_bin", "roi", "beta")
BETA_DIMS = ("subject", "run", "condition", "fir_bin", "roi")
LIFT_TRIAL_COLUMNS = ("subject", "run", "block", "trial", "trial_in_block", "weight_side", "grasp")
LIFT_COLUMNS = (*LIFT_TRIAL_COLUMNS, "time", "height_mm", "roll_deg")


def _read_table(path: str | os.PathLike, columns: tuple[str, ...]) -> pd.DataFrame:
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "file", "not found")
    sep = "," if path.suffix.lower() == ".csv" else "\t"
    try:
        frame = pd.read_csv(path, sep=sep)
    except Exception as exc:  # pandas raises several parser errors
        raise InputError(path, "file", f"not a readable table ({exc})") from exc
    for column in columns:
        if column not in frame.columns:
            raise InputError(path, f"column '{column}'",
                             f"missing (have: {', '.join(map(str, frame.columns))})")
    return frame


def _check_finite(path, frame: pd.DataFrame, value: str, keys: tuple[str, ...]) -> None:
    values = pd.to_numeric(frame[value], errors="coerce").to_numpy(dtype=float)
    bad = ~np.isfinite(values)
    if bad.any():
        row = frame.loc[bad].iloc[0]
        where = ", ".join(f"{k}={row[k]}" for k in keys)
        raise InputError(path, f"column '{value}'",
                         f"{bad.sum()} NaN, infinite or non-numeric values (first at {where}, "
                         f"line {int(np.flatnonzero(bad)[0]) + 2})")


def read_beta_table(path: str | os.PathLike) -> xr.DataArray:
    """Read a tidy beta table into a complete (subject, run, condition, fir_bin, roi) array.

    Raises
    ------
    InputError
        For a missing column, NaN/infinite betas, duplicated rows, or an incomplete design
        (e.g. an ROI missing in one run), naming the file and what is missing.
    """
    frame = _read_table(path, BETA_COLUMNS)
    _check_finite(path, frame, "beta", BETA_DIMS)
    frame["beta"] = frame["beta"].astype(float)
    duplicated = frame.duplicated(list(BETA_DIMS))
    if duplicated.any():
        row = frame.loc[duplicated].iloc[0]
        key = ", ".join(f"{k}={row[k]}" for k in BETA_DIMS)
        raise InputError(path, "rows", f"duplicated key {key}")
    series = frame.set_index(list(BETA_DIMS))["beta"]
    full = series.to_xarray()
    if full.isnull().any():
        missing = full.where(full.isnull(), drop=True)
        first = {d: missing[d].values[0] for d in BETA_DIMS}
        raise InputError(path, "rows", f"{int(full.isnull().sum())} design cells missing, "
                         "first " + ", ".join(f"{k}={v}" for k, v in first.items()))
    full.name = "beta"
    full.attrs.update(source=str(path), units="a.u.")
    return full.transpose(*BETA_DIMS)


def read_lift_table(path: str | os.PathLike, min_samples: int) -> xr.Dataset:
    """Read tidy lift kinematics into (trial, sample) traces padded with NaN.

    Parameters
    ----------
    path
        TSV/CSV with the columns of ``LIFT_COLUMNS``.
    min_samples
        Shortest trace the downstream filter can handle; shorter traces are an error.
    """
    frame = _read_table(path, LIFT_COLUMNS)
    for column in ("time", "height_mm", "roll_deg"):
        _check_finite(path, frame, column, ("subject", "run", "trial"))
    groups = frame.groupby(["subject", "run", "trial"], sort=True)
    n = groups.size()
    short = n[n < min_samples]
    if len(short):
        (subject, run, trial), count = short.index[0], short.iloc[0]
        raise InputError(path, f"trace subject={subject}, run={run}, trial={trial}",
                         f"{count} samples, the filter needs at least {min_samples}")
    width = int(n.max())
    traces = {c: np.full((len(n), width), np.nan) for c in ("time", "height_mm", "roll_deg")}
    meta = {c: [] for c in LIFT_TRIAL_COLUMNS}
    for i, (_, group) in enumerate(groups):
        group = group.sort_values("time")
        if not np.all(np.diff(group["time"].to_numpy()) > 0):
            row = group.iloc[0]
            raise InputError(path, f"trace subject={row.subject}, run={row.run}, "
                             f"trial={row.trial}", "time is not strictly increasing")
        for column in traces:
            traces[column][i, : len(group)] = group[column].to_numpy(dtype=float)
        for column in LIFT_TRIAL_COLUMNS:
            meta[column].append(group[column].iloc[0])
    ds = xr.Dataset(
        {name: (("trial", "sample"), values) for name, values in traces.items()}
        # the table's ``trial`` column becomes ``trial_number``: ``trial`` is the dim
        | {("trial_number" if name == "trial" else name): ("trial", np.asarray(values))
           for name, values in meta.items()}
        | {"n_samples": ("trial", n.to_numpy())},
        coords={"trial": np.arange(len(n))},
    )
    ds["time"].attrs["units"] = "s"
    ds["height_mm"].attrs["units"] = "mm"
    ds["roll_deg"].attrs["units"] = "deg"
    ds.attrs["source"] = str(path)
    return ds
