"""Read NWB sessions in the Neural Latents Benchmark layout into a validated ``xarray.Dataset``.

The dataset keeps spikes as flat arrays (``spike_time``, ``spike_unit`` along ``spike``) so that a
session of any length fits in memory, the trial table along ``trial`` (ragged columns padded with
NaN along ``<column>_item``), and every ``/processing/behavior`` time series along its own time dim.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from motorloop.errors import InputError


def read_nwb_session(path: str | os.PathLike, required_columns: Iterable[str] = ()) -> xr.Dataset:
    """Read one NWB session.

    Parameters
    ----------
    path
        NWB (HDF5) file with ``/units`` and ``/intervals/trials``.
    required_columns
        Trial columns the caller needs (alignment event, condition label); each must exist.

    Returns
    -------
    xarray.Dataset
        ``spike_time``/``spike_unit`` (spike), trial columns (trial, ...), ``unit_id`` (unit),
        behaviour series (``<name>_time``, ``<name>_channel``); attrs ``source`` and
        ``duration_s``.

    Raises
    ------
    InputError
        Naming the file and the field when the layout is not as expected.
    """
    from pynwb import NWBHDF5IO  # imported here: pynwb's import is slow and only readers need it

    path = Path(path)
    if not path.is_file():
        raise InputError(path, "file", "not found")
    try:
        io = NWBHDF5IO(path, "r")
        nwb = io.read()
    except Exception as exc:  # pynwb/h5py raise many types for non-NWB files
        raise InputError(path, "file", f"not a readable NWB file ({exc})") from exc
    with io:
        spikes, unit_ids, duration = _read_units(nwb, path)
        trials = _read_trials(nwb, path, required_columns)
        behavior = _read_behavior(nwb)
    ds = xr.merge([spikes, trials, behavior], compat="no_conflicts", join="outer")
    ds = ds.assign_coords(unit=np.arange(unit_ids.size))
    ds["unit_id"] = ("unit", unit_ids)
    end = float(trials["stop_time"].max()) if trials.sizes["trial"] else 0.0
    ds.attrs.update(source=str(path), duration_s=max(duration, end))
    return ds


def _read_units(nwb, path: Path):
    if nwb.units is None or "spike_times" not in nwb.units.colnames:
        raise InputError(path, "/units", "missing (expected a Units table with spike_times)")
    index = nwb.units["spike_times"]
    flat = np.asarray(index.target.data[:], dtype=float)
    ends = np.asarray(index.data[:], dtype=np.int64)
    ids = np.asarray(nwb.units.id.data[:])
    starts = np.concatenate([[0], ends[:-1]])
    counts = ends - starts
    unit_of_spike = np.repeat(np.arange(ids.size), counts)
    if flat.size:
        if not np.all(np.isfinite(flat)):
            bad = ids[unit_of_spike[~np.isfinite(flat)][0]]
            raise InputError(path, f"/units/spike_times (unit {bad})", "contains NaN or inf")
        if np.any(flat < 0):
            bad = ids[unit_of_spike[flat < 0][0]]
            raise InputError(path, f"/units/spike_times (unit {bad})", "negative spike times")
        unsorted = np.flatnonzero(np.diff(flat) < 0)
        same_unit = unit_of_spike[unsorted] == unit_of_spike[unsorted + 1]
        if np.any(same_unit):
            bad = ids[unit_of_spike[unsorted[same_unit][0]]]
            raise InputError(path, f"/units/spike_times (unit {bad})", "not sorted ascending")
    duration = float(flat.max()) if flat.size else 0.0
    if "obs_intervals" in nwb.units.colnames:
        intervals = np.asarray(nwb.units["obs_intervals"].target.data[:], dtype=float)
        if intervals.size:
            duration = max(duration, float(np.nanmax(intervals)))
    spikes = xr.Dataset({"spike_time": ("spike", flat), "spike_unit": ("spike", unit_of_spike)})
    spikes["spike_time"].attrs["units"] = "s"
    return spikes, ids, duration


def _read_trials(nwb, path: Path, required_columns: Iterable[str]) -> xr.Dataset:
    if nwb.trials is None:
        raise InputError(path, "/intervals/trials", "missing (expected a trials table)")
    frame = nwb.trials.to_dataframe()
    for column in required_columns:
        if column not in frame.columns:
            raise InputError(path, f"/intervals/trials/{column}",
                             f"column missing (have: {', '.join(frame.columns)})")
    data = {}
    for column in frame.columns:
        values = frame[column].to_list()
        if values and isinstance(values[0], (list, np.ndarray)):
            data.update(_pad_ragged(column, values))
        elif frame[column].dtype == object:
            data[column] = ("trial", np.asarray([str(v) for v in values]))
        else:
            data[column] = ("trial", frame[column].to_numpy())
    return xr.Dataset(data, coords={"trial": frame.index.to_numpy()})


def _pad_ragged(column: str, values: list) -> dict:
    """Ragged rows (items of equal trailing shape) -> NaN-padded (trial, item, ...) + counts."""
    arrays = [np.asarray(v, dtype=float) for v in values]
    width = max(a.shape[0] for a in arrays)
    tail = next((a.shape[1:] for a in arrays if a.size), ())
    padded = np.full((len(arrays), width, *tail), np.nan)
    for i, a in enumerate(arrays):
        padded[i, : a.shape[0]] = a
    dims = ("trial", f"{column}_item", *(f"{column}_dim{k}" for k in range(len(tail))))
    return {column: (dims, padded), f"{column}_count": ("trial", [a.shape[0] for a in arrays])}


def _read_behavior(nwb) -> xr.Dataset:
    if "behavior" not in nwb.processing:
        return xr.Dataset()
    out = {}
    for name, series in nwb.processing["behavior"].data_interfaces.items():
        if not hasattr(series, "data"):
            continue
        data = np.asarray(series.data[:], dtype=float)
        data = data.reshape(data.shape[0], -1)
        times = (np.asarray(series.timestamps[:]) if series.timestamps is not None
                 else series.starting_time + np.arange(data.shape[0]) / series.rate)
        out[name] = xr.DataArray(
            data, dims=(f"{name}_time", f"{name}_channel"),
            coords={f"{name}_time": times}, attrs={"units": series.unit},
        )
    return xr.Dataset(out)


def trial_table(ds: xr.Dataset) -> pd.DataFrame:
    """The scalar trial columns of a session dataset as a DataFrame (for logging and checks)."""
    scalar = [name for name, var in ds.data_vars.items() if var.dims == ("trial",)]
    return ds[scalar].to_dataframe()
