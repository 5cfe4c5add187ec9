"""µSim environments on recorded hand paths, the SAC settings of a config block, and the
controllers' policies checked against an environment.

The recorded paths of a session (every speed, or every reach) go into one environment, so that
they are scaled and centred in the model once, all together
(:func:`motorloop.envs.musim.prepare_targets`); an environment of some of its conditions
(:func:`subset_env`) takes their targets from it unchanged.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import xarray as xr

from motorloop.envs.musim import MuSimEnv
from motorloop.errors import InputError
from motorloop.musim.activity import KINEMATICS
from motorloop.train.sac import SACAgent, SACSettings

__all__ = ["check_observation", "recorded_env", "sac_settings", "subset_env", "untrained_policy"]


def _env_block(env: dict) -> dict:
    """``musim.env`` without the training-only termination rule."""
    return {k: v for k, v in env.items() if k != "terminate_distance"}


def recorded_env(recordings: xr.Dataset, task_values: np.ndarray, env: dict, path) -> MuSimEnv:
    """Every recorded path of ``recordings`` in one environment, ``task_values`` (one per
    condition, e.g. the cycling speed) as its task scalar.

    Raises
    ------
    InputError
        Naming ``musim.env`` for settings the environment refuses.
    """
    # musim.env.kinematics_dt_ms, when set, overrides the recordings' own time step
    dt_ms = env.get("kinematics_dt_ms") or float(
        recordings["time"].values[1] - recordings["time"].values[0]) * 1000.0
    try:
        return MuSimEnv(recordings[KINEMATICS].values, _env_block(env), task_values=task_values,
                        kinematics_source=str(path), kinematics_field=KINEMATICS,
                        kinematics_dt_ms=dt_ms)
    except InputError:
        raise
    except ValueError as exc:
        raise InputError("config", "musim.env", str(exc)) from exc


def subset_env(full: MuSimEnv, conditions: Sequence[int], task_values: np.ndarray, env: dict,
               terminate_distance=None) -> MuSimEnv:
    """The conditions of ``full`` in an environment of their own, at the same targets."""
    axes = list(full.targets.axes)
    paths = [full.targets.positions[c][:, axes] for c in conditions]
    stacked = np.concatenate(paths)
    # the paths are in m in the model already: centre = their midpoint maps them onto themselves
    mid = 0.5 * (stacked.min(axis=0) + stacked.max(axis=0))
    return MuSimEnv(paths, _env_block(env), task_values=task_values[list(conditions)],
                    kinematics_units="m", scale=1.0, kinematics_dt_ms=None,
                    centre=tuple(mid.tolist()), terminate_distance=terminate_distance)


def sac_settings(sac: dict) -> SACSettings:
    """The SAC settings of a ``musim.sac`` block; a bad one names that key."""
    try:
        return SACSettings.from_mapping(sac)
    except InputError:
        raise
    except ValueError as exc:
        raise InputError("config", "musim.sac", str(exc)) from exc


def untrained_policy(env: MuSimEnv, settings: SACSettings):
    """The policy of a fresh agent of ``settings`` (same seed: the trained run's start)."""
    space = env.action_space
    return SACAgent(env.observation_space.shape[0], space.shape[0], space.low, space.high,
                    settings).policy


def check_observation(policy, env: MuSimEnv, path, environment: str = "the environment",
                      hint: str = "") -> None:
    """Raise an InputError naming ``path`` if ``policy`` observes another number of values
    than ``env`` gives (``environment`` and ``hint`` complete the message)."""
    if policy.n_obs != env.observation_space.shape[0]:
        raise InputError(path, "dims.n_obs", f"the controller observes {policy.n_obs} values, "
                         f"{environment} gives {env.observation_space.shape[0]}{hint}")
