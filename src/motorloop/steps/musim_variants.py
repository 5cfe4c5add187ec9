"""Steps that compare the µSim controller variants with µSim and the recordings (P2 §2.3, §2.6).

* :func:`compare_nusim` (Fig. 3): ηµSim's constrained units *are* its prediction of the recorded
  neurons (mapped back from [0, 1] to the recorded units); µSim and the recorded EMG predict them
  only through ridge regression fitted on the other speeds (LRA). All three are scored by the
  same per-neuron R² and Procrustes disparity, on the training speeds (seen) and the test speeds
  (unseen).
* :func:`analyse_delay` (the delay experiment): with its feedback ``delay_ms`` old, how well does
  the RNN represent the present state? Ridge regression from the RNN activity at step t to the
  undelayed observation s_t and to the delayed one s_{t - Δ} it received, each speed predicted
  from the others.
"""

from __future__ import annotations

import logging

import numpy as np
import pandas as pd
import xarray as xr

from motorloop.errors import InputError
from motorloop.io.artifacts import read_artifact, write_artifact, write_table
from motorloop.steps._common import attrs_for
from motorloop.steps._musim import check_finite, on_activity_grid, predictors, read_unit_rates
from motorloop.steps.musim import nusim_targets

__all__ = ["analyse_delay", "compare_nusim", "plot_musim_fig3"]  # the steps, one per rule

log = logging.getLogger("motorloop")

_NEURAL = ("condition", "time", "unit")


def per_neuron_r2(prediction: np.ndarray, recorded: np.ndarray) -> np.ndarray:
    """R² of each neuron over all (condition, time) samples given: (condition, time, unit)
    arrays in, one value per unit out (NaN for a unit without variance)."""
    y = recorded.reshape(-1, recorded.shape[-1])
    e = prediction.reshape(-1, prediction.shape[-1]) - y
    total = ((y - y.mean(0)) ** 2).sum(0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(total > 0, 1.0 - (e ** 2).sum(0) / total, np.nan)


def _groups(splits: np.ndarray) -> list[tuple[str, np.ndarray]]:
    """(name, condition indices): seen = the training speeds, unseen = all the others."""
    return [("seen", np.flatnonzero(splits == "train")),
            ("unseen", np.flatnonzero(splits != "train")),
            ("overall", np.arange(splits.size))]


def nusim_fit_table(predictions: dict[str, np.ndarray], recorded: np.ndarray,
                    splits, units) -> pd.DataFrame:
    """Per-neuron R², its mean, and the Procrustes disparity of each model's prediction.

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
        ``analysis`` (``r2_per_neuron``, ``r2_mean``, ``procrustes_disparity``), ``model``,
        ``split`` (seen, unseen, overall), ``unit`` (empty for the summaries), ``score``.
    """
    from scipy.spatial import procrustes

    rows = []
    for split, index in _groups(np.asarray(splits, dtype=str)):
        if index.size == 0:
            continue
        y = recorded[index]
        for model, prediction in predictions.items():
            r2 = per_neuron_r2(prediction[index], y)
            rows += [{"analysis": "r2_per_neuron", "model": model, "split": split,
                      "unit": str(u), "score": float(v)} for u, v in zip(units, r2)]
            rows.append({"analysis": "r2_mean", "model": model, "split": split, "unit": "",
                         "score": float(np.nanmean(r2))})
            # scipy's disparity after the best scaling and rotation of the samples (time points
            # of the split's speeds) x neurons matrices
            _, _, disparity = procrustes(y.reshape(-1, y.shape[-1]),
                                         prediction[index].reshape(-1, y.shape[-1]))
            rows.append({"analysis": "procrustes_disparity", "model": model, "split": split,
                         "unit": "", "score": float(disparity)})
    return pd.DataFrame(rows)


def compare_nusim(inputs, outputs, params):
    """ηµSim's units against the recorded neurons, next to µSim's and the EMG's LRA
    reconstructions (P2 Fig. 3)."""
    from motorloop.analysis.lra import ridge_lra
    from motorloop.musim.cycling import speed_splits

    nusim = read_artifact(inputs.nusim, dims={"rates": _NEURAL, "split": ("condition",)})
    musim = read_artifact(inputs.musim, dims={"rates": _NEURAL})
    recordings = on_activity_grid(nusim, read_unit_rates(inputs.recordings),
                                  (inputs.nusim, inputs.recordings))
    splits = nusim["split"].values.astype(str)
    expected = speed_splits(nusim["speed_hz"].values, params["task"]["train_speeds"])
    if list(splits) != expected:
        raise InputError(inputs.nusim, "split", f"{list(splits)}, the config's training speeds "
                         f"give {expected}")
    train = np.flatnonzero(splits == "train")
    for ds, path in ((nusim, inputs.nusim), (musim, inputs.musim)):
        check_finite(ds["rates"].values, path, "rates")
    if musim.sizes["time"] != nusim.sizes["time"]:
        raise InputError(inputs.musim, "time", f"{musim.sizes['time']} time points, "
                         f"{inputs.nusim} has {nusim.sizes['time']}")
    direct, recorded = _nusim_prediction(nusim, recordings, train, params["nusim"]["n_units"],
                                         (inputs.nusim, inputs.recordings))
    n = recorded.shape[-1]
    target = xr.DataArray(recorded, dims=_NEURAL)
    alpha = params["analysis"]["ridge_alpha"]
    emg = predictors(recordings, ["emg"], inputs.recordings)
    predictions = {
        "nusim": direct,
        "musim_lra": ridge_lra(musim["rates"], target, "leave_one_condition_out",
                               alpha)["prediction"].values,
        "emg_lra": ridge_lra(emg, target, "leave_one_condition_out", alpha)["prediction"].values,
    }
    table = nusim_fit_table(predictions, recorded, splits,
                            recordings["rates"]["unit"].values[:n])
    for row in table[table.analysis != "r2_per_neuron"].itertuples():
        log.info("%s %s %s: %.3f", row.analysis, row.model, row.split, row.score)
    ds = xr.Dataset.from_dataframe(table.rename_axis("row"))
    ds["score"].attrs["description"] = ("r2_per_neuron, r2_mean: R² of the recorded rates (1 = "
                                        "perfect); procrustes_disparity: scipy's, 0 = same shape")
    write_table(ds, outputs.csv, outputs.nc, attrs_for("compare_nusim", params, inputs))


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
    """Kinematic MSE and the R² of the present and the delayed state from the RNN, per
    controller and split.

    Parameters
    ----------
    activity : dict of str to xarray.Dataset
        simulate_musim outputs (``rates``, ``state``, ``hand``, ``target``, ``split``).
    delay_steps : dict of str to int
        Each controller's feedback delay in control steps.
    paths : dict of str to path
        Named in errors.
    ridge_alpha : float
    """
    from motorloop.analysis.lra import ridge_lra
    from motorloop.train.musim_rollout import kinematic_mse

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
        mse = kinematic_mse(ds).values
        for split, index in _groups(ds["split"].values.astype(str)):
            if index.size == 0:
                continue
            row = {"controller": name, "delay_ms": float(ds.attrs["delay_ms"]),
                   "delay_steps": lag, "split": split, "kinematic_mse": float(mse[index].mean())}
            for key, (prediction, target) in scores.items():
                # variance-weighted over standardised features = their mean R² on the pool
                e = ((prediction[index] - target[index]) ** 2).sum()
                t = ((target[index] - target[index].reshape(-1, target.shape[-1]).mean(0)) ** 2
                     ).sum()
                row[key] = float(1.0 - e / t)
            rows.append(row)
    return pd.DataFrame(rows)


def analyse_delay(inputs, outputs, params):
    """The delay experiment (P2 §2.6): kinematics with 60 ms old feedback, and how well the RNN
    represents the present state rather than the delayed one it receives."""
    dims = {"rates": _NEURAL, "state": ("condition", "time", "feature"),
            "hand": ("condition", "time", "axis"), "target": ("condition", "time", "axis"),
            "split": ("condition",)}
    paths = {"musim_delay": inputs.delayed, "musim": inputs.undelayed}
    activity = {name: read_artifact(path, dims=dims) for name, path in paths.items()}
    lags = {}
    for name, ds in activity.items():
        if "delay_steps" not in ds.attrs:
            raise InputError(paths[name], "delay_steps", "no feedback delay recorded (written "
                             "by simulate_musim)")
        lags[name] = int(ds.attrs["delay_steps"])
    table = delay_table(activity, lags, paths, params["ridge_alpha"])
    for row in table.itertuples():
        log.info("%s (%g ms) %s: MSE %.3g cm2, R2 present state %.3f, received state %.3f",
                 row.controller, row.delay_ms, row.split, row.kinematic_mse,
                 row.r2_present_state, row.r2_received_state)
    ds = xr.Dataset.from_dataframe(table.rename_axis("row"))
    ds["kinematic_mse"].attrs["units"] = "cm^2"
    write_table(ds, outputs.csv, outputs.nc, attrs_for("analyse_delay", params, inputs))


def _nusim_prediction(nusim: xr.Dataset, recordings: xr.Dataset, train_speeds, n_units, paths):
    """ηµSim's constrained units mapped back to the recorded units, and those recordings."""
    nusim_path, recordings_path = paths
    scaled = nusim_targets(recordings, train_speeds, n_units, recordings_path)
    n = scaled.sizes["unit"]
    if nusim.sizes["unit"] < n:
        raise InputError(nusim_path, "unit",
                         f"{nusim.sizes['unit']} RNN units, fewer than the {n} constrained neurons")
    low, high = scaled.attrs["low"], scaled.attrs["high"]
    return low + (high - low) * nusim["rates"].values[..., :n], recordings["rates"].values[..., :n]


def plot_musim_fig3(inputs, outputs, params):
    """Fig. 3: ηµSim's kinematics and units against the recorded neurons."""
    from motorloop.musim.figures.nusim import fig3_data, plot_fig3
    from motorloop.figures.style import save_figure

    nusim = read_artifact(inputs.nusim, dims={"rates": _NEURAL, "hand_pos": (
        "condition", "time", "hand_pos_channel"), "split": ("condition",)})
    recordings = on_activity_grid(nusim, read_artifact(inputs.recordings, dims={
        "rates": _NEURAL, "hand_pos": ("condition", "time", "hand_pos_channel")}),
        (inputs.nusim, inputs.recordings))
    train = np.flatnonzero(nusim["split"].values.astype(str) == "train")
    predicted, recorded = _nusim_prediction(nusim, recordings, train, params["nusim"]["n_units"],
                                            (inputs.nusim, inputs.recordings))
    fit = pd.read_csv(inputs.fit, keep_default_na=False, dtype={"unit": str})
    fit["score"] = pd.to_numeric(fit["score"])
    data = fig3_data(nusim, recordings["hand_pos"], fit, predicted, recorded)
    write_artifact(data, outputs.data, attrs_for("plot_musim_fig3", params, inputs))
    save_figure(plot_fig3(data), outputs.png)
