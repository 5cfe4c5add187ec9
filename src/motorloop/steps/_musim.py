"""What the P2 step modules share: reading the preprocessed cycling session, building µSim
environments on its hand paths, the SAC settings of a config block, and putting a simulation on
the recordings' grid (``steps.musim`` and its companions import these; none is a step)."""

from __future__ import annotations

import numpy as np
import xarray as xr

from motorloop.errors import InputError
from motorloop.io.artifacts import read_artifact

KINEMATICS = "hand_pos"       # the recorded field the controllers track


def read_recordings(path) -> xr.Dataset:
    """The preprocessed cycling session: hand paths (condition, time, channel) on a regular grid."""
    ds = read_artifact(path, dims={KINEMATICS: ("condition", "time", f"{KINEMATICS}_channel")})
    regular_time_step(ds, path)
    return ds


def regular_time_step(ds: xr.Dataset, path) -> float:
    """The time step of ``ds`` (s), which must be regular."""
    steps = np.diff(ds["time"].values)
    if steps.size == 0 or not np.allclose(steps, steps[0]) or not steps[0] > 0:
        raise InputError(path, "time", "need at least 2 equally spaced, increasing time points")
    return float(steps[0])


def read_unit_rates(path) -> xr.Dataset:
    """The session's recorded neurons, ``rates`` (condition, time, unit)."""
    return read_artifact(path, dims={"rates": ("condition", "time", "unit")})


def condition_speeds(recordings: xr.Dataset, params, path) -> np.ndarray:
    speeds = np.asarray(params["speeds_hz"], dtype=float)
    if speeds.shape != (recordings.sizes["condition"],):
        raise InputError(path, "condition", f"{recordings.sizes['condition']} conditions, the "
                         f"config gives {speeds.size} speeds (musim.task.speeds_hz)")
    return speeds


def _env_block(env: dict) -> dict:
    """``musim.env`` without the training-only termination rule."""
    return {k: v for k, v in env.items() if k != "terminate_distance"}


def recorded_env(recordings: xr.Dataset, speeds: np.ndarray, env: dict, path):
    """Every recorded speed in one environment, the speed as its task scalar."""
    from motorloop.envs.musim import MuSimEnv

    dt_ms = float(recordings["time"].values[1] - recordings["time"].values[0]) * 1000.0
    try:
        return MuSimEnv(recordings[KINEMATICS].values, _env_block(env), task_values=speeds,
                        kinematics_source=str(path), kinematics_field=KINEMATICS,
                        kinematics_dt_ms=dt_ms)
    except InputError:
        raise
    except ValueError as exc:
        raise InputError("config", "musim.env", str(exc)) from exc


def subset_env(full, conditions, speeds, env: dict, terminate_distance=None):
    """The conditions of ``full`` in an environment of their own, at the same targets."""
    from motorloop.envs.musim import MuSimEnv

    axes = list(full.targets.axes)
    paths = [full.targets.positions[c][:, axes] for c in conditions]
    stacked = np.concatenate(paths)
    # the paths are in m in the model already: centre = their midpoint maps them onto themselves
    mid = 0.5 * (stacked.min(axis=0) + stacked.max(axis=0))
    return MuSimEnv(paths, _env_block(env), task_values=speeds[list(conditions)],
                    kinematics_units="m", scale=1.0, kinematics_dt_ms=None,
                    centre=tuple(mid.tolist()), terminate_distance=terminate_distance)


def sac_settings(sac: dict):
    from motorloop.train.sac import SACSettings

    try:
        return SACSettings.from_mapping(sac)
    except InputError:
        raise
    except ValueError as exc:
        raise InputError("config", "musim.sac", str(exc)) from exc


def untrained_policy(env, settings):
    """The policy of a fresh agent of ``settings`` (same seed: the trained run's start)."""
    from motorloop.train.sac import SACAgent

    space = env.action_space
    return SACAgent(env.observation_space.shape[0], space.shape[0], space.low, space.high,
                    settings).policy


def activity_dataset(sim: xr.Dataset, recordings: xr.Dataset, speeds, splits, env: dict) -> xr.Dataset:
    """A simulation in the recordings' schema: their conditions and time grid, ``rates``
    (condition, time, unit), ``hand_pos`` in the recordings' frame and units."""
    from motorloop.envs.musim_targets import UNITS_TO_M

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
    conditions and time points, a prefix of its grid (:func:`simulate_musim` scores the hand
    against the recorded path step by step).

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


def predictors(recordings: xr.Dataset, fields, path) -> xr.DataArray:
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
