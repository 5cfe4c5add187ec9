"""Steps of the cross-paradigm stage: the untrained E/I RNN and µSim, every model of P1 and P2
scored on the recordings its paper scores with the same metrics, the table and its figure.

The models themselves are the other stages' artifacts: P1's activity on the centre-out task
(``results/p1_pretrain/activity``), P2's on the cycling speeds and the reaches
(``results/p2_musim/activity``).
"""

from __future__ import annotations

import logging

import numpy as np
import xarray as xr

from motorloop.errors import InputError
from motorloop.io.artifacts import read_artifact, write_artifact, write_table
from motorloop.steps._common import attrs_for, seed_for

# the steps, one per rule
__all__ = [
    "make_cross_paradigm_table",
    "plot_cross_paradigm",
    "score_cross_paradigm",
    "simulate_untrained_ei_rnn",
    "simulate_untrained_musim",
]

log = logging.getLogger("motorloop")
_RATES = {"rates": ("condition", "time", "unit")}


def simulate_untrained_ei_rnn(inputs, outputs, params):
    """The E/I RNN controller of a P1 model with its initial weights (the model's own seed),
    on the recorded task (activity) and on its test sets (behaviour)."""
    from motorloop.device import resolve_device
    from motorloop.pretrain.controllers import new_controller
    from motorloop.pretrain.evaluation import behaviour_on_test_sets, recorded_task_activity
    from motorloop.pretrain.registry import ModelSpec, behaviour_test_sets

    spec = ModelSpec(**params["spec"])
    controller = new_controller(spec, params["model"], seed_for(spec.seed, spec.name))
    controller = controller.to(resolve_device(params["device"])).eval()
    dt_s = params["model"]["dt_s"]
    activity = recorded_task_activity(controller, spec, params["tasks"], params["evaluation"],
                                      dt_s, seed_for(params["seed"], spec.comparison_task))
    activity.attrs.update(model=params["name"], family="untrained", untrained_of=spec.name)
    test_sets = {name: seed_for(params["seed"], name) for name in behaviour_test_sets(spec)}
    behaviour = behaviour_on_test_sets(controller, spec, test_sets, params["tasks"],
                                       params["evaluation"], dt_s)
    attrs = attrs_for("simulate_untrained_ei_rnn", params, inputs)
    write_artifact(activity, outputs.activity, attrs)
    write_artifact(behaviour, outputs.behaviour, attrs)
    log.info("%s (initial weights of %s): activity %s", params["name"], spec.name,
             dict(activity["rates"].sizes))


def simulate_untrained_musim(inputs, outputs, params):
    """The µSim controller with its initial weights (``musim.sac.seed``) on every recorded
    cycling speed."""
    from motorloop.musim.environments import sac_settings, untrained_policy
    from motorloop.steps.musim import simulate_on_recordings

    simulate_on_recordings(inputs, outputs, params,
                           lambda env: untrained_policy(env, sac_settings(params["sac"])))


def _task_performance(kind: str, activity: xr.Dataset, behaviour_path) -> tuple[str, float]:
    """(metric, value) of a model's task performance, from its own artifacts."""
    from motorloop.pretrain.tables import own_endpoint_error_cm
    from motorloop.train.musim_rollout import kinematic_mse

    if kind == "ei_rnn":
        behaviour = read_artifact(behaviour_path, dims={"endpoint_error": ("condition",)})
        return "endpoint_error_cm", own_endpoint_error_cm([behaviour])
    if kind == "musim":
        return "kinematic_mse_cm2", float(kinematic_mse(activity).mean())
    if kind == "openloop":
        return "emg_r2", float(activity["emg_r2"].mean())
    raise ValueError(f"unknown model kind {kind!r}")


def _split_half_ceiling(nwb_path, options: dict) -> tuple[xr.DataArray, xr.DataArray]:
    """The recording preprocessed twice, from alternate trials of each condition."""
    from motorloop.cross_paradigm.scores import trial_halves
    from motorloop.io.nwb import read_nwb_session
    from motorloop.preprocess.spikes import PreprocessOptions, preprocess_session, usable_trials

    opt = PreprocessOptions.from_config(options)
    session = read_nwb_session(nwb_path, required_columns=[opt.align_event,
                                                           opt.condition_column])
    usable = usable_trials(session, opt, str(nwb_path))
    conditions = session[opt.condition_column].values[usable]
    try:
        first, second = trial_halves(conditions)
    except ValueError as exc:
        raise InputError(nwb_path, opt.condition_column, str(exc)) from exc
    halves = []
    for half in (first, second):
        mask = np.zeros(usable.size, dtype=bool)
        mask[np.flatnonzero(usable)[half]] = True
        halves.append(preprocess_session(session, opt, trials=mask)["rates"])
    return halves[0], halves[1]


def score_cross_paradigm(inputs, outputs, params):
    """Every model of the recording's task, the untrained networks and the split-half ceiling
    against one recording: CC-AUC, DSA, Procrustes disparity and LRA R², one row each."""
    from motorloop.cross_paradigm.scores import METRICS, score_on_recording

    recording = read_artifact(inputs.recording, dims=_RATES)
    rates, window, options = recording["rates"], params["window_s"], params["options"]
    common = {"recording": recording.attrs["session"], "subject": recording.attrs["subject"],
              "task": params["task"]}
    half_a, half_b = _split_half_ceiling(inputs.nwb, params["preprocess"])
    rows = [{**common, "model": "split_halves", "family": "ceiling", "paper": "recording",
             "task_metric": "", "task_performance": np.nan,
             **score_on_recording(half_a, half_b, window, options, (inputs.nwb, inputs.nwb))}]
    for name, model in params["models"].items():
        path = inputs[f"activity_{name}"]
        activity = read_artifact(path, dims=_RATES)
        metric, value = _task_performance(model["kind"], activity,
                                          inputs.get(f"behaviour_{name}"))
        rows.append({**common, "model": name, "family": model["family"],
                     "paper": model["paper"], "task_metric": metric, "task_performance": value,
                     **score_on_recording(activity["rates"], rates, window, options,
                                          (path, inputs.recording))})
    for row in rows:
        log.info("%s on %s: %s", row["model"], common["recording"],
                 {k: round(row[k], 4) for k in METRICS})
    ds = xr.Dataset({key: ("row", [row[key] for row in rows]) for key in rows[0]})
    ds.attrs["window_s"] = str(list(window))
    write_artifact(ds, outputs[0], attrs_for("score_cross_paradigm", params, inputs))


def make_cross_paradigm_table(inputs, outputs, params):
    """The rows of every recording in one table; each family's mean over recordings with a
    bootstrap CI; family pairs on their common recordings with Holm."""
    import pandas as pd

    from motorloop.cross_paradigm.table import (cross_paradigm_table, family_pairs,
                                                family_summary)

    rows = pd.concat([read_artifact(p, dims={"model": ("row",)}).to_dataframe()
                      for p in inputs.scores], ignore_index=True)
    try:
        table = cross_paradigm_table(rows.to_dict("records"))
    except ValueError as exc:
        raise InputError(", ".join(map(str, inputs.scores)), "row", str(exc)) from exc
    attrs = attrs_for("make_cross_paradigm_table", params, inputs)
    write_table(xr.Dataset.from_dataframe(table.rename_axis("row")), outputs.csv, outputs.nc,
                attrs)
    bootstrap = params["bootstrap"]
    families = family_summary(table, n_boot=bootstrap["n_boot"],
                              confidence_level=bootstrap["confidence_level"],
                              seed=bootstrap["seed"])
    families.to_csv(outputs.families, index=False)
    pairs = family_pairs(table, alpha=params["alpha"])
    pairs.to_csv(outputs.pairs, index=False)
    log.info("cross-paradigm table: %d rows on %d recordings\n%s", len(table),
             table.recording.nunique(), families.to_string(index=False))


def plot_cross_paradigm(inputs, outputs, params):
    """One panel per metric and recorded task: models by family, ceiling and untrained
    networks as reference lines."""
    from motorloop.cross_paradigm.figures import figure_data, plot_figure
    from motorloop.figures.style import save_figure

    table = read_artifact(inputs.table, dims={"model": ("row",)})
    data = figure_data(table)
    write_artifact(data, outputs.data, attrs_for("plot_cross_paradigm", params, inputs))
    save_figure(plot_figure(data), outputs.png)
