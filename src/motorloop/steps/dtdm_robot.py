"""Steps of the P3 robot stage: prior policies, the adaptation experiment, Figure 8, its table."""

from __future__ import annotations

import logging

import xarray as xr

from motorloop.errors import InputError
from motorloop.io.artifacts import read_artifact, write_artifact, write_table
from motorloop.steps._common import attrs_for

# the steps, one per rule
__all__ = ["plot_dtdm_fig8", "run_robot_adaptation", "tabulate_dtdm_robot", "train_prior_policies"]

log = logging.getLogger("motorloop")


def _env(env_params, com_offset=0.0):
    from motorloop.envs.lift import BlockSpec, LiftEnv

    block = BlockSpec(half_size=tuple(env_params["block_half_size_m"]),
                      mass=env_params["block_mass_kg"],
                      torsional_friction=env_params["torsional_friction"])
    return LiftEnv(block, com_offset=com_offset, obj_range=env_params["obj_range_m"],
                   start_offset=tuple(env_params["start_offset_m"]),
                   lift_height=env_params["lift_height_m"],
                   success_height=env_params["success_height_m"])


def _clone_priors(env, com_offsets, episode_steps, priors, seed):
    from motorloop.train.prior_policy import train_prior_policies as train

    return train(env, com_offsets=com_offsets, n_demo_episodes=priors["n_demo_episodes"],
                 episode_steps=episode_steps, noise_std=priors["demo_noise_std"],
                 foreign_fraction=priors["foreign_fraction"], bc_steps=priors["bc_steps"],
                 n_eval_episodes=priors["n_eval_episodes"], batch_size=priors["bc_batch_size"],
                 lr=priors["bc_lr"], hidden=priors["hidden"], seed=seed)


def _ddpg_her_priors(env, com_offsets, episode_steps, priors, seed):
    from motorloop.train.ddpg_her import DDPGHERSettings, train_prior_policies_ddpg_her

    try:
        settings = DDPGHERSettings.from_config(priors.get("ddpg_her", {}))
    except (TypeError, ValueError) as err:
        raise InputError("config", "robot.priors.ddpg_her", str(err)) from None
    return train_prior_policies_ddpg_her(env, settings, com_offsets=com_offsets,
                                         episode_steps=episode_steps,
                                         n_eval_episodes=priors["n_eval_episodes"], seed=seed)


_PRIOR_METHODS = {"behaviour_cloning": _clone_priors, "ddpg_her": _ddpg_her_priors}


def train_prior_policies(inputs, outputs, params):
    """Train the centred and the off-centre prior policy (behaviour cloning or DDPG + HER, as
    ``robot.priors.method`` says); report their lift success rates."""
    import torch

    torch.manual_seed(params["seed"])
    env_params, p = params["env"], params["priors"]
    if p["method"] not in _PRIOR_METHODS:
        raise InputError("config", "robot.priors.method",
                         f"{p['method']!r} is not available; use one of {sorted(_PRIOR_METHODS)}")
    priors, report = _PRIOR_METHODS[p["method"]](
        _env(env_params), (env_params["com_pre_m"], env_params["com_post_m"]),
        env_params["episode_steps"], p, params["seed"])
    log.info("prior lift success rates (%s): %s", p["method"],
             report["success_rate"].values.tolist())
    torch.save([prior.state_dict() for prior in priors], outputs.priors)
    write_artifact(report, outputs.report, attrs_for("train_prior_policies", params, inputs))


def run_robot_adaptation(inputs, outputs, params):
    """Train the dynamics model with the centred COM, switch it, compare the three updates."""
    import torch

    from motorloop.train.adaptation import run_adaptation
    from motorloop.train.prior_policy import GaussianPolicy

    torch.manual_seed(params["seed"])
    states = torch.load(inputs[0], weights_only=True)
    priors = [GaussianPolicy.from_state_dict(state) for state in states]
    env_params, model, mpc, a = params["env"], params["model"], params["mpc"], params["adaptation"]
    result = run_adaptation(
        _env(env_params), priors, com_pre=env_params["com_pre_m"],
        com_post=env_params["com_post_m"], n_warmup_trials=a["n_warmup_trials"],
        n_pre_trials=a["n_pre_trials"], n_post_trials=a["n_post_trials"],
        episode_steps=env_params["episode_steps"], updates_per_trial=a["updates_per_trial"],
        batch_size=model["batch_size"], lr=model["lr"], hidden=model["hidden"],
        n_layers=model["n_layers"], buffer_capacity=model["buffer_capacity"],
        n_candidates=mpc["n_candidates"], horizon=mpc["horizon"],
        lift_weight=mpc["lift_weight"], arms=a["arms"], replay=a["replay"],
        reset_optimizer=a["reset_optimizer"], reference_trials=a["reference_trials"],
        adapt_window=a["adapt_window"], adapt_tolerance=a["adapt_tolerance"],
        seed=params["seed"])
    write_artifact(result, outputs[0], attrs_for("run_robot_adaptation", params, inputs))


def plot_dtdm_fig8(inputs, outputs, params):
    """Figure 8: model error across the switch and |roll| over a trial per controller."""
    from motorloop.dtdm.robot_figures import fig8_data
    from motorloop.dtdm.robot_figures import plot_dtdm_fig8 as draw
    from motorloop.figures.style import save_figure

    data = fig8_data(read_artifact(inputs[0]))
    write_artifact(data, outputs.data, attrs_for("plot_dtdm_fig8", params, inputs))
    save_figure(draw(data), outputs.png)


def tabulate_dtdm_robot(inputs, outputs, params):
    """Per controller: error before/after the switch, trials to adapt, mean |roll|."""
    from motorloop.dtdm.robot_figures import robot_table

    table = robot_table(read_artifact(inputs.adaptation), read_artifact(inputs.priors))
    ds = xr.Dataset.from_dataframe(table.reset_index(drop=True).rename_axis("row"))
    write_table(ds, outputs.csv, outputs.nc, attrs_for("tabulate_dtdm_robot", params, inputs))
