"""Steps of the P2 µSim reaching stage (Fig. 5): train µSim on the recorded centre-out reaches,
simulate it, its training snapshots, the cycling µSim and a random µSim on them, score them all
and draw Figure 5.

The reaching recordings are one preprocessed centre-out session (``hand_pos``, ``rates``,
``hand_vel``: condition x time x channel, trial-averaged per target). The environment is the
cycling stage's (``musim.env``: the same model, reward and observation channels), so the cycling
µSim observes the reaching task exactly as it observed cycling; every target gets the same task
scalar (``musim.reaching.task_value``). The science is in :mod:`motorloop.musim.reaching` and
:mod:`motorloop.musim.snapshots`.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

import numpy as np
import xarray as xr

from motorloop.errors import InputError
from motorloop.io.artifacts import read_artifact, write_artifact, write_table
from motorloop.musim.activity import check_finite, on_activity_grid, predictors
from motorloop.steps._common import attrs_for
from motorloop.steps._musim import read_policy, read_recordings

# the steps, one per rule
__all__ = [
    "evaluate_musim_reaching",
    "plot_musim_fig5",
    "simulate_musim_reaching",
    "train_musim_reaching",
]

log = logging.getLogger("motorloop")

_NEURAL = ("condition", "time", "unit")
_SIMULATION = {"rates": _NEURAL, "hand": ("condition", "time", "axis"),
               "target": ("condition", "time", "axis"), "hand_start": ("condition", "axis")}


# ---------------------------------------------------------------------------------------------
# training


def train_musim_reaching(inputs, outputs, params):
    """Train µSim with SAC on every recorded reach, keeping its policy every ``eval_every``
    rounds (the snapshots: the sweep of controllers of Fig. 5e); resumable after a kill
    (:func:`motorloop.musim.snapshots.train_with_snapshots`). The checkpoint's name hashes the
    rule's parameters, as in :func:`motorloop.steps.musim.train_musim`.
    """
    from motorloop.io.artifacts import sha256_of_params
    from motorloop.musim.environments import sac_settings
    from motorloop.musim.reaching import reaching_env, snapshot_rounds, task_values
    from motorloop.musim.snapshots import save_snapshots, train_with_snapshots
    from motorloop.train.sac import EpisodeReplay, save_checkpoint

    recordings = read_recordings(inputs.recordings)
    settings = sac_settings(params["sac"])
    task_value = params["reaching"]["task_value"]
    full = reaching_env(recordings, params["env"], task_value, inputs.recordings)
    resume = (Path(outputs.model).parent / "resume"
              / f"musim_reaching-{sha256_of_params(params)[:12]}.pt")
    meta = {"session": params["session"], "task_value": float(task_value)}
    stops = snapshot_rounds(settings.n_rounds, settings.eval_every)
    log.info("%d targets, task scalar %g; policy snapshots at rounds %s", full.n_conditions,
             meta["task_value"], stops)
    agent, curves, snapshots = train_with_snapshots(
        full, task_values(recordings, task_value), settings, params["env"], stops, resume, meta)
    # the model file as the cycling stage's: networks, optimisers, curves, no replay buffer
    save_checkpoint(outputs.model, agent, EpisodeReplay(settings.buffer_episodes),
                    settings.n_rounds, {k: curves[k].values.tolist() for k in curves.data_vars},
                    meta)
    save_snapshots(outputs.snapshots, snapshots, curves)
    os.remove(resume)
    curves.attrs.update(session=params["session"], snapshot_rounds=list(stops) or "none")
    write_artifact(curves, outputs.curves, attrs_for("train_musim_reaching", params, inputs))
    log.info("final deterministic MSE on the reaches %.3g cm2 after %d rounds",
             float(curves["eval_mse"][-1]), curves.sizes["round"])


# ---------------------------------------------------------------------------------------------
# simulation


def _controllers(controller: str, inputs, env, params) -> list:
    """(round of the reaching training or NaN, policy) of one controller (snapshots: many)."""
    from motorloop.musim.environments import sac_settings, untrained_policy
    from motorloop.musim.snapshots import load_snapshot_policies

    if controller == "reaching":
        return [(params["sac"]["n_rounds"], read_policy(inputs.model))]
    if controller == "snapshots":
        return load_snapshot_policies(read_policy(inputs.model), inputs.snapshots)
    if controller == "cycling":
        return [(np.nan, read_policy(inputs.model))]
    if controller == "random":  # the reaching run's start: its seed, widths and sizes
        return [(0, untrained_policy(env, sac_settings(params["sac"])))]
    raise InputError("config", "controller", f"unknown µSim controller {controller!r}")


def simulate_musim_reaching(inputs, outputs, params):
    """One controller (deterministic) on every recorded reach: RNN rates, hand paths,
    excitations; the snapshots of the reaching training along a leading ``round`` dim."""
    from motorloop.musim.reaching import reaching_env, simulate_reaching
    from motorloop.train.musim_rollout import kinematic_mse

    controller = params["controller"]
    recordings = read_recordings(inputs.recordings)
    task_value = params["reaching"]["task_value"]
    env = reaching_env(recordings, params["env"], task_value, inputs.recordings)
    model_path = getattr(inputs, "model", "config")
    runs = [(rnd, simulate_reaching(policy, env, recordings, task_value, params["env"],
                                    params["seed"], model_path))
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
    from motorloop.figures.style import save_figure
    from motorloop.musim.figures.reaching import fig5_data, plot_fig5

    table = read_artifact(inputs.table, dims={"kinematic_mse": ("row",)})
    activity = read_artifact(inputs.activity, dims={"hand_pos": ("condition", "time",
                                                                 "hand_pos_channel")})
    recordings = read_artifact(inputs.recordings, dims={"hand_pos": ("condition", "time",
                                                                     "hand_pos_channel")})
    data = fig5_data(table, activity, recordings)
    write_artifact(data, outputs.data, attrs_for("plot_musim_fig5", params, inputs))
    save_figure(plot_fig5(data), outputs.png)
