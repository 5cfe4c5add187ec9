"""DDPG + HER prior policies (the paper's method) and their use as Gaussian priors under MPC."""

import copy
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import torch
import xarray as xr

from motorloop.envs.lift import OBS_DIM, LiftEnv
from motorloop.errors import InputError
from motorloop.models.dynamics import DynamicsModel
from motorloop.train.ddpg_her import (
    DDPGHERSettings,
    LiftGoalEnv,
    actor_to_prior,
    desired_goal,
    make_ddpg,
    observation_stats,
    train_ddpg_her_prior,
    train_prior_policies_ddpg_her,
)
from motorloop.train.mpc import lift_roll_cost, plan_action
from motorloop.train.prior_policy import GaussianPolicy

ROOT = Path(__file__).resolve().parents[2]
STEPS = 20
# A few hundred steps with small networks: seconds, enough to exercise every part of training.
TINY = {"total_timesteps": 200, "learning_starts": 40, "buffer_size": 1000, "batch_size": 32,
        "train_freq_episodes": 1, "gradient_steps": 5, "net_arch": [32, 32], "norm_episodes": 2}


@pytest.fixture(scope="module", autouse=True)
def one_thread():
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # small matrices: 2 threads on 2 shared cores run much slower
    yield
    torch.set_num_threads(threads)


@pytest.fixture(scope="module")
def env():
    e = LiftEnv(obj_range=0.03, start_offset=(-0.04, 0.0))
    yield e
    e.close()


@pytest.fixture(scope="module")
def goal_env(env):
    return LiftGoalEnv(env, STEPS, distance_threshold=0.05, roll_tolerance=np.radians(5.0))


@pytest.fixture(scope="module")
def trained(env):
    return train_prior_policies_ddpg_her(env, DDPGHERSettings(**TINY), com_offsets=(0.0, 0.08),
                                         episode_steps=STEPS, n_eval_episodes=2, seed=0)


def _states(env, n_episodes=2, seed=11):
    rng = np.random.default_rng(seed)
    states = []
    for e in range(n_episodes):
        states.append(env.reset(seed=seed + e))
        states += [env.step(rng.uniform(-1, 1, 4)) for _ in range(STEPS)]
    return np.array(states)


def test_reward_is_zero_only_within_the_distance_and_roll_tolerance(goal_env):
    achieved = np.array([[0.0, 0.0, 0.0, 0.0],     # at the goal
                         [0.04, 0.0, 0.0, 0.0],    # 4 cm off: within 5 cm
                         [0.0, 0.06, 0.0, 0.0],    # 6 cm off
                         [0.0, 0.0, 0.0, 0.1]])    # 5.7 deg of roll
    reward = goal_env.compute_reward(achieved, np.zeros((4, 4)), {})
    np.testing.assert_array_equal(reward, [0.0, 0.0, -1.0, -1.0])


def test_goal_is_the_block_lifted_straight_up_and_episodes_truncate(env, goal_env):
    obs, _ = goal_env.reset(seed=3)
    state = obs["observation"]
    np.testing.assert_allclose(obs["desired_goal"], [state[3], state[4], env.target_z, 0.0],
                               rtol=1e-6)
    np.testing.assert_array_equal(obs["achieved_goal"], state[[3, 4, 5, -1]])
    truncated = []
    for _ in range(STEPS):
        obs, reward, terminated, trunc, info = goal_env.step(np.zeros(4, dtype=np.float32))
        truncated.append(trunc)
        assert not terminated and reward == -1.0 and not info["is_success"]  # nothing lifts it
    assert truncated == [False] * (STEPS - 1) + [True]
    again, _ = goal_env.reset(seed=3)
    other, _ = goal_env.reset(seed=4)
    np.testing.assert_array_equal(again["desired_goal"], obs["desired_goal"])
    assert not np.array_equal(other["desired_goal"], obs["desired_goal"])


def test_folded_prior_mean_equals_the_ddpg_actor_on_the_goal_observation(env, goal_env):
    mean, std = observation_stats(env, 2, STEPS, seed=0)
    model = make_ddpg(goal_env, DDPGHERSettings(**TINY), mean, std, seed=0)
    prior = actor_to_prior(model.actor, mean, std, env.target_z, action_std=0.2)
    states = _states(env)
    goals = desired_goal(states, env.target_z)
    with torch.no_grad():
        theirs = model.actor({
            "observation": torch.as_tensor(states, dtype=torch.float32),
            "achieved_goal": torch.as_tensor(states[:, [3, 4, 5, -1]], dtype=torch.float32),
            "desired_goal": torch.as_tensor(goals, dtype=torch.float32)})
        ours = prior(torch.as_tensor(states, dtype=torch.float32))
    torch.testing.assert_close(ours, theirs, atol=1e-5, rtol=1e-5)
    assert ours.abs().max() <= 1.0  # the actor's tanh is kept
    torch.testing.assert_close(torch.exp(prior.log_std), torch.full((4,), 0.2))


def test_learning_leaves_no_logger_folder_in_the_temporary_directory(env, goal_env, tmp_path,
                                                                     monkeypatch):
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    mean, std = observation_stats(env, 2, STEPS, seed=0)
    make_ddpg(goal_env, DDPGHERSettings(**TINY), mean, std, seed=0).learn(STEPS)
    assert list(tmp_path.glob("SB3-*")) == []


def test_her_relabels_failed_episodes_with_reached_goals(env, goal_env):
    mean, std = observation_stats(env, 2, STEPS, seed=0)
    model = make_ddpg(goal_env, DDPGHERSettings(**TINY), mean, std, seed=1)
    model.learn(100)  # random actions only: no real episode reaches the lift goal
    stored = model.replay_buffer.rewards[:model.replay_buffer.pos, 0]
    assert np.all(stored == -1.0)
    batch = model.replay_buffer.sample(512)
    reached = batch.rewards.numpy()[:, 0] == 0.0
    # With 4 relabelled goals per real one, 80 % of the samples carry a goal the episode reached
    # later ('future'); random actions leave the block where it is, so those goals are met.
    assert abs(reached.mean() - 0.8) < 0.06
    recomputed = goal_env.compute_reward(batch.next_observations["achieved_goal"].numpy(),
                                         batch.observations["desired_goal"].numpy(), {})
    np.testing.assert_array_equal(batch.rewards.numpy()[:, 0], recomputed)


def test_short_run_priors_load_with_weights_only_and_drive_the_mpc(trained, env, tmp_path):
    priors, _ = trained
    torch.save([p.state_dict() for p in priors], tmp_path / "priors.pt")
    loaded = [GaussianPolicy.from_state_dict(s)
              for s in torch.load(tmp_path / "priors.pt", weights_only=True)]
    states = torch.as_tensor(_states(env, 1), dtype=torch.float32)
    for ours, back in zip(priors, loaded):
        torch.testing.assert_close(back(states), ours(states))
        assert bool(back.squash)
    torch.manual_seed(0)
    model = DynamicsModel(OBS_DIM, 4).eval()
    plan = plan_action(model, loaded, states[0].numpy(), n_candidates=10, horizon=3,
                       generator=torch.Generator().manual_seed(0),
                       cost=lift_roll_cost(env.target_z, 0.5))
    assert plan.action.shape == (4,) and np.all(np.abs(plan.action) <= 1.0)
    assert torch.isfinite(plan.costs).all()
    # Candidates of one prior differ: the priors are sampled, not run deterministically.
    assert torch.unique(plan.first_actions[0::2], dim=0).shape[0] == 5


def test_report_has_the_behaviour_cloning_layout(trained, env):
    _, report = trained
    assert report["prior"].values.tolist() == ["centred", "off_centre"]
    assert report["com_offset"].values.tolist() == [0.0, 0.08]
    assert set(report.data_vars) == {"success_rate", "median_max_abs_roll_deg", "action_std",
                                     "train_success_rate"}
    assert np.all((report["success_rate"].values >= 0) & (report["success_rate"].values <= 1))
    np.testing.assert_allclose(report["action_std"].values, 0.2, rtol=1e-6)
    assert report.attrs["n_eval_episodes"] == 2 and report.attrs["total_timesteps"] == 200
    assert env.com_offset == 0.0  # restored


def test_same_seed_gives_identical_weights_and_training_moves_them(env, goal_env):
    settings = DDPGHERSettings(**TINY)
    first, _ = train_ddpg_her_prior(env, settings, STEPS, seed=5)
    second, _ = train_ddpg_her_prior(env, settings, STEPS, seed=5)
    other, _ = train_ddpg_her_prior(env, settings, STEPS, seed=6)
    for key, value in first.state_dict().items():
        torch.testing.assert_close(second.state_dict()[key], value, rtol=0, atol=0)
    assert not torch.equal(other.state_dict()["net.2.weight"], first.state_dict()["net.2.weight"])
    mean, std = observation_stats(env, settings.norm_episodes, STEPS, seed=5)
    untrained = actor_to_prior(make_ddpg(goal_env, settings, mean, std, seed=5).actor, mean, std,
                               env.target_z, settings.action_noise_std)
    assert not torch.equal(untrained.state_dict()["net.2.weight"],
                           first.state_dict()["net.2.weight"])


@pytest.mark.parametrize("field, value", [("batch_size", 0), ("gamma", 1.5), ("tau", np.nan),
                                          ("goal_selection_strategy", "sometimes"),
                                          ("net_arch", []), ("action_noise_std", 0.0)])
def test_bad_settings_raise_value_error_naming_the_setting(field, value):
    with pytest.raises(ValueError, match=f"ddpg_her.{field}"):
        DDPGHERSettings(**{**TINY, field: value})


def test_unknown_settings_and_too_early_learning_starts_are_refused(env):
    with pytest.raises(ValueError, match=r"unknown settings \['lr'\]"):
        DDPGHERSettings.from_config({"lr": 1e-3})
    with pytest.raises(ValueError, match="learning_starts"):
        train_ddpg_her_prior(env, DDPGHERSettings(**{**TINY, "learning_starts": STEPS - 1}),
                             STEPS, seed=0)


def _step_params(config, **priors):
    robot = copy.deepcopy(config["dtdm"]["robot"])
    robot["env"]["episode_steps"] = STEPS
    robot["priors"].update(priors, n_eval_episodes=2)
    return {"env": robot["env"], "priors": robot["priors"], "seed": 0, "code": "test"}


def test_train_prior_policies_step_runs_ddpg_her_and_saves_loadable_priors(config, tmp_path):
    from motorloop.dtdm.robot import load_priors
    from motorloop.steps.dtdm_robot import train_prior_policies

    outputs = SimpleNamespace(priors=str(tmp_path / "priors.pt"),
                              report=str(tmp_path / "priors.nc"))
    train_prior_policies([], outputs, _step_params(config, method="ddpg_her", ddpg_her=TINY))
    assert [prior.squash.item() for prior in load_priors(outputs.priors)] == [True, True]
    report = xr.open_dataset(outputs.report)
    assert report.attrs["method"] == "DDPG + HER (stable-baselines3)"
    assert report.sizes["prior"] == 2


def test_step_reports_a_bad_method_or_setting_as_a_config_error(config, tmp_path):
    from motorloop.steps.dtdm_robot import train_prior_policies

    outputs = SimpleNamespace(priors=str(tmp_path / "p.pt"), report=str(tmp_path / "p.nc"))
    with pytest.raises(InputError, match="dtdm.robot.priors.method.*ddpg_her"):
        train_prior_policies([], outputs, _step_params(config, method="ppo"))
    with pytest.raises(InputError, match="dtdm.robot.priors.ddpg_her.*batch_size"):
        train_prior_policies([], outputs, _step_params(config, method="ddpg_her",
                                                       ddpg_her={**TINY, "batch_size": -1}))
    assert not (tmp_path / "p.pt").exists()


def test_schema_sets_the_ddpg_defaults_and_rejects_bad_values(config):
    from snakemake.utils import validate

    schema = str(ROOT / "workflow/schemas/config.schema.yaml")
    cfg = copy.deepcopy(config)
    del cfg["dtdm"]["robot"]["priors"]["ddpg_her"]
    validate(cfg, schema, set_default=True)
    assert cfg["dtdm"]["robot"]["priors"]["ddpg_her"] == config["dtdm"]["robot"]["priors"]["ddpg_her"]
    assert DDPGHERSettings.from_config(cfg["dtdm"]["robot"]["priors"]["ddpg_her"]) == DDPGHERSettings()
    cfg["dtdm"]["robot"]["priors"]["ddpg_her"]["goal_selection_strategy"] = "sometimes"
    with pytest.raises(Exception, match="config"):
        validate(cfg, schema, set_default=True)
