"""Episodes of the µSim controller in :class:`~motorloop.envs.musim.MuSimEnv` copies, in lockstep.

:func:`run_episodes` steps several environments together and runs the policy on all of them in
one batched call per control step, carrying each one's RNN state from its episode's start. It
serves both SAC's data collection (stochastic actions) and :func:`simulate`, which records the
deterministic controller's kinematics and activity on each condition for analysis
(P2 §3.3 kinematic MSE; the RNN activity that CCA, LRA, jPCA and Procrustes compare).

Alignment: step ``t`` of an episode reads observation ``obs[t]`` (``obs[0]`` from ``reset``),
the policy's activity ``rates[t]`` produces ``action[t]``, and the env scores the hand after the
step against ``target[t]`` (the target the observation showed; see :mod:`motorloop.envs.musim`),
giving ``reward[t]`` and ``distance[t]``. ``obs`` has one row more than the steps: the observation
after the last step (the bootstrap state of a truncated episode).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch
import xarray as xr

from motorloop.models.musim_controller import MuSimPolicy

__all__ = ["Episode", "hold_still_mse", "kinematic_mse", "run_episodes", "simulate"]

M2_TO_CM2 = 1e4


@dataclass
class Episode:
    """One episode (``L`` steps) as the replay buffer stores it, plus what analysis records.

    Attributes
    ----------
    obs : ndarray (L + 1, n_obs) float32
    actions : ndarray (L, n_actions) float32
    rewards : ndarray (L,) float32
    terminated : bool
        Ended by the env's termination rule (no bootstrap) rather than by the path's end.
    condition : int
    distance : ndarray (L,)
        Hand - target distance on the tracked axes after each step (m).
    hand, target : ndarray (L, n_axes) or None
        Hand after each step and the target it was scored against (m), tracked axes.
    hand_start : ndarray (n_axes,) or None
        The hand at reset.
    rates : ndarray (L, n_rnn) or None
        RNN activity at each step (recorded on request).
    states : ndarray (L + 1, n_obs) or None
        Beside each row of ``obs``, the observation the env would give without its sensory
        delay (equal to ``obs`` without delay): what a critic that sees the present state reads
        (``SACSettings.critic_input``) and what the delay experiment compares the RNN with.
    """

    obs: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    terminated: bool
    condition: int
    distance: np.ndarray
    hand: np.ndarray | None = None
    target: np.ndarray | None = None
    hand_start: np.ndarray | None = None
    rates: np.ndarray | None = None
    states: np.ndarray | None = None

    @property
    def length(self) -> int:
        return int(self.actions.shape[0])

    def kinematic_mse(self) -> float:
        """Mean squared hand - target distance over the episode, cm^2 (P2 §3.3)."""
        return float(np.mean(np.square(self.distance)) * M2_TO_CM2)


def _hand(env) -> np.ndarray:
    return env.data.site_xpos[env.hand_site][list(env.targets.axes)].copy()


@torch.no_grad()
def run_episodes(policy: MuSimPolicy, envs: Sequence, resets: Sequence[dict], *,
                 deterministic: bool = False, generator: torch.Generator | None = None,
                 record: bool = False) -> list[Episode]:
    """Run one episode in each env, all stepped in lockstep with one batched policy call a step.

    Parameters
    ----------
    policy : MuSimPolicy
    envs : sequence of MuSimEnv
        Same observation and action sizes as the policy.
    resets : sequence of dict
        ``env.reset`` keyword arguments, one per env (``seed``, ``options``).
    deterministic : bool
        Squashed mean actions (evaluation) instead of samples.
    generator : torch.Generator, optional
        Source of the action noise (all envs draw from it, every step, finished or not, so the
        draws do not depend on when episodes end).
    record : bool
        Also keep hand, target and RNN activity.

    Returns
    -------
    list of Episode, in env order.
    """
    if len(envs) != len(resets) or not envs:
        raise ValueError(f"need one reset per env, got {len(envs)} envs and {len(resets)} resets")
    n = len(envs)
    obs_rows, infos = zip(*(env.reset(**kw) for env, kw in zip(envs, resets)))
    logs = [{"obs": [o], "act": [], "rew": [], "dist": [], "hand": [], "target": [],
             "rates": [], "states": [info["state"]], "scored": info["target"],
             "terminated": False} for o, info in zip(obs_rows, infos)]
    starts = [_hand(env) if record else None for env in envs]
    axes = [list(env.targets.axes) for env in envs]
    active = np.ones(n, dtype=bool)
    obs = torch.as_tensor(np.stack(obs_rows))
    h = policy.initial_state(n)
    while active.any():
        out = policy(obs[:, None], h)
        action = policy.deterministic(out) if deterministic else policy.sample(out, generator)[0]
        action = action[:, 0].numpy()
        h = out.h
        rates = out.rates[:, 0].numpy()
        new_obs = obs.numpy().copy()
        for i in np.flatnonzero(active):
            o, r, terminated, truncated, info = envs[i].step(action[i])
            log = logs[i]
            log["act"].append(action[i].copy())
            log["rew"].append(r)
            log["dist"].append(info["distance"])
            if record:
                log["hand"].append(_hand(envs[i]))
                log["target"].append(log["scored"][axes[i]])
                log["rates"].append(rates[i].copy())
            log["states"].append(info["state"])
            log["scored"] = info["target"]
            log["obs"].append(o)
            new_obs[i] = o
            if terminated or truncated:
                active[i] = False
                log["terminated"] = bool(terminated)
        obs = torch.as_tensor(new_obs)
    episodes = []
    for i, log in enumerate(logs):
        episodes.append(Episode(
            obs=np.asarray(log["obs"], np.float32), actions=np.asarray(log["act"], np.float32),
            rewards=np.asarray(log["rew"], np.float32), terminated=log["terminated"],
            condition=int(infos[i]["condition"]), distance=np.asarray(log["dist"]),
            hand=np.asarray(log["hand"]) if record else None,
            target=np.asarray(log["target"]) if record else None, hand_start=starts[i],
            rates=np.asarray(log["rates"], np.float32) if record else None,
            states=np.asarray(log["states"], np.float32)))
    return episodes


def _padded(rows: list[np.ndarray], width: int) -> np.ndarray:
    out = np.full((len(rows), width) + rows[0].shape[1:], np.nan)
    for k, r in enumerate(rows):
        out[k, : r.shape[0]] = r
    return out


def simulate(policy: MuSimPolicy, env, conditions: Sequence[int] | None = None, *,
             deterministic: bool = True, seed: int = 0) -> xr.Dataset:
    """The controller on each condition: kinematics, excitations and RNN activity.

    Parameters
    ----------
    policy : MuSimPolicy
    env : MuSimEnv
    conditions : sequence of int, optional
        Default: all of the env's conditions.
    deterministic : bool
        Squashed mean actions (default) or samples from ``seed``.
    seed : int
        Seed of each reset (initial-pose noise, if the env has any) and of the action noise.

    Returns
    -------
    xarray.Dataset
        ``hand``, ``target`` (condition, time, axis; m), ``hand_start`` (condition, axis),
        ``excitation`` (condition, time, muscle), ``rates`` (condition, time, unit),
        ``state`` (condition, time, feature): the observation without sensory delay at the step
        whose ``rates`` it sits beside,
        ``reward``, ``distance`` (condition, time; m), ``steps`` (condition,); time in s after the
        episode's start (``time = (t + 1) dt`` for step t, when the hand is scored). Episodes
        shorter than the longest are padded with NaN.
    """
    conditions = list(range(env.n_conditions)) if conditions is None else [int(c) for c in
                                                                            conditions]
    gen = torch.Generator().manual_seed(int(seed))
    episodes = [run_episodes(policy, [env], [{"seed": int(seed), "options": {"condition": c}}],
                             deterministic=deterministic, generator=gen, record=True)[0]
                for c in conditions]
    width = max(e.length for e in episodes)
    dt = env.control_dt
    axis_names = np.array(["xyz"[a] for a in env.targets.axes])
    dims = ("condition", "time")
    ds = xr.Dataset(
        {"hand": (dims + ("axis",), _padded([e.hand for e in episodes], width)),
         "target": (dims + ("axis",), _padded([e.target for e in episodes], width)),
         "hand_start": (("condition", "axis"), np.stack([e.hand_start for e in episodes])),
         "excitation": (dims + ("muscle",), _padded([e.actions for e in episodes], width)),
         "rates": (dims + ("unit",), _padded([e.rates for e in episodes], width)),
         "state": (dims + ("feature",), _padded([e.states[:-1] for e in episodes], width)),
         "reward": (dims, _padded([e.rewards for e in episodes], width)),
         "distance": (dims, _padded([e.distance for e in episodes], width)),
         "steps": ("condition", np.array([e.length for e in episodes]))},
        coords={"condition": conditions, "time": (np.arange(width) + 1) * dt,
                "axis": axis_names, "muscle": list(env.muscle_names),
                "unit": np.arange(policy.n_rnn)})
    ds["time"].attrs["units"] = "s"
    for name in ("hand", "target", "hand_start", "distance"):
        ds[name].attrs["units"] = "m"
    ds.attrs.update({"control_dt_s": dt, "deterministic": int(deterministic), "seed": int(seed)})
    return ds


def kinematic_mse(ds: xr.Dataset) -> xr.DataArray:
    """Per-condition kinematic MSE (cm^2) of a :func:`simulate` result (P2 §3.3)."""
    sq = ((ds["hand"] - ds["target"]) ** 2).sum("axis", skipna=False)
    return (sq.mean("time", skipna=True) * M2_TO_CM2).assign_attrs(units="cm^2")


def hold_still_mse(ds: xr.Dataset) -> xr.DataArray:
    """Per-condition MSE (cm^2) of a hand held still at its start: the trivial baseline."""
    sq = ((ds["hand_start"] - ds["target"]) ** 2).sum("axis", skipna=False)
    return (sq.mean("time", skipna=True) * M2_TO_CM2).assign_attrs(units="cm^2")
