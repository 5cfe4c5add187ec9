"""The P2 centre-out reaching task (Fig. 5): the controllers compared and their score table.

The paper trains µSim on the 8 recorded reaches and compares its RNN with the recorded neurons
(CCA; ridge LRA fitted per condition, next to a kinematics-based model), relates the Procrustes
disparity of several controllers to their kinematic MSE, and tests the cycling-trained µSim and a
randomly initialised one on reaching (cross-task generalisation). Here the controllers are the
reaching µSim, the policies it passed through during training (snapshots), the cycling µSim and
the random µSim; every one is scored in the same way, so the relation between kinematic accuracy
and neural disparity runs over a real sweep of controllers.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
import xarray as xr

__all__ = ["KINDS", "SWEEP", "Controller", "lra_r2", "movement_period", "mse_disparity_relation",
           "reaching_env", "reaching_table", "simulate_reaching", "snapshot_rounds",
           "task_values"]

# controller kinds, in the table's order: the trained reaching µSim, the cycling µSim tested on
# reaching, the random µSim (the cross-task comparison), the training snapshots, the other models
KINDS = ("reaching", "cycling", "random", "snapshot", "baseline")
# the controllers of the reaching training, from its random start to its end: the sweep over
# which disparity is related to kinematic MSE (the paper's controllers were trained on reaching)
SWEEP = ("random", "snapshot", "reaching")


@dataclass(frozen=True)
class Controller:
    """One controller simulated on the reaching conditions.

    Attributes
    ----------
    name : str
        Its row label (``reaching``, ``cycling``, ``random``, ``round_0025`` ...).
    kind : str
        One of :data:`KINDS`.
    round : float
        Training rounds of the reaching µSim behind it (0: untrained; NaN: not the reaching run).
    activity : xarray.Dataset
        Its simulation: ``rates`` (condition, time, unit), ``hand``, ``target`` (condition, time,
        axis; m) and ``hand_start`` (condition, axis; m), as
        :func:`motorloop.train.musim_rollout.simulate` writes them.
    """

    name: str
    kind: str
    round: float
    activity: xr.Dataset


def task_values(recordings: xr.Dataset, task_value: float) -> np.ndarray:
    """One task scalar for every target (``musim.reaching.task_value``; see config.yaml)."""
    return np.full(recordings.sizes["condition"], float(task_value))


def reaching_env(recordings: xr.Dataset, env: dict, task_value: float, path):
    """Every recorded reach in one environment (no early termination): the cycling stage's
    environment (``musim.env``), so the cycling µSim observes the reaches exactly as it
    observed cycling."""
    # imported here: the workflow imports this module to plan the run (snapshot_rounds)
    from motorloop.musim.environments import recorded_env

    return recorded_env(recordings, task_values(recordings, task_value), env, path)


def simulate_reaching(policy, env, recordings: xr.Dataset, task_value: float, env_settings: dict,
                      seed: int, model_path) -> xr.Dataset:
    """One controller on every reach, in the recordings' (condition, time, unit) schema, with
    the task scalar of each condition instead of the cycling schema's speed and split.

    Raises
    ------
    InputError
        Naming ``model_path`` if the controller observes another number of values than the
        reaching environment gives.
    """
    from motorloop.musim.activity import activity_dataset
    from motorloop.musim.environments import check_observation
    from motorloop.train.musim_rollout import simulate

    check_observation(policy, env, model_path, "the reaching environment",
                      " (musim.env.channels)")
    sim = simulate(policy, env, seed=seed)
    values = task_values(recordings, task_value)
    # the cycling schema's speed and split do not apply to the reaches: the task scalar does
    ds = activity_dataset(sim, recordings, values, ["reaching"] * values.size, env_settings)
    ds = ds.drop_vars(["speed_hz", "split"])
    ds["task_value"] = ("condition", values)
    return ds


def snapshot_rounds(n_rounds: int, every: int) -> list[int]:
    """The rounds at which the reaching training keeps its policy: every ``every`` rounds
    before the last (the last is the trained µSim itself; ``every`` 0: none)."""
    if every <= 0:
        return []
    return list(range(every, n_rounds, every))


def movement_period(data: xr.DataArray, window_s: Sequence) -> xr.DataArray:
    """``data`` on the time points within ``[start, end]`` s (``end`` None: to the end).

    Raises
    ------
    ValueError
        If fewer than 2 time points remain.
    """
    start, end = window_s
    inside = data["time"] >= start
    if end is not None:
        inside &= data["time"] <= end
    if int(inside.sum()) < 2:
        raise ValueError(f"the window {list(window_s)} s holds {int(inside.sum())} of the time "
                         f"points {data['time'].values[[0, -1]].tolist()} s; need at least 2")
    return data.isel(time=np.flatnonzero(inside.values))


def lra_r2(source: xr.DataArray, recorded: xr.DataArray, ridge_alpha: float) -> float:
    """Ridge LRA fitted separately on each condition (P2 §3.16, reaching): the R² of each
    neuron within its condition, averaged over neurons (units without variance left out),
    then over conditions."""
    from motorloop.analysis.lra import ridge_lra

    per_neuron = ridge_lra(source, recorded, "per_condition", ridge_alpha)["r2_per_neuron"]
    return float(per_neuron.mean("unit", skipna=True).mean("condition"))


def _network_scores(rates: xr.DataArray, recorded: xr.DataArray, n_pcs: int,
                    n_reconstructed: int, ridge_alpha: float, equalise: str) -> dict:
    from motorloop.analysis.cca import inverse_cca
    from motorloop.analysis.procrustes import procrustes_disparity

    return {"cca_r2": float(inverse_cca(rates, recorded, n_pcs, n_reconstructed)["r2_total"]),
            "lra_r2": lra_r2(rates, recorded, ridge_alpha),
            "procrustes_disparity": float(procrustes_disparity(recorded, rates, equalise)
                                          ["mean_disparity"])}


def reaching_table(controllers: Sequence[Controller], recorded: xr.DataArray,
                   baselines: Mapping[str, xr.DataArray], window_s: Sequence, *, n_pcs: int,
                   n_reconstructed: int, ridge_alpha: float,
                   equalise: str = "auto") -> pd.DataFrame:
    """Kinematic and neural scores of every controller on the reaching conditions.

    * ``kinematic_mse``: the mean over conditions of the squared hand - target distance over
      the whole episode (cm², P2 §3.3); ``mse_vs_hold_still``: its ratio to the hand held still
      at its start (the row ``hold_still``).
    * ``cca_r2``: inverse-CCA reconstruction of the top ``n_reconstructed`` recorded PCs from
      ``n_pcs`` PCs of the network, all conditions together
      (:func:`motorloop.analysis.cca.inverse_cca`).
    * ``lra_r2``: :func:`lra_r2`, for the network and for each baseline (e.g. the recorded
      kinematics, the paper's kinematics-based model of motor cortex).
    * ``procrustes_disparity``: per condition, unit counts equalised by ``equalise``
      (:func:`motorloop.analysis.procrustes.procrustes_disparity`), averaged over conditions.

    The neural scores use the time points in ``window_s`` (the movement period).

    Parameters
    ----------
    controllers : sequence of Controller
        The simulated controllers, all on the recordings' conditions and time grid.
    recorded : xarray.DataArray
        Recorded rates (condition, time, unit).
    baselines : mapping of str to xarray.DataArray
        LRA-only predictors (condition, time, unit) on the same grid.
    window_s : (float, float or None)
        Start and end (s, the recordings' time) of the analysed period.
    n_pcs, n_reconstructed, ridge_alpha, equalise
        As in :func:`motorloop.musim.cycling.neural_fit_table` (paper: 10, 3, 5e-2, auto).

    Returns
    -------
    pandas.DataFrame
        One row per controller, in :data:`KINDS` order (snapshots by round), then
        ``hold_still`` and one row per baseline (kind ``baseline``); columns ``model, kind,
        round, kinematic_mse, mse_vs_hold_still, cca_r2, lra_r2, procrustes_disparity``; NaN
        where a score does not apply.
    """
    from motorloop.train.musim_rollout import hold_still_mse, kinematic_mse

    if not controllers:
        raise ValueError("need at least one controller")
    order = sorted(controllers, key=lambda c: (KINDS.index(c.kind), c.round))
    target = movement_period(recorded, window_s)
    rows = []
    for c in order:
        rates = movement_period(c.activity["rates"], window_s)
        rows.append({"model": c.name, "kind": c.kind, "round": c.round,
                     "kinematic_mse": float(kinematic_mse(c.activity).mean()),
                     **_network_scores(rates, target, n_pcs, n_reconstructed, ridge_alpha,
                                       equalise)})
    # the hand held still: the same start pose for every controller (the path's first point)
    rows.append({"model": "hold_still", "kind": "baseline", "round": np.nan,
                 "kinematic_mse": float(hold_still_mse(order[0].activity).mean())})
    for name, source in baselines.items():
        rows.append({"model": name, "kind": "baseline", "round": np.nan,
                     "lra_r2": lra_r2(movement_period(source, window_s), target, ridge_alpha)})
    table = pd.DataFrame(rows, columns=["model", "kind", "round", "kinematic_mse", "cca_r2",
                                        "lra_r2", "procrustes_disparity"])
    hold = table.loc[table.model == "hold_still", "kinematic_mse"].item()
    table.insert(4, "mse_vs_hold_still", table.kinematic_mse / hold)
    return table


def mse_disparity_relation(table: pd.DataFrame) -> dict:
    """Spearman correlation of kinematic MSE and Procrustes disparity over the controllers of
    the reaching training (:data:`SWEEP`), the relation of P2 Fig. 5e (the paper: lower MSE,
    lower disparity, i.e. rho > 0). NaN below 3 controllers."""
    from scipy.stats import spearmanr

    sweep = table[table.kind.isin(SWEEP)]
    if len(sweep) < 3:
        return {"rho": np.nan, "p": np.nan, "n": len(sweep)}
    result = spearmanr(sweep.kinematic_mse, sweep.procrustes_disparity)
    return {"rho": float(result.statistic), "p": float(result.pvalue), "n": len(sweep)}
