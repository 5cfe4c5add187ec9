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
from motorloop.steps._common import attrs_for

# the steps, one per rule
__all__ = ["compare_musim", "evaluate_musim", "simulate_musim", "train_musim"]

log = logging.getLogger("motorloop")

_KINEMATICS = "hand_pos"
_OPENLOOP = "openloop"        # the open-loop RNN's model name in the neural-fit table


def _recordings(path) -> xr.Dataset:
    """The preprocessed cycling session: hand paths (condition, time, channel) on a regular grid."""
    ds = read_artifact(path, dims={_KINEMATICS: ("condition", "time", f"{_KINEMATICS}_channel")})
    _regular_time(ds, path)
    return ds


def _regular_time(ds: xr.Dataset, path) -> float:
    """The time step of ``ds`` (s), which must be regular."""
    steps = np.diff(ds["time"].values)
    if steps.size == 0 or not np.allclose(steps, steps[0]) or not steps[0] > 0:
        raise InputError(path, "time", "need at least 2 equally spaced, increasing time points")
    return float(steps[0])


def _unit_recordings(path) -> xr.Dataset:
    """The session's recorded neurons, ``rates`` (condition, time, unit)."""
    return read_artifact(path, dims={"rates": ("condition", "time", "unit")})


def _speeds(recordings: xr.Dataset, params, path) -> np.ndarray:
    speeds = np.asarray(params["speeds_hz"], dtype=float)
    if speeds.shape != (recordings.sizes["condition"],):
        raise InputError(path, "condition", f"{recordings.sizes['condition']} conditions, the "
                         f"config gives {speeds.size} speeds (musim.task.speeds_hz)")
    return speeds


def _env_block(env: dict) -> dict:
    """``musim.env`` without the training-only termination rule."""
    return {k: v for k, v in env.items() if k != "terminate_distance"}


def _recorded_env(recordings: xr.Dataset, speeds: np.ndarray, env: dict, path):
    """Every recorded speed in one environment, the speed as its task scalar."""
    from motorloop.envs.musim import MuSimEnv

    dt_ms = float(recordings["time"].values[1] - recordings["time"].values[0]) * 1000.0
    try:
        return MuSimEnv(recordings[_KINEMATICS].values, _env_block(env), task_values=speeds,
                        kinematics_source=str(path), kinematics_field=_KINEMATICS,
                        kinematics_dt_ms=dt_ms)
    except InputError:
        raise
    except ValueError as exc:
        raise InputError("config", "musim.env", str(exc)) from exc


def _subset_env(full, conditions, speeds, env: dict, terminate_distance=None):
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


def _settings(sac: dict):
    from motorloop.train.sac import SACSettings

    try:
        return SACSettings.from_mapping(sac)
    except InputError:
        raise
    except ValueError as exc:
        raise InputError("config", "musim.sac", str(exc)) from exc


def _untrained_policy(env, settings):
    """The policy of a fresh agent of ``settings`` (same seed: the trained run's start)."""
    from motorloop.train.sac import SACAgent

    space = env.action_space
    return SACAgent(env.observation_space.shape[0], space.shape[0], space.low, space.high,
                    settings).policy


def _activity(sim: xr.Dataset, recordings: xr.Dataset, speeds, splits, env: dict) -> xr.Dataset:
    """A simulation in the recordings' schema: their conditions and time grid, ``rates``
    (condition, time, unit), ``hand_pos`` in the recordings' frame and units."""
    from motorloop.envs.musim_targets import UNITS_TO_M

    rec = recordings[_KINEMATICS].isel(time=slice(0, sim.sizes["time"]))
    # the env maps a recorded path p to centre + scale * (p - mid) m: the hand's error to the
    # target, divided by the metres per recorded unit, is its error to the recorded path
    error = (sim["hand"] - sim["target"]).values / (UNITS_TO_M[env["kinematics_units"]]
                                                    * env["scale"])
    ds = sim.assign_coords(time=rec["time"].values, condition=recordings["condition"].values)
    ds["hand_pos"] = (("condition", "time", f"{_KINEMATICS}_channel"), rec.values + error,
                      {"units": recordings[_KINEMATICS].attrs.get("units", "")})
    ds["speed_hz"] = ("condition", np.asarray(speeds, dtype=float), {"units": "Hz"})
    ds["split"] = ("condition", np.asarray(splits, dtype=str))
    ds["time"].attrs.update(recordings["time"].attrs)
    ds["time"].attrs["note"] = "recorded time of the target each step's hand is scored against"
    return ds


# ---------------------------------------------------------------------------------------------
# steps


def nusim_targets(recordings: xr.Dataset, train_speeds, n_units, path) -> xr.DataArray:
    """What ηµSim's constrained units follow: the recorded neurons on the training speeds, each
    scaled to [0, 1] by its minimum and maximum over them (P2 §3.13).

    Returns the scaled rates (condition, time, unit) of every condition (the test speeds with
    the training speeds' scaling) and, as attributes ``low`` and ``high``, each neuron's
    minimum and maximum in its recorded units, to map the units back.
    """
    rates = recordings["rates"]
    _finite(rates.values, path, "rates")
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


def _recordings_for(env, scaled: xr.DataArray, conditions, path):
    """ηµSim's :class:`~motorloop.train.sac.Recordings` for an env of ``conditions``: one row
    per control step (the rates at step t sit at recorded time index t, as in simulate_musim)."""
    from motorloop.train.sac import Recordings

    rows = []
    for k, c in enumerate(conditions):
        steps = env.episode_steps(k)
        values = np.full((steps, scaled.sizes["unit"]), np.nan)
        have = min(steps, scaled.sizes["time"])
        values[:have] = scaled.values[c, :have]
        rows.append(values)
    return Recordings(rows, units=list(range(scaled.sizes["unit"])), source=str(path))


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


def train_musim(inputs, outputs, params):
    """Train one µSim controller with SAC on the training speeds (resumable after a kill).

    The running checkpoint lives beside the output under a name that hashes the rule's
    parameters: a killed job resumes from it when rerun with the same settings (Snakemake
    removes the incomplete output, not this file), and a changed setting starts afresh. With
    ``pretrained`` among the inputs (``musim.use_pretrained``) the committed model file is
    checked against the settings and taken as it is.
    """
    from motorloop.io.artifacts import sha256_of_params
    from motorloop.tasks.cycling import speed_splits
    from motorloop.train.sac import curves_dataset, save_model, train

    recordings = _recordings(inputs.recordings)
    speeds = _speeds(recordings, params["task"], inputs.recordings)
    splits = speed_splits(speeds, params["task"]["train_speeds"])
    settings = _settings(params["sac"])
    env = params["env"]
    full = _recorded_env(recordings, speeds, env, inputs.recordings)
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
            scaled = nusim_targets(_unit_recordings(inputs.recordings), train_speeds,
                                   params["nusim"]["n_units"], inputs.recordings)
            if scaled.sizes["unit"] > settings.n_rnn:
                raise InputError("config", "musim.nusim.n_units", f"{scaled.sizes['unit']} "
                                 f"recorded neurons ({inputs.recordings}) cannot each have one of "
                                 f"the {settings.n_rnn} RNN units (musim.sac.n_rnn)")
            train_env = _subset_env(full, train_speeds, speeds, env)
            constrained = _recordings_for(train_env, scaled, train_speeds, inputs.recordings)
            log.info("ηµSim: RNN units 0-%d follow the %d recorded neurons (weight %g)",
                     scaled.sizes["unit"] - 1, scaled.sizes["unit"], settings.nusim_weight)
        resume = Path(outputs.model).parent / "resume" / (
            f"{params['controller']}-{sha256_of_params(params)[:12]}.pt")
        agent, curves = train(
            lambda: _subset_env(full, train_speeds, speeds, env, env["terminate_distance"]),
            settings, recordings=constrained, eval_env=_subset_env(full, train_speeds, speeds, env),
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
    from motorloop.tasks.cycling import speed_splits
    from motorloop.train.musim_rollout import kinematic_mse, simulate
    from motorloop.train.sac import policy_from_checkpoint

    recordings = _recordings(inputs.recordings)
    speeds = _speeds(recordings, params["task"], inputs.recordings)
    splits = speed_splits(speeds, params["task"]["train_speeds"])
    env = _recorded_env(recordings, speeds, params["env"], inputs.recordings)
    try:
        policy = policy_from_checkpoint(inputs.model)
    except (ValueError, RuntimeError) as exc:
        raise InputError(inputs.model, "agent.policy", str(exc)) from exc
    if policy.n_obs != env.observation_space.shape[0]:
        raise InputError(inputs.model, "dims.n_obs", f"the controller observes {policy.n_obs} "
                         f"values, the environment gives {env.observation_space.shape[0]}")
    sim = simulate(policy, env, seed=params["seed"])
    ds = _activity(sim, recordings, speeds, splits, params["env"])
    ds.attrs.update(model=params["controller"], session=params["controller"], subject="model",
                    task="cycling", recordings=params["session"], delay_steps=env.delay_steps,
                    delay_ms=env.delay_steps * env.control_dt * 1000.0)
    write_artifact(ds, outputs[0], attrs_for("simulate_musim", params, inputs))
    log.info("activity %s; kinematic MSE per speed (cm2) %s", dict(ds["rates"].sizes),
             np.round(kinematic_mse(sim).values, 3).tolist())


def evaluate_musim(inputs, outputs, params):
    """Kinematic MSE (cm²) per controller, speed and split: the trained controller, the hand
    held still at its start, and the untrained controller of the same seed (the stage's quality
    bar)."""
    import pandas as pd

    from motorloop.tasks.cycling import kinematics_table
    from motorloop.train.musim_rollout import simulate

    recordings = _recordings(inputs.recordings)
    speeds = _speeds(recordings, params["task"], inputs.recordings)
    tables = []
    for (name, settings), path in zip(params["controllers"].items(), inputs.activity):
        activity = read_artifact(path, dims={"rates": ("condition", "time", "unit"),
                                             "hand": ("condition", "time", "axis")})
        env = _recorded_env(recordings, speeds, settings["env"], inputs.recordings)
        sac = _settings(settings["sac"])
        untrained = simulate(_untrained_policy(env, sac), env, seed=sac.seed)
        table = kinematics_table(activity, untrained, activity["speed_hz"].values,
                                 activity["split"].values)
        for row in table[table.level == "split"].itertuples():
            log.info("%s %s: trained %.3g cm2, hold still %.3g (ratio %.3f), untrained %.3g "
                     "(ratio %.4f)", name, row.split, row.trained, row.hold_still,
                     row.trained_vs_hold_still, row.untrained, row.trained_vs_untrained)
        tables.append(table.assign(controller=name))
    table = pd.concat(tables, ignore_index=True)
    table = table[["controller", *[c for c in table.columns if c != "controller"]]]
    ds = xr.Dataset.from_dataframe(table.rename_axis("row"))
    for name in ("trained", "hold_still", "untrained"):
        ds[name].attrs["units"] = "cm^2"
    write_table(ds, outputs.csv, outputs.nc, attrs_for("evaluate_musim", params, inputs))


def _finite(values: np.ndarray, path, field: str) -> None:
    """Raise an InputError naming the first NaN/inf entry of a (condition, time, ...) array."""
    bad = ~np.isfinite(values)
    if bad.any():
        condition, time = np.argwhere(bad)[0][:2]
        raise InputError(path, field, f"{int(bad.sum())} NaN/inf values, first at condition "
                         f"position {condition}, time index {time}")


def _on_activity_grid(activity: xr.Dataset, other: xr.Dataset, paths,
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


def _predictors(recordings: xr.Dataset, fields, path) -> xr.DataArray:
    """Recorded channels (e.g. EMG, hand position and velocity) side by side as ``unit``s."""
    parts = []
    for field in fields:
        if field not in recordings or recordings[field].dims[:2] != ("condition", "time") or (
                recordings[field].ndim != 3):
            raise InputError(path, field, "need a (condition, time, channel) variable for the "
                             "baseline (musim.analysis.baselines)")
        _finite(recordings[field].values, path, field)
        parts.append(recordings[field].values)
    values = np.concatenate(parts, axis=2)
    return xr.DataArray(values, dims=("condition", "time", "unit"),
                        coords={"condition": recordings["condition"].values})


def _openloop_rates(activity: xr.Dataset, path, activity_path) -> xr.DataArray:
    """The open-loop RNN's rates (``train_openloop``) on the simulation's grid."""
    openloop = read_artifact(path, dims={"rates": ("condition", "time", "unit")})
    openloop = _on_activity_grid(activity, openloop, (activity_path, path), blame="other")
    _finite(openloop["rates"].values, path, "rates")
    return openloop["rates"]


def compare_musim(inputs, outputs, params):
    """The µSim RNN activity against the recorded cycling neurons (P2 Fig. 2): CCA with
    inverse-CCA reconstruction, ridge LRA next to the baselines (the open-loop RNN, recorded
    EMG and kinematics), and Procrustes disparity, per split and over all speeds."""
    from motorloop.tasks.cycling import neural_fit_table

    neural = ("condition", "time", "unit")
    activity = read_artifact(inputs.activity, dims={"rates": neural, "split": ("condition",)})
    recordings = read_artifact(inputs.recordings, dims={"rates": neural})
    recordings = _on_activity_grid(activity, recordings, (inputs.activity, inputs.recordings))
    _finite(activity["rates"].values, inputs.activity, "rates")
    _finite(recordings["rates"].values, inputs.recordings, "rates")
    flat = int((recordings["rates"].std("time") == 0).sum())
    if flat:  # ridge_lra gives them NaN R², left out of the means over neurons
        log.info("LRA leaves out %d (condition, neuron) pairs without variance over time", flat)
    settings = params["analysis"]
    if _OPENLOOP in settings["baselines"]:
        raise InputError("config", f"musim.analysis.baselines.{_OPENLOOP}", "the open-loop "
                         "RNN's rows have this name: give the recorded baseline another")
    baselines = {_OPENLOOP: _openloop_rates(activity, inputs.openloop, inputs.activity)}
    baselines.update({name: _predictors(recordings, fields, inputs.recordings)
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
