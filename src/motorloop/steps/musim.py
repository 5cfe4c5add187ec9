"""Steps of the P2 µSim stage: train the controller on the cycling kinematics, simulate it on
every recorded speed, score its kinematics and compare its RNN activity with the recorded neurons.

The recorded hand paths are those of one preprocessed cycling session (``hand_pos``, condition x
time x channel, trial-averaged per speed). One environment holds every speed, so the paths are
scaled and centred in the model once, all together (:func:`motorloop.envs.musim.prepare_targets`);
the training environment takes the training speeds' targets from it unchanged.
"""

from __future__ import annotations

import logging
import os
import shutil
from pathlib import Path

import numpy as np
import xarray as xr

from motorloop.errors import InputError
from motorloop.io.artifacts import read_artifact, write_artifact, write_table
from motorloop.musim.activity import (KINEMATICS, activity_dataset, check_finite,
                                     on_activity_grid, predictors)
from motorloop.steps._common import attrs_for
from motorloop.steps._musim import read_policy, read_recordings, read_unit_rates

# the steps, one per rule
__all__ = ["compare_musim", "evaluate_musim", "export_musim_data", "ingest_musim_data",
           "simulate_musim", "train_musim"]

log = logging.getLogger("motorloop")

_OPENLOOP = "openloop"        # the open-loop RNN's model name in the neural-fit table


# ---------------------------------------------------------------------------------------------
# steps


def env_for_recordings(env: dict, recordings: xr.Dataset) -> dict:
    """The ``musim.env`` block for these recordings: for µSim's own data (``data.musim``), the
    task plane is the files' used axes and the centre that of the reachable workspace
    (``auto``), unless the config sets them; a cycling session takes the block as it is."""
    if "hand_axes" not in recordings.attrs:
        return env
    axes = np.atleast_1d(recordings.attrs["hand_axes"]).astype(int).tolist()
    return {"axes": axes, "centre": "auto", **env}


def ingest_musim_data(inputs, outputs, params):
    """µSim's kinematics and neural pickles (``data.musim``) as the P2 stage's recordings
    (:func:`motorloop.io.musim_data.read_musim_data`)."""
    from motorloop.io.musim_data import read_musim_data

    options = params["musim_data"]
    ds = read_musim_data(inputs.kinematics, inputs.neural, scale_mm=options["scale_mm"],
                         time_step_s=options["time_step_s"], marker=options.get("marker"),
                         units=options.get("units"), task_values=options.get("task_values"))
    log.info("µSim data: marker %s, axes %s (%g mm per normalised unit), %d train and %d test "
             "conditions of %d samples (%g s), %d units", ds.attrs["marker"],
             ds["hand_pos_channel"].values.tolist(), ds.attrs["scale_mm"],
             int((ds["split"] == "train").sum()), int((ds["split"] == "test").sum()),
             ds.sizes["time"], float(ds["time"][1] - ds["time"][0]) if ds.sizes["time"] > 1
             else 0.0, ds.sizes["unit"])
    write_artifact(ds, outputs[0], attrs_for("ingest_musim_data", params, inputs))


def export_musim_data(inputs, outputs, params):
    """A preprocessed cycling session written in µSim's two-pickle format: its training speeds
    as ``train``, the others as ``test``, each path centred and divided by ``scale_mm`` (the
    largest half-range of its axes, so it fills [-1, 1]). The workflow's tests read it back
    through ``data.musim``."""
    from motorloop.io.musim_data import write_musim_data
    from motorloop.musim.cycling import condition_speeds, speed_splits

    recordings = read_recordings(inputs.recordings)
    rates = read_unit_rates(inputs.recordings)["rates"].values
    speeds = condition_speeds(recordings, params["task"], inputs.recordings)
    splits = ["train" if s == "train" else "test"
              for s in speed_splits(speeds, params["task"]["train_speeds"])]
    hand = recordings[KINEMATICS].values
    mid = 0.5 * (np.nanmin(hand, axis=(0, 1)) + np.nanmax(hand, axis=(0, 1)))
    scale_mm = float(np.nanmax(np.abs(hand - mid)))
    write_musim_data(outputs.kinematics, outputs.neural, hand - mid, rates, splits,
                     [f"{s:g}" for s in speeds], params["axes"], scale_mm=scale_mm)
    log.info("wrote %d conditions (%d train) in µSim's format at %g mm per unit", len(splits),
             splits.count("train"), scale_mm)


def _check_pretrained(path, settings, meta: dict) -> dict:
    """A committed controller, which must have been trained with this run's settings."""
    from dataclasses import asdict

    from motorloop.train.sac import MODEL_FORMAT, load_checkpoint, saved_settings

    try:
        state = load_checkpoint(path, (MODEL_FORMAT,))
    except ValueError as exc:
        raise InputError(path, "format", str(exc)) from exc
    ignored = ("checkpoint_every", "log_every")
    theirs, ours = saved_settings(state), asdict(settings)
    for key in ours:
        if key not in ignored and theirs.get(key) != ours[key]:
            raise InputError(path, f"settings.{key}", f"trained with {theirs.get(key)!r}, this run "
                             f"has {ours[key]!r}; train it here (musim.use_pretrained: false) or "
                             "use matching settings")
    for key, value in meta.items():
        if state["meta"].get(key) != value:
            raise InputError(path, f"meta.{key}", f"trained with {state['meta'].get(key)!r}, this "
                             f"run has {value!r}; train it here (musim.use_pretrained: false) or "
                             "use matching settings")
    return state


def _resume_key(params) -> dict:
    """The rule's parameters without the SAC settings a resumed run may change (more rounds,
    other checkpoint, log or evaluation intervals), so that such a rerun finds its checkpoint."""
    from motorloop.train.sac import RESUMABLE

    return {**params, "sac": {k: v for k, v in params["sac"].items() if k not in RESUMABLE}}


def train_musim(inputs, outputs, params):
    """Train one µSim controller with SAC on the training speeds (resumable after a kill).

    The running checkpoint lives beside the output under a name that hashes the rule's
    parameters: a killed job resumes from it when rerun with the same settings or more rounds
    (Snakemake removes the incomplete output, not this file), and a changed setting starts
    afresh. With ``pretrained`` among the inputs (``musim.use_pretrained``) the committed model
    file is checked against the settings and taken as it is.
    """
    from motorloop.io.artifacts import sha256_of_params
    from motorloop.musim.cycling import condition_splits
    from motorloop.musim.environments import recorded_env, sac_settings, subset_env
    from motorloop.musim.nusim import nusim_recordings, nusim_targets
    from motorloop.train.sac import curves_dataset, save_model, train

    recordings = read_recordings(inputs.recordings)
    speeds, splits = condition_splits(recordings, params["task"], inputs.recordings)
    settings = sac_settings(params["sac"])
    env = env_for_recordings(params["env"], recordings)
    full = recorded_env(recordings, speeds, env, inputs.recordings)
    train_speeds = [c for c, split in enumerate(splits) if split == "train"]
    meta = {"controller": params["controller"], "session": params["session"],
            "speeds_hz": speeds.tolist(), "train_speeds": train_speeds, "env": dict(env),
            "nusim": params["nusim"]}
    if inputs.get("pretrained"):
        state = _check_pretrained(inputs.pretrained, settings, meta)
        shutil.copyfile(inputs.pretrained, outputs.model)
        curves = curves_dataset(state["curves"], state["meta"].get("curve_attrs", {}))
        log.info("%s: the committed controller %s (%d rounds)", params["controller"],
                 inputs.pretrained, state["round"])
    else:
        log.info("%s: training speeds %s Hz; tested: %s", params["controller"],
                 speeds[train_speeds].tolist(),
                 {f"{s:g} Hz": split for s, split in zip(speeds, splits) if split != "train"})
        constrained = None
        if params["nusim"] is not None:
            scaled = nusim_targets(read_unit_rates(inputs.recordings), train_speeds,
                                   params["nusim"]["n_units"], inputs.recordings)
            constrained = nusim_recordings(subset_env(full, train_speeds, speeds, env), scaled,
                                           train_speeds, settings.n_rnn, inputs.recordings)
            log.info("ηµSim: RNN units 0-%d follow the %d recorded neurons (weight %g)",
                     scaled.sizes["unit"] - 1, scaled.sizes["unit"], settings.nusim_weight)
        resume = Path(outputs.model).parent / "resume" / (
            f"{params['controller']}-{sha256_of_params(_resume_key(params))[:12]}.pt")
        agent, curves = train(
            lambda: subset_env(full, train_speeds, speeds, env, env["terminate_distance"]),
            settings, recordings=constrained, eval_env=subset_env(full, train_speeds, speeds, env),
            checkpoint=resume, meta=meta)
        save_model(outputs.model, agent, settings.n_rounds,
                   {k: curves[k].values.tolist() for k in curves.data_vars},
                   {**meta, "curve_attrs": dict(curves.attrs)})
        os.remove(resume)
    curves.attrs.update(session=params["session"], controller=params["controller"])
    write_artifact(curves, outputs.curves, attrs_for("train_musim", params, inputs))
    kept = int(curves.attrs["kept_round"])
    log.info("kept round %d: deterministic MSE on the training speeds %.3g cm2 (%d rounds)",
             kept, float(curves["eval_mse"][kept - 1]), curves.sizes["round"])


def simulate_musim(inputs, outputs, params):
    """The trained controller (deterministic) on every recorded speed: RNN rates, hand paths,
    excitations, in the recordings' (condition, time, unit) schema."""
    from motorloop.musim.environments import check_observation

    def trained(env):
        policy = read_policy(inputs.model)
        check_observation(policy, env, inputs.model)
        return policy

    simulate_on_recordings(inputs, outputs, params, trained)


def simulate_on_recordings(inputs, outputs, params, policy_for) -> None:
    """A controller (``policy_for(env)``) on every recorded speed, deterministic, written in
    the recordings' schema with the speeds, splits and the sensory delay."""
    from motorloop.musim.cycling import condition_splits
    from motorloop.musim.environments import recorded_env
    from motorloop.train.musim_rollout import kinematic_mse, simulate

    recordings = read_recordings(inputs.recordings)
    speeds, splits = condition_splits(recordings, params["task"], inputs.recordings)
    block = env_for_recordings(params["env"], recordings)
    env = recorded_env(recordings, speeds, block, inputs.recordings)
    sim = simulate(policy_for(env), env, seed=params["seed"])
    ds = activity_dataset(sim, recordings, speeds, splits, block)
    ds.attrs.update(model=params["controller"], session=params["controller"], subject="model",
                    task="cycling", recordings=params["session"], delay_steps=env.delay_steps,
                    delay_ms=env.delay_steps * env.control_dt * 1000.0)
    write_artifact(ds, outputs[0], attrs_for("simulate_musim", params, inputs))
    log.info("activity %s; kinematic MSE per speed (cm2) %s", dict(ds["rates"].sizes),
             np.round(kinematic_mse(sim).values, 3).tolist())


def evaluate_musim(inputs, outputs, params):
    """Kinematic MSE (cm²) per controller, speed and split: the trained controller, the hand
    held still at its start, and the untrained controller of the same seed (the stage's quality
    bar); beside the training speeds' row, what the training evaluations say
    (:func:`motorloop.musim.evaluations.evaluation_summary`: the kept one, their median, the
    mean of the last ``params["last_k"]`` and whether the controller solved the task)."""
    import pandas as pd

    from motorloop.musim.cycling import condition_splits, kinematics_table
    from motorloop.musim.environments import recorded_env, sac_settings, untrained_policy
    from motorloop.train.musim_rollout import simulate

    recordings = read_recordings(inputs.recordings)
    speeds, _ = condition_splits(recordings, params["task"], inputs.recordings)
    tables = []
    for (name, settings), path, curves in zip(params["controllers"].items(), inputs.activity,
                                              inputs.curves):
        activity = read_artifact(path, dims={"rates": ("condition", "time", "unit"),
                                             "hand": ("condition", "time", "axis")})
        env = recorded_env(recordings, speeds, env_for_recordings(settings["env"], recordings),
                           inputs.recordings)
        sac = sac_settings(settings["sac"])
        untrained = simulate(untrained_policy(env, sac), env, seed=sac.seed)
        table = kinematics_table(activity, untrained, activity["speed_hz"].values,
                                 activity["split"].values)
        for row in table[table.level == "split"].itertuples():
            log.info("%s %s: trained %.3g cm2, hold still %.3g (ratio %.3f), untrained %.3g "
                     "(ratio %.4f)", name, row.split, row.trained, row.hold_still,
                     row.trained_vs_hold_still, row.untrained, row.trained_vs_untrained)
        tables.append(_with_evaluations(table, curves, params["last_k"], name)
                      .assign(controller=name))
    table = pd.concat(tables, ignore_index=True)
    table = table[["controller", *[c for c in table.columns if c != "controller"]]]
    ds = xr.Dataset.from_dataframe(table.rename_axis("row"))
    for name in ("trained", "hold_still", "untrained", *_MSE_COLUMNS):
        ds[name].attrs["units"] = "cm^2"
    write_table(ds, outputs.csv, outputs.nc, attrs_for("evaluate_musim", params, inputs))


_MSE_COLUMNS = ("eval_mse_kept", "eval_mse_median", "eval_mse_last_k")


def read_evaluations(path, last_k: int, hold_still: float, name: str) -> dict:
    """:func:`~motorloop.musim.evaluations.evaluation_summary` of one controller's training
    curves (``train_musim``'s ``_curves.nc``), logged."""
    from motorloop.musim.evaluations import evaluation_summary

    curves = read_artifact(path, dims={"eval_mse": ("round",)})
    summary = evaluation_summary(curves, last_k, hold_still, path)
    log.info("%s: kept round %d (%.3g cm2 on the training speeds); its %d evaluations: median "
             "%.3g, last %d %.3g cm2, %.0f %% of those below holding still (%.3g): solved %s",
             name, summary["kept_round"], summary["eval_mse_kept"], summary["eval_n"],
             summary["eval_mse_median"], summary["eval_last_k"], summary["eval_mse_last_k"],
             100 * summary["eval_below_hold_still"], hold_still, summary["solved"])
    return summary


def solved_label(solved) -> str:
    """``solved`` of :func:`~motorloop.musim.evaluations.evaluation_summary` as the tables
    write it: ``yes``, ``no``, or ``unknown`` (no evaluations)."""
    return "unknown" if solved is None else ("yes" if solved else "no")


def _with_evaluations(table, curves_path, last_k: int, name: str):
    """The kinematics table of one controller with its training evaluations on the row of the
    training speeds (the speeds they were measured on); empty on the other rows."""
    train = ((table.level == "split") & (table.split == "train")).to_numpy()
    if train.sum() != 1:
        raise InputError(curves_path, "split", f"{name}: no training speeds in its simulation")
    hold_still = float(table.loc[train, "hold_still"].iloc[0])
    summary = read_evaluations(curves_path, last_k, hold_still, name)
    table = table.copy()
    for column, value in summary.items():
        if column == "solved":
            table[column] = np.where(train, solved_label(value), "")
        else:
            table[column] = np.where(train, float(value), np.nan)
    return table


def _openloop_rates(activity: xr.Dataset, path, activity_path) -> xr.DataArray:
    """The open-loop RNN's rates (``train_openloop``) on the simulation's grid."""
    openloop = read_artifact(path, dims={"rates": ("condition", "time", "unit")})
    openloop = on_activity_grid(activity, openloop, (activity_path, path), blame="other")
    check_finite(openloop["rates"].values, path, "rates")
    return openloop["rates"]


def compare_musim(inputs, outputs, params):
    """The µSim RNN activity against the recorded cycling neurons (P2 Fig. 2): CCA with
    inverse-CCA reconstruction, ridge LRA next to the baselines (the open-loop RNN, recorded
    EMG and kinematics), and Procrustes disparity, per split and over all speeds."""
    from motorloop.musim.cycling import neural_fit_table

    neural = ("condition", "time", "unit")
    activity = read_artifact(inputs.activity, dims={"rates": neural, "split": ("condition",)})
    recordings = read_artifact(inputs.recordings, dims={"rates": neural})
    recordings = on_activity_grid(activity, recordings, (inputs.activity, inputs.recordings))
    check_finite(activity["rates"].values, inputs.activity, "rates")
    check_finite(recordings["rates"].values, inputs.recordings, "rates")
    flat = int((recordings["rates"].std("time") == 0).sum())
    if flat:  # ridge_lra gives them NaN R², left out of the means over neurons
        log.info("LRA leaves out %d (condition, neuron) pairs without variance over time", flat)
    settings = params["analysis"]
    if _OPENLOOP in settings["baselines"]:
        raise InputError("config", f"musim.analysis.baselines.{_OPENLOOP}", "the open-loop "
                         "RNN's rows have this name: give the recorded baseline another")
    baselines = {_OPENLOOP: _openloop_rates(activity, inputs.openloop, inputs.activity)}
    baselines.update({name: predictors(recordings, fields, inputs.recordings)
                      for name, fields in settings["baselines"].items()})
    try:
        table = neural_fit_table(activity["rates"], recordings["rates"], baselines,
                                 activity["split"].values, n_pcs=settings["n_pcs"],
                                 n_reconstructed=settings["n_reconstructed"],
                                 ridge_alpha=settings["ridge_alpha"],
                                 equalise=settings["procrustes_equalise"])
    except ValueError as exc:  # too few units or samples for the configured analysis
        raise InputError(f"{inputs.activity} vs {inputs.recordings}", "rates", str(exc)) from exc
    for row in table.itertuples():
        log.info("%s %s %s (%d conditions): %.3f", row.analysis, row.model, row.split,
                 row.n_conditions, row.score)
    ds = xr.Dataset.from_dataframe(table.rename_axis("row"))
    ds["score"].attrs["description"] = ("cca_r2, lra_r2: R² (1 = perfect); procrustes_disparity: "
                                        "0 = same shape, at most 1")
    write_table(ds, outputs.csv, outputs.nc, attrs_for("compare_musim", params, inputs))
