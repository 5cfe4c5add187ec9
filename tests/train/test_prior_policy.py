"""Behaviour-cloned stochastic prior policies for the lift (SPEC P3 Robot decision)."""

import numpy as np
import pytest
import torch

from motorloop.envs.lift import OBS_DIM, LiftEnv
from motorloop.train.prior_policy import (
    GaussianPolicy,
    collect_demonstrations,
    evaluate_policy,
    fit_prior_policy,
)


@pytest.fixture(scope="module")
def env():
    e = LiftEnv()
    yield e
    e.close()


def test_scripted_demonstrations_lift_the_block_and_mark_foreign_grasps(env):
    demos = collect_demonstrations(env, 0.0, n_episodes=4, episode_steps=30, noise_std=0.1,
                                   seed=0, foreign_fraction=0.5)
    own = demos["grasp_offset"].values == 0.0
    assert demos["lifted"].values[own].all()
    # Foreign episodes contribute only their holding steps to the cloning data.
    assert demos["train"].values[own].all()
    assert not demos["train"].values[~own].all()
    assert demos["obs"].shape == (4, 30, OBS_DIM)


def test_behaviour_cloning_fits_mean_and_noise_of_the_demonstrations(env):
    demos = collect_demonstrations(env, 0.0, n_episodes=6, episode_steps=30, noise_std=0.1,
                                   seed=1, foreign_fraction=0.0)
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # small matrices: 2 threads on 2 shared cores run 20x slower
    try:
        policy = fit_prior_policy(demos, n_steps=1500, seed=0)
    finally:
        torch.set_num_threads(threads)
    std = torch.exp(policy.log_std).detach().numpy()
    # Clipping at the action bounds removes part of the noise: the fit lies at or below it.
    assert np.all(std > 0.02) and np.all(std < 0.15)
    obs = torch.as_tensor(demos["obs"].values.reshape(-1, OBS_DIM), dtype=torch.float32)
    act = demos["action"].values.reshape(-1, 4)
    with torch.no_grad():
        err = np.abs(policy(obs).numpy() - act).mean()
    assert err < 0.15


def test_policy_sampling_is_reproducible_with_a_seeded_generator():
    policy = GaussianPolicy(torch.zeros(OBS_DIM), torch.ones(OBS_DIM))
    obs = torch.zeros(3, OBS_DIM)
    a = policy.sample(obs, torch.Generator().manual_seed(4))
    b = policy.sample(obs, torch.Generator().manual_seed(4))
    torch.testing.assert_close(a, b)
    assert not a.requires_grad


def test_evaluation_reports_a_success_rate_and_is_seeded(env):
    policy = GaussianPolicy(torch.zeros(OBS_DIM), torch.ones(OBS_DIM))
    first = evaluate_policy(env, policy, n_episodes=2, episode_steps=5, seed=3)
    second = evaluate_policy(env, policy, n_episodes=2, episode_steps=5, seed=3)
    np.testing.assert_array_equal(first["roll"].values, second["roll"].values)
    assert first.attrs["success_rate"] == 0.0  # an untrained policy does not lift in 5 steps


def test_bad_demo_arguments_raise_value_error(env):
    with pytest.raises(ValueError, match="n_episodes"):
        collect_demonstrations(env, 0.0, n_episodes=0, episode_steps=5, noise_std=0.1, seed=0)
    with pytest.raises(ValueError, match="noise_std"):
        collect_demonstrations(env, 0.0, n_episodes=1, episode_steps=5, noise_std=float("nan"),
                               seed=0)


def test_a_saved_policy_loads_back_with_weights_only(tmp_path):
    torch.manual_seed(1)
    policy = GaussianPolicy(torch.ones(OBS_DIM), 2 * torch.ones(OBS_DIM), hidden=16)
    torch.save(policy.state_dict(), tmp_path / "prior.pt")
    loaded = GaussianPolicy.from_state_dict(torch.load(tmp_path / "prior.pt", weights_only=True))
    obs = torch.randn(4, OBS_DIM)
    torch.testing.assert_close(loaded(obs), policy(obs))
    with pytest.raises(ValueError, match="state dict"):
        GaussianPolicy.from_state_dict({"weight": torch.zeros(1)})
