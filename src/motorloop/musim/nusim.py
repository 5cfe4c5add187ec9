"""ηµSim (P2 §2.3, §3.13, Fig. 3): µSim with a subset of its RNN units tied to the recorded
neurons, and its fit to them.

ηµSim's constrained units *are* its prediction of the recorded neurons (mapped back from [0, 1]
to the recorded units); µSim and the recorded EMG predict them only through ridge regression
fitted on the other speeds (LRA). All three are scored by the same per-neuron R² and by the
Procrustes disparity of the samples pooled over the split's speeds, on the training speeds
(seen) and the test speeds (unseen).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
import xarray as xr
from scipy.spatial import procrustes

from motorloop.analysis.lra import ridge_lra
from motorloop.errors import InputError
from motorloop.musim.activity import check_finite, predictors
from motorloop.musim.cycling import seen_unseen_groups, speed_splits
from motorloop.train.sac import Recordings
from motorloop.validation import r2_per_column

__all__ = ["nusim_fit", "nusim_fit_table", "nusim_prediction", "nusim_recordings",
           "nusim_targets", "pooled_procrustes_disparity"]

_NEURAL = ("condition", "time", "unit")


def nusim_targets(recordings: xr.Dataset, train_speeds, n_units, path) -> xr.DataArray:
    """What ηµSim's constrained units follow: the recorded neurons on the training speeds, each
    scaled to [0, 1] by its minimum and maximum over them (P2 §3.13).

    Returns the scaled rates (condition, time, unit) of every condition (the test speeds with
    the training speeds' scaling) and, as attributes ``low`` and ``high``, each neuron's
    minimum and maximum in its recorded units, to map the units back.
    """
    rates = recordings["rates"]
    check_finite(rates.values, path, "rates")
    if n_units is not None:
        if n_units > rates.sizes["unit"]:
            raise InputError("config", "musim.nusim.n_units", f"{n_units} units, the recording "
                             f"{path} has {rates.sizes['unit']}")
        rates = rates.isel(unit=slice(0, n_units))
    train = rates.isel(condition=list(train_speeds))
    low, high = train.min(("condition", "time")), train.max(("condition", "time"))
    if bool((high <= low).any()):
        flat = rates["unit"].values[(high <= low).values].tolist()
        raise InputError(path, "rates", f"units {flat} do not vary over the training speeds; "
                         "ηµSim cannot scale them (musim.nusim.n_units)")
    scaled = (rates - low) / (high - low)
    return scaled.assign_attrs(low=low.values, high=high.values)


def nusim_recordings(env, scaled: xr.DataArray, conditions: Sequence[int], n_rnn: int,
                     path) -> Recordings:
    """ηµSim's :class:`~motorloop.train.sac.Recordings` for an env of ``conditions``: one row
    per control step (the rates at step t sit at recorded time index t, as in a simulation),
    one RNN unit per recorded neuron, the first ones.

    Raises
    ------
    InputError
        Naming ``musim.nusim.n_units`` if there are more neurons than the ``n_rnn`` RNN units.
    """
    if scaled.sizes["unit"] > n_rnn:
        raise InputError("config", "musim.nusim.n_units", f"{scaled.sizes['unit']} "
                         f"recorded neurons ({path}) cannot each have one of "
                         f"the {n_rnn} RNN units (musim.sac.n_rnn)")
    rows = []
    for k, c in enumerate(conditions):
        steps = env.episode_steps(k)
        values = np.full((steps, scaled.sizes["unit"]), np.nan)
        have = min(steps, scaled.sizes["time"])
        values[:have] = scaled.values[c, :have]
        rows.append(values)
    return Recordings(rows, units=list(range(scaled.sizes["unit"])), source=str(path))


def nusim_prediction(nusim: xr.Dataset, recordings: xr.Dataset, train_speeds, n_units,
                     paths) -> tuple[np.ndarray, np.ndarray]:
    """ηµSim's constrained units mapped back to the recorded units, and those recordings.

    Parameters
    ----------
    nusim : xarray.Dataset
        ηµSim's simulation (``rates`` (condition, time, unit)).
    recordings : xarray.Dataset
        The recorded ``rates`` on its conditions and time grid.
    train_speeds : sequence of int
        The training speeds, whose range scaled the neurons.
    n_units : int or None
        ``musim.nusim.n_units``: the neurons constrained (None: all).
    paths : (path, path)
        The simulation and the recordings, named in errors.
    """
    nusim_path, recordings_path = paths
    scaled = nusim_targets(recordings, train_speeds, n_units, recordings_path)
    n = scaled.sizes["unit"]
    if nusim.sizes["unit"] < n:
        raise InputError(nusim_path, "unit",
                         f"{nusim.sizes['unit']} RNN units, fewer than the {n} constrained neurons")
    low, high = scaled.attrs["low"], scaled.attrs["high"]
    return low + (high - low) * nusim["rates"].values[..., :n], recordings["rates"].values[..., :n]


def pooled_procrustes_disparity(recorded: np.ndarray, prediction: np.ndarray) -> float:
    """scipy's Procrustes disparity of the (condition, time, unit) arrays with every
    (condition, time) sample pooled: one fit of the best scaling and rotation of the samples x
    neurons matrices over all the conditions given, unlike the per-condition mean of
    :func:`motorloop.analysis.procrustes.procrustes_disparity`."""
    _, _, disparity = procrustes(recorded.reshape(-1, recorded.shape[-1]),
                                 prediction.reshape(-1, recorded.shape[-1]))
    return float(disparity)


def nusim_fit_table(predictions: dict[str, np.ndarray], recorded: np.ndarray,
                    splits, units) -> pd.DataFrame:
    """Per-neuron R², its mean, and the pooled Procrustes disparity of each model's prediction.

    Parameters
    ----------
    predictions : dict of str to ndarray
        Each model's prediction of the recorded rates (condition, time, unit).
    recorded : ndarray (condition, time, unit)
    splits : sequence of str
        Split of each condition (train = seen).
    units : sequence
        The recorded units' labels.

    Returns
    -------
    pandas.DataFrame
        ``analysis`` (``r2_per_neuron``, ``r2_mean``, ``procrustes_disparity_pooled``),
        ``model``, ``split`` (seen, unseen, overall), ``unit`` (empty for the summaries),
        ``score``.
    """
    rows = []
    for split, index in seen_unseen_groups(np.asarray(splits, dtype=str)):
        if index.size == 0:
            continue
        y = recorded[index]
        for model, prediction in predictions.items():
            # R² of each neuron over all the split's (condition, time) samples
            r2, _ = r2_per_column(y.reshape(-1, y.shape[-1]),
                                  prediction[index].reshape(-1, prediction.shape[-1]))
            rows += [{"analysis": "r2_per_neuron", "model": model, "split": split,
                      "unit": str(u), "score": float(v)} for u, v in zip(units, r2)]
            rows.append({"analysis": "r2_mean", "model": model, "split": split, "unit": "",
                         "score": float(np.nanmean(r2))})
            rows.append({"analysis": "procrustes_disparity_pooled", "model": model,
                         "split": split, "unit": "",
                         "score": pooled_procrustes_disparity(y, prediction[index])})
    return pd.DataFrame(rows)


def nusim_fit(nusim: xr.Dataset, musim: xr.Dataset, recordings: xr.Dataset, train_speeds,
              n_units, ridge_alpha: float, paths: Mapping) -> pd.DataFrame:
    """ηµSim's units against the recorded neurons, next to µSim's and the EMG's LRA
    reconstructions (P2 Fig. 3): :func:`nusim_fit_table` of the three.

    Parameters
    ----------
    nusim, musim : xarray.Dataset
        The two simulations (``rates``; ηµSim's with ``speed_hz`` and ``split``).
    recordings : xarray.Dataset
        The recorded ``rates`` and ``emg`` on ηµSim's conditions and time grid.
    train_speeds : sequence of int
        ``musim.task.train_speeds``, which the simulation's splits must follow.
    n_units : int or None
        ``musim.nusim.n_units``.
    ridge_alpha : float
        Ridge penalty of the LRA reconstructions.
    paths : mapping
        ``nusim``, ``musim`` and ``recordings``: the files, named in errors.
    """
    splits = nusim["split"].values.astype(str)
    expected = speed_splits(nusim["speed_hz"].values, train_speeds)
    if list(splits) != expected:
        raise InputError(paths["nusim"], "split", f"{list(splits)}, the config's training "
                         f"speeds give {expected}")
    train = np.flatnonzero(splits == "train")
    for ds, name in ((nusim, "nusim"), (musim, "musim")):
        check_finite(ds["rates"].values, paths[name], "rates")
    if musim.sizes["time"] != nusim.sizes["time"]:
        raise InputError(paths["musim"], "time", f"{musim.sizes['time']} time points, "
                         f"{paths['nusim']} has {nusim.sizes['time']}")
    direct, recorded = nusim_prediction(nusim, recordings, train, n_units,
                                        (paths["nusim"], paths["recordings"]))
    target = xr.DataArray(recorded, dims=_NEURAL)
    emg = predictors(recordings, ["emg"], paths["recordings"])
    predictions = {
        "nusim": direct,
        "musim_lra": ridge_lra(musim["rates"], target, "leave_one_condition_out",
                               ridge_alpha)["prediction"].values,
        "emg_lra": ridge_lra(emg, target, "leave_one_condition_out",
                             ridge_alpha)["prediction"].values,
    }
    return nusim_fit_table(predictions, recorded, splits,
                           recordings["rates"]["unit"].values[:recorded.shape[-1]])
