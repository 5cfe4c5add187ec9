"""Step of the P2 open-loop baseline: the goal-driven RNN that turns the speed scalar into the
recorded EMG (P2 §2.2, baseline 1), trained on the training speeds and run on every speed.

Its rates are written in the schema of the µSim activity (condition, time, unit, with
``speed_hz`` and ``split``) so that ``compare_musim`` scores them against the recorded neurons
like the µSim RNN's.
"""

from __future__ import annotations

import logging

import numpy as np
import xarray as xr

from motorloop.errors import InputError
from motorloop.io.artifacts import read_artifact, write_artifact
from motorloop.musim.activity import check_finite
from motorloop.steps._common import attrs_for
from motorloop.steps._musim import regular_time_step

__all__ = ["simulate_untrained_openloop", "train_openloop"]  # the steps, one per rule

log = logging.getLogger("motorloop")

_EMG = "emg"


def _emg_recordings(path) -> xr.Dataset:
    """The preprocessed cycling session, with finite EMG (condition, time, channel)."""
    ds = read_artifact(path)
    if _EMG not in ds or ds[_EMG].ndim != 3 or ds[_EMG].dims[:2] != ("condition", "time"):
        raise InputError(path, _EMG, "need a (condition, time, channel) variable: the EMG the "
                         "open-loop RNN learns to produce")
    check_finite(ds[_EMG].values, path, _EMG)
    return ds


def _activity(recordings: xr.Dataset, emg: np.ndarray, rates: np.ndarray, r2: np.ndarray,
              speeds, splits) -> xr.Dataset:
    """The network's rates and EMG on the recordings' conditions and time grid."""
    ds = xr.Dataset(
        {"rates": (("condition", "time", "unit"), rates),
         "emg": (("condition", "time", f"{_EMG}_channel"), emg,
                 {"units": recordings[_EMG].attrs.get("units", "")}),
         "emg_r2": ("condition", r2, {"description": "R² of the network's EMG against the "
                                      "recorded EMG, variance-weighted over channels"}),
         "speed_hz": ("condition", np.asarray(speeds, dtype=float), {"units": "Hz"}),
         "split": ("condition", np.asarray(splits, dtype=str))},
        coords={"condition": recordings["condition"].values, "time": recordings["time"].values,
                "unit": np.arange(rates.shape[2])})
    ds["time"].attrs.update(recordings["time"].attrs)
    return ds


def train_openloop(inputs, outputs, params):
    """Fit the open-loop RNN (speed -> EMG) on the training speeds; its rates and EMG on every
    recorded speed, with the EMG fit (R²) per speed."""
    from motorloop.musim.cycling import SPLITS
    from motorloop.train.openloop import fit_openloop, save_openloop

    recordings, dt_s, speeds, splits, settings = _openloop_setting(inputs, params)
    emg = recordings[_EMG].values
    model, curves = fit_openloop(speeds, emg, splits, dt_s, settings, SPLITS)
    ds = _run(model, recordings, speeds, splits, "openloop", params)
    save_openloop(outputs.model, model, settings, curves,
                  {"session": params["session"], "speeds_hz": speeds.tolist(),
                   "splits": list(splits), "emg_r2": ds["emg_r2"].values.tolist()})
    write_artifact(ds, outputs.activity, attrs_for("train_openloop", params, inputs))
    _log_fit(ds, speeds, splits)


def simulate_untrained_openloop(inputs, outputs, params):
    """The open-loop RNN with its initial weights (``musim.openloop.seed``) on every recorded
    speed: the untrained network of its architecture (``results/cross_paradigm``)."""
    from motorloop.train.openloop import new_openloop

    recordings, dt_s, speeds, splits, settings = _openloop_setting(inputs, params)
    model = new_openloop(settings, recordings[_EMG].shape[2], dt_s)
    ds = _run(model, recordings, speeds, splits, "openloop_untrained", params)
    write_artifact(ds, outputs[0], attrs_for("simulate_untrained_openloop", params, inputs))
    _log_fit(ds, speeds, splits)


def _openloop_setting(inputs, params):
    """The EMG recordings, their time step, speeds and splits, and the network's settings."""
    from motorloop.musim.cycling import condition_speeds, speed_splits
    from motorloop.train.openloop import OpenLoopSettings

    recordings = _emg_recordings(inputs.recordings)
    dt_s = regular_time_step(recordings, inputs.recordings)
    speeds = condition_speeds(recordings, params["task"], inputs.recordings)
    splits = speed_splits(speeds, params["task"]["train_speeds"])
    settings = OpenLoopSettings.from_mapping(params["openloop"])
    try:
        settings.alpha(dt_s)
    except ValueError as exc:  # tau shorter than the recordings' bin
        raise InputError("config", "musim.openloop.tau_ms", str(exc)) from exc
    return recordings, dt_s, speeds, splits, settings


def _run(model, recordings, speeds, splits, name: str, params) -> xr.Dataset:
    """The network on every speed, with its EMG fit, in the µSim activity schema."""
    from motorloop.train.openloop import emg_r2, run_openloop

    emg = recordings[_EMG].values
    predicted, rates = run_openloop(model, speeds, emg.shape[1])
    ds = _activity(recordings, predicted, rates, emg_r2(predicted, emg), speeds, splits)
    ds.attrs.update(model=name, session=name, subject="model", task="cycling",
                    recordings=params["session"])
    return ds


def _log_fit(ds: xr.Dataset, speeds, splits) -> None:
    from motorloop.musim.cycling import SPLITS

    r2 = ds["emg_r2"].values
    log.info("EMG R² per speed %s", {f"{s:g} Hz ({split})": round(float(v), 4)
                                    for s, split, v in zip(speeds, splits, r2)})
    for split in [s for s in SPLITS if s in splits]:
        log.info("EMG R² %s speeds: %.4f", split, float(r2[np.asarray(splits) == split].mean()))
