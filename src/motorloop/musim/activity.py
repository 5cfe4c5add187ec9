"""The µSim RNN activity in the recordings' schema, and the recorded channels it is compared with.

A simulation (:func:`motorloop.train.musim_rollout.simulate`) steps through the recorded hand
paths one recorded time point per control step, so its activity sits on a prefix of the
recordings' time grid, condition by condition; every comparison with the recordings checks that
first (:func:`on_activity_grid`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import xarray as xr

from motorloop.envs.musim_targets import UNITS_TO_M
from motorloop.errors import InputError

__all__ = ["KINEMATICS", "activity_dataset", "check_finite", "on_activity_grid", "predictors"]

KINEMATICS = "hand_pos"       # the recorded field the controllers track


def activity_dataset(sim: xr.Dataset, recordings: xr.Dataset, speeds, splits,
                     env: dict) -> xr.Dataset:
    """A simulation in the recordings' schema: their conditions and time grid, ``rates``
    (condition, time, unit), ``hand_pos`` in the recordings' frame and units.

    Parameters
    ----------
    sim : xarray.Dataset
        The simulation (``hand``, ``target`` in m, ``rates``...).
    recordings : xarray.Dataset
        The recorded session whose paths it tracked (``hand_pos``).
    speeds, splits : sequence
        The task value and split of each condition.
    env : dict
        The ``musim.env`` block it ran with (``kinematics_units``, ``scale``).
    """
    rec = recordings[KINEMATICS].isel(time=slice(0, sim.sizes["time"]))
    # the env maps a recorded path p to centre + scale * (p - mid) m: the hand's error to the
    # target, divided by the metres per recorded unit, is its error to the recorded path
    error = (sim["hand"] - sim["target"]).values / (UNITS_TO_M[env["kinematics_units"]]
                                                    * env["scale"])
    ds = sim.assign_coords(time=rec["time"].values, condition=recordings["condition"].values)
    ds["hand_pos"] = (("condition", "time", f"{KINEMATICS}_channel"), rec.values + error,
                      {"units": recordings[KINEMATICS].attrs.get("units", "")})
    ds["speed_hz"] = ("condition", np.asarray(speeds, dtype=float), {"units": "Hz"})
    ds["split"] = ("condition", np.asarray(splits, dtype=str))
    ds["time"].attrs.update(recordings["time"].attrs)
    ds["time"].attrs["note"] = "recorded time of the target each step's hand is scored against"
    return ds


def check_finite(values: np.ndarray, path, field: str) -> None:
    """Raise an InputError naming the first NaN/inf entry of a (condition, time, ...) array."""
    bad = ~np.isfinite(values)
    if bad.any():
        condition, time = np.argwhere(bad)[0][:2]
        raise InputError(path, field, f"{int(bad.sum())} NaN/inf values, first at condition "
                         f"position {condition}, time index {time}")


def on_activity_grid(activity: xr.Dataset, other: xr.Dataset, paths,
                     blame: str = "activity") -> xr.Dataset:
    """``other`` (the recordings, or the open-loop RNN run on their grid) on the simulation's
    conditions and time points, a prefix of its grid (the simulation scores the hand against
    the recorded path step by step).

    A mismatch is an InputError naming the file at fault: the simulation (``blame`` =
    ``"activity"``: it must follow the recordings) or ``other`` (``"other"``).
    """
    activity_path, other_path = paths
    ours, theirs = activity["condition"].values, other["condition"].values
    n = activity.sizes["time"]
    grid = other["time"].values[:n]
    if blame == "activity":
        culprit, conditions = activity_path, (f"conditions {ours.tolist()}, the recordings "
                                              f"{other_path} have {theirs.tolist()}")
        times = (f"{n} time points that are not the first {n} of the recordings' time grid "
                 f"({other_path})")
    else:
        culprit, conditions = other_path, (f"conditions {theirs.tolist()}, the simulation "
                                           f"{activity_path} has {ours.tolist()}")
        times = (f"its time grid does not start with the {n} time points of the simulation "
                 f"{activity_path}")
    if ours.shape != theirs.shape or not np.array_equal(ours, theirs):
        raise InputError(culprit, "condition", conditions)
    if grid.size != n or not np.allclose(activity["time"].values, grid, rtol=0, atol=1e-9):
        raise InputError(culprit, "time", times)
    return other.isel(time=slice(0, n))


def predictors(recordings: xr.Dataset, fields: Sequence[str], path) -> xr.DataArray:
    """Recorded channels (e.g. EMG, hand position and velocity) side by side as ``unit``s."""
    parts = []
    for field in fields:
        if field not in recordings or recordings[field].dims[:2] != ("condition", "time") or (
                recordings[field].ndim != 3):
            raise InputError(path, field, "need a (condition, time, channel) variable for the "
                             "baseline (musim.analysis.baselines)")
        check_finite(recordings[field].values, path, field)
        parts.append(recordings[field].values)
    values = np.concatenate(parts, axis=2)
    return xr.DataArray(values, dims=("condition", "time", "unit"),
                        coords={"condition": recordings["condition"].values})
