"""The reaching µSim's training snapshots (P2 Fig. 5e): its policy every ``eval_every`` rounds,
the sweep of controllers over which Procrustes disparity is related to kinematic MSE.

The run goes from snapshot to snapshot through the cycling stage's resumable training
(:func:`motorloop.train.sac.train` continued from its checkpoint, which gives the policy of one
uninterrupted run); the checkpoint carries the snapshots kept so far, so a killed job resumes
with them. The snapshots file holds the policy weights of each snapshot round with that round's
deterministic MSE.
"""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path

import xarray as xr

from motorloop.errors import InputError
from motorloop.io.checkpoints import load_checkpoint, save_checkpoint
from motorloop.musim.environments import subset_env
# the module, not its functions: sac.train is looked up when it runs (tests stand in for it)
from motorloop.train import sac

__all__ = ["SNAPSHOTS_FORMAT", "load_snapshot_policies", "save_snapshots",
           "train_with_snapshots"]

SNAPSHOTS_FORMAT = "motorloop-musim-snapshots-1"


def _snapshot_meta(snapshots: dict) -> dict:
    rounds = sorted(snapshots)
    return {"snapshot_rounds": rounds, "snapshot_policies": [snapshots[r] for r in rounds]}


def _saved_snapshots(resume: Path) -> dict:
    """The snapshots a killed run had kept, from its running checkpoint (none without one)."""
    if not resume.is_file():
        return {}
    meta = sac.load_checkpoint(resume)["meta"]
    return dict(zip(meta.get("snapshot_rounds", []), meta.get("snapshot_policies", [])))


def train_with_snapshots(full, task_values, settings: sac.SACSettings, env: dict,
                         stops: list[int], resume: Path, meta: dict) -> tuple:
    """Train µSim with SAC on every condition of ``full``, keeping its policy at each round of
    ``stops`` (:func:`motorloop.musim.reaching.snapshot_rounds`); resumable after a kill.

    Parameters
    ----------
    full : MuSimEnv
        Every recorded reach (the evaluation env; training envs are copies of it that end an
        episode at ``env["terminate_distance"]``).
    task_values : ndarray
        The task scalar of each condition.
    settings : SACSettings
    env : dict
        The ``musim.env`` block.
    stops : list of int
        The snapshot rounds, below ``settings.n_rounds``.
    resume : Path
        The running checkpoint (kept between the stages; the caller removes it at the end).
    meta : dict
        Stored in the checkpoints.

    Returns
    -------
    agent : SACAgent
        The trained agent after ``settings.n_rounds`` rounds.
    curves : xarray.Dataset
        Its training curves.
    snapshots : dict of int to dict
        Round -> policy state dict.
    """
    every = list(range(full.n_conditions))
    snapshots = _saved_snapshots(resume)
    for stop in [*stops, settings.n_rounds]:
        if stop in snapshots:  # kept before the kill
            continue
        agent, curves = sac.train(
            lambda: subset_env(full, every, task_values, env, env["terminate_distance"]),
            dataclasses.replace(settings, n_rounds=stop), eval_env=full, checkpoint=resume,
            meta={**meta, **_snapshot_meta(snapshots)})
        if stop < settings.n_rounds:
            snapshots[stop] = copy.deepcopy(agent.policy.state_dict())
    return agent, curves, snapshots


def save_snapshots(path, snapshots: dict, curves: xr.Dataset) -> None:
    """Policy weights at each snapshot round, with that round's deterministic MSE (atomic)."""
    rounds = sorted(snapshots)
    eval_mse = [float(curves["eval_mse"].values[r - 1]) for r in rounds]
    save_checkpoint(path, {"rounds": rounds, "eval_mse": eval_mse,
                           "policies": [snapshots[r] for r in rounds]}, SNAPSHOTS_FORMAT)


def load_snapshot_policies(base, path) -> list:
    """(round, policy) of every snapshot of the file ``path``: copies of the trained policy
    ``base`` (its networks) with each snapshot's weights.

    Raises
    ------
    InputError
        Naming the file, if it is not a snapshots file or its weights do not fit ``base``.
    """
    try:
        state = load_checkpoint(path, SNAPSHOTS_FORMAT, "µSim snapshot file")
    except ValueError as exc:
        raise InputError(path, "format", str(exc)) from exc
    policies = []
    for rnd, weights in zip(state["rounds"], state["policies"]):
        policy = copy.deepcopy(base)
        try:
            policy.load_state_dict(weights)
        except RuntimeError as exc:
            raise InputError(path, f"policies[round {rnd}]", str(exc)) from exc
        policies.append((int(rnd), policy))
    return policies
