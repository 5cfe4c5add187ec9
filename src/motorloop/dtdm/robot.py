"""P3 robot experiment (§2.6, §3.4): the lift environment of the config, the prior policies,
their file, and the adaptation run across the centre-of-mass switch.

The config blocks are ``dtdm.robot.env``, ``dtdm.robot.priors``, ``dtdm.robot.model``,
``dtdm.robot.mpc`` and ``dtdm.robot.adaptation``; the trainers are the generic ones of
:mod:`motorloop.train`.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence

import xarray as xr

from motorloop.envs.lift import BlockSpec, LiftEnv
from motorloop.errors import InputError
from motorloop.io.checkpoints import load_checkpoint, save_checkpoint
from motorloop.train.adaptation import run_adaptation
from motorloop.train.ddpg_her import DDPGHERSettings, train_prior_policies_ddpg_her
from motorloop.train.prior_policy import GaussianPolicy
from motorloop.train.prior_policy import train_prior_policies as clone_prior_policies

__all__ = ["PRIORS_FORMAT", "PRIOR_METHODS", "adapt_to_com_switch", "lift_env", "load_priors",
           "save_priors", "train_priors"]

#: The ``format`` of the prior policies file (:func:`save_priors`)
PRIORS_FORMAT = "motorloop-dtdm-priors-1"


def lift_env(env: Mapping, com_offset: float = 0.0) -> LiftEnv:
    """The lift environment of the config block ``dtdm.robot.env``, its block's COM at ``com_offset``."""
    block = BlockSpec(half_size=tuple(env["block_half_size_m"]), mass=env["block_mass_kg"],
                      torsional_friction=env["torsional_friction"])
    return LiftEnv(block, com_offset=com_offset, obj_range=env["obj_range_m"],
                   start_offset=tuple(env["start_offset_m"]), lift_height=env["lift_height_m"],
                   success_height=env["success_height_m"])


def _clone_priors(env, com_offsets, episode_steps, priors, seed):
    return clone_prior_policies(
        env, com_offsets=com_offsets, n_demo_episodes=priors["n_demo_episodes"],
        episode_steps=episode_steps, noise_std=priors["demo_noise_std"],
        foreign_fraction=priors["foreign_fraction"], bc_steps=priors["bc_steps"],
        n_eval_episodes=priors["n_eval_episodes"], batch_size=priors["bc_batch_size"],
        lr=priors["bc_lr"], hidden=priors["hidden"], seed=seed)


def _ddpg_her_priors(env, com_offsets, episode_steps, priors, seed):
    try:
        settings = DDPGHERSettings.from_config(priors.get("ddpg_her", {}))
    except (TypeError, ValueError) as err:
        raise InputError("config", "dtdm.robot.priors.ddpg_her", str(err)) from None
    return train_prior_policies_ddpg_her(env, settings, com_offsets=com_offsets,
                                         episode_steps=episode_steps,
                                         n_eval_episodes=priors["n_eval_episodes"], seed=seed)


#: ``dtdm.robot.priors.method`` -> its trainer (env, com_offsets, episode_steps, priors, seed)
PRIOR_METHODS = {"behaviour_cloning": _clone_priors, "ddpg_her": _ddpg_her_priors}


def train_priors(env: Mapping, priors: Mapping, seed: int
                 ) -> tuple[list[GaussianPolicy], xr.Dataset]:
    """The centred and the off-centre prior policy, trained as ``dtdm.robot.priors.method`` says.

    Parameters
    ----------
    env : mapping
        The config block ``dtdm.robot.env`` (the two COMs are ``com_pre_m`` and ``com_post_m``).
    priors : mapping
        The config block ``dtdm.robot.priors``.
    seed : int

    Returns
    -------
    priors : list of GaussianPolicy
        One per COM, centred first.
    report : xarray.Dataset
        Their lift success rates and what else the trainer reports, over ``prior``.

    Raises
    ------
    InputError
        For an unknown method or bad DDPG + HER settings, naming the config key.
    """
    if priors["method"] not in PRIOR_METHODS:
        raise InputError("config", "dtdm.robot.priors.method",
                         f"{priors['method']!r} is not available; use one of "
                         f"{sorted(PRIOR_METHODS)}")
    return PRIOR_METHODS[priors["method"]](
        lift_env(env), (env["com_pre_m"], env["com_post_m"]), env["episode_steps"], priors, seed)


def save_priors(path: str | os.PathLike, priors: Sequence[GaussianPolicy], method: str) -> None:
    """Write the prior policies (their state dicts, in order) and the method that trained them."""
    save_checkpoint(path, {"priors": [prior.state_dict() for prior in priors], "method": method},
                    format=PRIORS_FORMAT)


def load_priors(path: str | os.PathLike) -> list[GaussianPolicy]:
    """The prior policies of a file written by :func:`save_priors`.

    Raises
    ------
    ValueError
        Naming the file, if it is not a prior policies file or holds something else than
        policies.
    """
    state = load_checkpoint(path, PRIORS_FORMAT, what="P3 robot prior policies file")
    policies = []
    for i, prior in enumerate(state["priors"]):
        try:
            policies.append(GaussianPolicy.from_state_dict(prior))
        except (KeyError, RuntimeError, ValueError) as exc:
            raise ValueError(f"{path}: priors[{i}]: {exc}") from exc
    return policies


def adapt_to_com_switch(priors: Sequence[GaussianPolicy], env: Mapping, model: Mapping,
                        mpc: Mapping, adaptation: Mapping, seed: int) -> xr.Dataset:
    """Train the dynamics model with the centred COM, switch it, compare the three updates.

    Parameters
    ----------
    priors : sequence of GaussianPolicy
        From :func:`train_priors` (or :func:`load_priors`).
    env, model, mpc, adaptation : mapping
        The config blocks ``dtdm.robot.env``, ``dtdm.robot.model``, ``dtdm.robot.mpc``, ``dtdm.robot.adaptation``.
    seed : int

    Returns
    -------
    xarray.Dataset
        :func:`motorloop.train.adaptation.run_adaptation`'s result.
    """
    a = adaptation
    return run_adaptation(
        lift_env(env), priors, com_pre=env["com_pre_m"], com_post=env["com_post_m"],
        n_warmup_trials=a["n_warmup_trials"], n_pre_trials=a["n_pre_trials"],
        n_post_trials=a["n_post_trials"], episode_steps=env["episode_steps"],
        updates_per_trial=a["updates_per_trial"], batch_size=model["batch_size"], lr=model["lr"],
        hidden=model["hidden"], n_layers=model["n_layers"],
        buffer_capacity=model["buffer_capacity"], n_candidates=mpc["n_candidates"],
        horizon=mpc["horizon"], lift_weight=mpc["lift_weight"], arms=a["arms"],
        replay=a["replay"], reset_optimizer=a["reset_optimizer"],
        reference_trials=a["reference_trials"], adapt_window=a["adapt_window"],
        adapt_tolerance=a["adapt_tolerance"], seed=seed)
