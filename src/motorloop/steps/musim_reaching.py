"""Steps of the P2 µSim reaching stage (Fig. 5): train µSim on the recorded centre-out reaches,
simulate it, its training snapshots, the cycling µSim and a random µSim on them, score them all
and draw Figure 5.

The reaching recordings are one preprocessed centre-out session (``hand_pos``, ``rates``,
``hand_vel``: condition x time x channel, trial-averaged per target). The environment is the
cycling stage's (``musim.env``: the same model, reward and observation channels), so the cycling
µSim observes the reaching task exactly as it observed cycling; every target gets the same task
scalar (``musim.reaching.task_value``). The environment and policy helpers are the cycling
stage's (:mod:`motorloop.steps.musim`).
"""

from __future__ import annotations

import copy
import dataclasses
import logging
import os
from pathlib import Path

import numpy as np
import xarray as xr

from motorloop.errors import InputError
from motorloop.io.artifacts import read_artifact, write_artifact, write_table
from motorloop.steps._common import attrs_for
from motorloop.steps._musim import (
    activity_dataset,
    check_finite,
    on_activity_grid,
    predictors,
    read_recordings,
    recorded_env,
    sac_settings,
    subset_env,
    untrained_policy,
)

# the steps, one per rule
__all__ = [
    "evaluate_musim_reaching",
    "plot_musim_fig5",
    "simulate_musim_reaching",
    "train_musim_reaching",
]

log = logging.getLogger("motorloop")

SNAPSHOTS_FORMAT = "motorloop-musim-snapshots-1"
_NEURAL = ("condition", "time", "unit")
_SIMULATION = {"rates": _NEURAL, "hand": ("condition", "time", "axis"),
               "target": ("condition", "time", "axis"), "hand_start": ("condition", "axis")}


def _task_values(recordings: xr.Dataset, reaching: dict) -> np.ndarray:
    """One task scalar for every target (``musim.reaching.task_value``; see config.yaml)."""
    return np.full(recordings.sizes["condition"], float(reaching["task_value"]))


def _reaching_env(recordings: xr.Dataset, params, path):
    """Every recorded reach in one environment (no early termination)."""
    return recorded_env(recordings, _task_values(recordings, params["reaching"]), params["env"],
                        path)


# ---------------------------------------------------------------------------------------------
# training


def _snapshot_meta(snapshots: dict) -> dict:
    rounds = sorted(snapshots)
    return {"snapshot_rounds": rounds, "snapshot_policies": [snapshots[r] for r in rounds]}


def _saved_snapshots(resume: Path) -> dict:
    """The snapshots a killed run had kept, from its running checkpoint (none without one)."""
    from motorloop.train.sac import load_checkpoint

    if not resume.is_file():
        return {}
    meta = load_checkpoint(resume)["meta"]
    return dict(zip(meta.get("snapshot_rounds", []), meta.get("snapshot_policies", [])))


def _write_snapshots(path, snapshots: dict, curves: xr.Dataset) -> None:
    """Policy weights at each snapshot round, with that round's deterministic MSE (atomic)."""
    import torch

    path = Path(path)
    rounds = sorted(snapshots)
    eval_mse = [float(curves["eval_mse"].values[r - 1]) for r in rounds]
    tmp = path.with_name(f".{path.name}.tmp")
    torch.save({"format": SNAPSHOTS_FORMAT, "rounds": rounds, "eval_mse": eval_mse,
                "policies": [snapshots[r] for r in rounds]}, tmp)
    os.replace(tmp, path)


def train_musim_reaching(inputs, outputs, params):
    """Train µSim with SAC on every recorded reach, keeping its policy every ``eval_every``
    rounds (the snapshots: the sweep of controllers of Fig. 5e); resumable after a kill.

    The run goes from snapshot to snapshot through the cycling stage's resumable training
    (:func:`motorloop.train.sac.train` continued from its checkpoint, which gives the policy
    of one uninterrupted run); the checkpoint carries the snapshots kept so far, so a killed
    job resumes with them. The checkpoint's name hashes the rule's parameters, as in
    :func:`motorloop.steps.musim.train_musim`.
    """
    from motorloop.io.artifacts import sha256_of_params
    from motorloop.musim.reaching import snapshot_rounds
    from motorloop.train.sac import EpisodeReplay, save_checkpoint, train

    recordings = read_recordings(inputs.recordings)
    settings = sac_settings(params["sac"])
    env = params["env"]
    full = _reaching_env(recordings, params, inputs.recordings)
    values = _task_values(recordings, params["reaching"])
    every = list(range(full.n_conditions))
    resume = (Path(outputs.model).parent / "resume"
              / f"musim_reaching-{sha256_of_params(params)[:12]}.pt")
    meta = {"session": params["session"], "task_value": float(params["reaching"]["task_value"])}
    snapshots = _saved_snapshots(resume)
    stops = snapshot_rounds(settings.n_rounds, settings.eval_every)
    log.info("%d targets, task scalar %g; policy snapshots at rounds %s", full.n_conditions,
             meta["task_value"], stops)
    for stop in [*stops, settings.n_rounds]:
        if stop in snapshots:  # kept before the kill
            continue
        agent, curves = train(
            lambda: subset_env(full, every, values, env, env["terminate_distance"]),
            dataclasses.replace(settings, n_rounds=stop), eval_env=full, checkpoint=resume,
            meta={**meta, **_snapshot_meta(snapshots)})
        if stop < settings.n_rounds:
            snapshots[stop] = copy.deepcopy(agent.policy.state_dict())
    # the model file as the cycling stage's: networks, optimisers, curves, no replay buffer
    save_checkpoint(outputs.model, agent, EpisodeReplay(settings.buffer_episodes),
                    settings.n_rounds, {k: curves[k].values.tolist() for k in curves.data_vars},
                    meta)
    _write_snapshots(outputs.snapshots, snapshots, curves)
    os.remove(resume)
    curves.attrs.update(session=params["session"], snapshot_rounds=list(stops) or "none")
    write_artifact(curves, outputs.curves, attrs_for("train_musim_reaching", params, inputs))
    log.info("final deterministic MSE on the reaches %.3g cm2 after %d rounds",
             float(curves["eval_mse"][-1]), curves.sizes["round"])


# ---------------------------------------------------------------------------------------------
# simulation


def _trained_policy(path):
    from motorloop.train.sac import policy_from_checkpoint

    try:
        return policy_from_checkpoint(path)
    except (ValueError, RuntimeError) as exc:
        raise InputError(path, "agent.policy", str(exc)) from exc


def _snapshot_policies(model, path) -> list:
    """(round, policy) of every snapshot: the trained policy's networks with its weights."""
    import torch

    base = _trained_policy(model)
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises several types for unreadable files
        raise InputError(path, "file", f"not a readable snapshot file ({exc})") from exc
    if not isinstance(state, dict) or state.get("format") != SNAPSHOTS_FORMAT:
        raise InputError(path, "format", f"not a µSim snapshot file ({SNAPSHOTS_FORMAT})")
    policies = []
    for rnd, weights in zip(state["rounds"], state["policies"]):
        policy = copy.deepcopy(base)
        try:
            policy.load_state_dict(weights)
        except RuntimeError as exc:
            raise InputError(path, f"policies[round {rnd}]", str(exc)) from exc
        policies.append((int(rnd), policy))
    return policies


def _controllers(controller: str, inputs, env, params) -> list:
    """(round of the reaching training or NaN, policy) of one controller (snapshots: many)."""
    if controller == "reaching":
        return [(params["sac"]["n_rounds"], _trained_policy(inputs.model))]
    if controller == "snapshots":
        return _snapshot_policies(inputs.model, inputs.snapshots)
    if controller == "cycling":
        return [(np.nan, _trained_policy(inputs.model))]
    if controller == "random":  # the reaching run's start: its seed, widths and sizes
        return [(0, untrained_policy(env, sac_settings(params["sac"])))]
    raise InputError("config", "controller", f"unknown µSim controller {controller!r}")


def _simulated(policy, env, recordings, params, model_path) -> xr.Dataset:
    """One controller on every reach, in the recordings' (condition, time, unit) schema."""
    from motorloop.train.musim_rollout import simulate

    if policy.n_obs != env.observation_space.shape[0]:
        raise InputError(model_path, "dims.n_obs", f"the controller observes {policy.n_obs} "
                         f"values, the reaching environment gives "
                         f"{env.observation_space.shape[0]} (musim.env.channels)")
    sim = simulate(policy, env, seed=params["seed"])
    values = _task_values(recordings, params["reaching"])
    # the cycling schema's speed and split do not apply to the reaches: the task scalar does
    ds = activity_dataset(sim, recordings, values, ["reaching"] * values.size, params["env"])
    ds = ds.drop_vars(["speed_hz", "split"])
    ds["task_value"] = ("condition", values)
    return ds


def simulate_musim_reaching(inputs, outputs, params):
    """One controller (deterministic) on every recorded reach: RNN rates, hand paths,
    excitations; the snapshots of the reaching training along a leading ``round`` dim."""
    from motorloop.train.musim_rollout import kinematic_mse

    controller = params["controller"]
    recordings = read_recordings(inputs.recordings)
    env = _reaching_env(recordings, params, inputs.recordings)
    model_path = getattr(inputs, "model", "config")
    runs = [(rnd, _simulated(policy, env, recordings, params, model_path))
            for rnd, policy in _controllers(controller, inputs, env, params)]
    if controller == "snapshots":
        ds = xr.concat([sim for _, sim in runs], dim="round")
        ds = ds.assign_coords(round=[rnd for rnd, _ in runs])
    else:
        ds = runs[0][1]
        if np.isfinite(runs[0][0]):  # the cycling µSim is no round of the reaching run
            ds.attrs["round"] = float(runs[0][0])
    ds.attrs.update(model=f"musim_{controller}", controller=controller, session="musim",
                    subject="model", task="reaching", recordings=params["session"])
    write_artifact(ds, outputs[0], attrs_for("simulate_musim_reaching", params, inputs))
    for rnd, sim in runs:
        log.info("%s (round %s): kinematic MSE %.3g cm2 over the %d reaches", controller, rnd,
                 float(kinematic_mse(sim).mean()), sim.sizes["condition"])


# ---------------------------------------------------------------------------------------------
# evaluation


def _read_controllers(inputs, recordings: xr.Dataset) -> tuple[list, xr.Dataset]:
    """Every simulated controller as a :class:`~motorloop.musim.reaching.Controller`,
    and the recordings on their conditions and time grid."""
    from motorloop.musim.reaching import Controller

    controllers, grid = [], None
    for kind in ("reaching", "cycling", "random"):
        path = inputs[kind]
        ds = read_artifact(path, dims=_SIMULATION)
        grid = on_activity_grid(ds, recordings, (path, inputs.recordings))
        check_finite(ds["rates"].values, path, "rates")
        controllers.append(Controller(kind, kind, float(ds.attrs.get("round", np.nan)), ds))
    if "snapshots" in inputs.keys():  # noqa: SIM118  (a Namedlist: `in` looks at its values)
        path = inputs.snapshots
        snaps = read_artifact(path, dims={k: ("round", *v) for k, v in _SIMULATION.items()})
        for rnd in snaps["round"].values:
            ds = snaps.sel(round=rnd)
            on_activity_grid(ds, recordings, (path, inputs.recordings))
            check_finite(ds["rates"].values, path, "rates")
            controllers.append(Controller(f"round_{int(rnd):04d}", "snapshot", float(rnd), ds))
    return controllers, grid


def evaluate_musim_reaching(inputs, outputs, params):
    """Kinematic MSE of every controller on the reaches (cross-task: reaching vs cycling vs
    random µSim), CCA and per-condition LRA against the recorded neurons next to the
    kinematics model, and Procrustes disparity against kinematic MSE across controllers."""
    from motorloop.musim.reaching import mse_disparity_relation, reaching_table

    recordings = read_artifact(inputs.recordings, dims={"rates": _NEURAL})
    controllers, recordings = _read_controllers(inputs, recordings)
    check_finite(recordings["rates"].values, inputs.recordings, "rates")
    settings, reaching = params["analysis"], params["reaching"]
    # on the recordings' time grid, which the movement period is selected from
    baselines = {name: predictors(recordings, fields, inputs.recordings)
                 .assign_coords(time=recordings["time"].values)
                 for name, fields in reaching["baselines"].items()}
    try:
        table = reaching_table(controllers, recordings["rates"], baselines,
                               reaching["movement_window_s"], n_pcs=settings["n_pcs"],
                               n_reconstructed=settings["n_reconstructed"],
                               ridge_alpha=settings["ridge_alpha"],
                               equalise=settings["procrustes_equalise"])
    except ValueError as exc:  # too few units, samples or time points for the analysis
        raise InputError(f"{inputs.reaching} vs {inputs.recordings}", "rates", str(exc)) from exc
    relation = mse_disparity_relation(table)
    for row in table.itertuples():
        log.info("%s (%s, round %s): MSE %.4g cm2 (%.3g of holding still), CCA R2 %.3f, "
                 "LRA R2 %.3f, disparity %.3f", row.model, row.kind, row.round,
                 row.kinematic_mse, row.mse_vs_hold_still, row.cca_r2, row.lra_r2,
                 row.procrustes_disparity)
    log.info("kinematic MSE vs Procrustes disparity over the reaching training's %d "
             "controllers: Spearman rho %.3f (p %.3g)", relation["n"], relation["rho"],
             relation["p"])
    ds = xr.Dataset.from_dataframe(table.rename_axis("row"))
    ds["kinematic_mse"].attrs["units"] = "cm^2"
    ds.attrs.update({f"mse_disparity_{k}": v for k, v in relation.items()})
    write_table(ds, outputs.csv, outputs.nc, attrs_for("evaluate_musim_reaching", params, inputs))


# ---------------------------------------------------------------------------------------------
# figure


def plot_musim_fig5(inputs, outputs, params):
    """Fig. 5: the reaches, the neural fit of each model, disparity against kinematic MSE
    across controllers, and the cross-task kinematic MSE."""
    from motorloop.musim.figures.reaching import fig5_data, plot_fig5
    from motorloop.figures.style import save_figure

    table = read_artifact(inputs.table, dims={"kinematic_mse": ("row",)})
    activity = read_artifact(inputs.activity, dims={"hand_pos": ("condition", "time",
                                                                 "hand_pos_channel")})
    recordings = read_artifact(inputs.recordings, dims={"hand_pos": ("condition", "time",
                                                                     "hand_pos_channel")})
    data = fig5_data(table, activity, recordings)
    write_artifact(data, outputs.data, attrs_for("plot_musim_fig5", params, inputs))
    save_figure(plot_fig5(data), outputs.png)
