"""Steps that compare the µSim controller variants with µSim and the recordings (P2 §2.3, §2.6).

* :func:`compare_nusim` (Fig. 3): ηµSim's constrained units against the recorded neurons, next to
  µSim's and the EMG's ridge reconstructions (:func:`motorloop.musim.nusim.nusim_fit`).
* :func:`analyse_delay` (the delay experiment): with its feedback ``delay_ms`` old, how well does
  the RNN represent the present state (:func:`motorloop.musim.delay.delay_table`)?
"""

from __future__ import annotations

import logging

import numpy as np
import pandas as pd
import xarray as xr

from motorloop.errors import InputError
from motorloop.io.artifacts import read_artifact, write_artifact, write_table, write_text
from motorloop.musim.activity import on_activity_grid
from motorloop.steps._common import attrs_for
from motorloop.steps._musim import read_unit_rates

__all__ = ["analyse_delay", "compare_nusim", "plot_musim_fig3"]  # the steps, one per rule

log = logging.getLogger("motorloop")

_NEURAL = ("condition", "time", "unit")


def compare_nusim(inputs, outputs, params):
    """ηµSim's units against the recorded neurons, next to µSim's and the EMG's LRA
    reconstructions (P2 Fig. 3)."""
    from motorloop.musim.nusim import nusim_fit

    nusim = read_artifact(inputs.nusim, dims={"rates": _NEURAL, "split": ("condition",)})
    musim = read_artifact(inputs.musim, dims={"rates": _NEURAL})
    recordings = on_activity_grid(nusim, read_unit_rates(inputs.recordings),
                                  (inputs.nusim, inputs.recordings))
    table = nusim_fit(nusim, musim, recordings, params["task"]["train_speeds"],
                      params["nusim"]["n_units"], params["analysis"]["ridge_alpha"],
                      {"nusim": inputs.nusim, "musim": inputs.musim,
                       "recordings": inputs.recordings})
    for row in table[table.analysis != "r2_per_neuron"].itertuples():
        log.info("%s %s %s: %.3f", row.analysis, row.model, row.split, row.score)
    ds = xr.Dataset.from_dataframe(table.rename_axis("row"))
    ds["score"].attrs["description"] = ("r2_per_neuron, r2_mean: R² of the recorded rates (1 = "
                                        "perfect); procrustes_disparity_pooled: scipy's over "
                                        "the split's samples pooled, 0 = same shape")
    write_table(ds, outputs.csv, outputs.nc, attrs_for("compare_nusim", params, inputs))


def analyse_delay(inputs, outputs, params):
    """The delay experiment (P2 §2.6): kinematics with 60 ms old feedback beside holding still,
    how well the RNN represents the present state rather than the delayed one it receives, and
    whether each controller solved the task by the end of its training
    (:func:`motorloop.musim.evaluations.evaluation_summary` of its training curves, on the row
    of the training speeds; ``outputs.summary``: the same as sentences for the caption)."""
    from motorloop.musim.delay import delay_table
    from motorloop.musim.evaluations import solved_sentence
    from motorloop.steps.musim import read_evaluations, solved_label

    dims = {"rates": _NEURAL, "state": ("condition", "time", "feature"),
            "hand": ("condition", "time", "axis"), "target": ("condition", "time", "axis"),
            "hand_start": ("condition", "axis"), "split": ("condition",)}
    paths = {"musim_delay": inputs.delayed, "musim": inputs.undelayed}
    curves = {"musim_delay": inputs.delayed_curves, "musim": inputs.undelayed_curves}
    activity = {name: read_artifact(path, dims=dims) for name, path in paths.items()}
    lags = {}
    for name, ds in activity.items():
        if "delay_steps" not in ds.attrs:
            raise InputError(paths[name], "delay_steps", "no feedback delay recorded (written "
                             "by simulate_musim)")
        lags[name] = int(ds.attrs["delay_steps"])
    table = delay_table(activity, lags, paths, params["ridge_alpha"])
    seen = (table.split == "seen").to_numpy()
    sentences = []
    for name in paths:  # the delayed controller first: the experiment's question
        row = seen & (table.controller == name).to_numpy()
        hold_still = float(table.loc[row, "hold_still_mse"].iloc[0])
        summary = read_evaluations(curves[name], params["last_k"], hold_still, name)
        for column, value in summary.items():
            if column not in table:
                table[column] = "" if column == "solved" else np.nan
            table.loc[row, column] = solved_label(value) if column == "solved" else float(value)
        sentences.append(solved_sentence(name, summary, hold_still))
    for row in table.itertuples():
        log.info("%s (%g ms) %s: MSE %.3g cm2 (hold still %.3g), R2 present state %.3f, "
                 "received state %.3f", row.controller, row.delay_ms, row.split,
                 row.kinematic_mse, row.hold_still_mse, row.r2_present_state,
                 row.r2_received_state)
    ds = xr.Dataset.from_dataframe(table.rename_axis("row"))
    for name in ("kinematic_mse", "hold_still_mse", "eval_mse_kept", "eval_mse_median",
                 "eval_mse_last_k"):
        ds[name].attrs["units"] = "cm^2"
    write_table(ds, outputs.csv, outputs.nc, attrs_for("analyse_delay", params, inputs))
    write_text(outputs.summary, "".join(f"- {line}\n" for line in sentences))


def plot_musim_fig3(inputs, outputs, params):
    """Fig. 3: ηµSim's kinematics and units against the recorded neurons."""
    from motorloop.figures.style import save_figure
    from motorloop.musim.figures.nusim import fig3_data, plot_fig3
    from motorloop.musim.nusim import nusim_prediction

    nusim = read_artifact(inputs.nusim, dims={"rates": _NEURAL, "hand_pos": (
        "condition", "time", "hand_pos_channel"), "split": ("condition",)})
    recordings = on_activity_grid(nusim, read_artifact(inputs.recordings, dims={
        "rates": _NEURAL, "hand_pos": ("condition", "time", "hand_pos_channel")}),
        (inputs.nusim, inputs.recordings))
    train = np.flatnonzero(nusim["split"].values.astype(str) == "train")
    predicted, recorded = nusim_prediction(nusim, recordings, train, params["nusim"]["n_units"],
                                           (inputs.nusim, inputs.recordings))
    fit = pd.read_csv(inputs.fit, keep_default_na=False, dtype={"unit": str})
    fit["score"] = pd.to_numeric(fit["score"])
    data = fig3_data(nusim, recordings["hand_pos"], fit, predicted, recorded)
    write_artifact(data, outputs.data, attrs_for("plot_musim_fig3", params, inputs))
    save_figure(plot_fig3(data), outputs.png)
