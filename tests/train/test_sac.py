"""µSim SAC: the squashed policy, critics, replay of whole episodes, constraints, ηµSim, resume, learning."""

import dataclasses
import math

import numpy as np
import pytest
import torch
from torch.distributions import AffineTransform, Normal, TanhTransform, TransformedDistribution

from motorloop.envs.musim import MuSimEnv
from motorloop.errors import InputError
from motorloop.models.musim_controller import MuSimPolicy, TwinCritic, squashed_log_prob
from motorloop.train.musim_rollout import (
    Episode,
    hold_still_mse,
    kinematic_mse,
    run_episodes,
    simulate,
)
from motorloop.train.sac import (
    EpisodeReplay,
    Recordings,
    SACSettings,
    constraint_terms,
    load_checkpoint,
    nusim_loss,
    policy_from_checkpoint,
    save_model,
    saved_settings,
    soft_update,
    temperature_loss,
    train,
)

DT = 0.01  # arm26 and elbow2: 2 ms physics x frame_skip 5


def circle(radius_mm=40.0, freq_hz=1.0, duration_s=1.0):
    """One hand path on a circle, one sample per control step (mm)."""
    t = np.arange(0.0, duration_s + 1e-9, DT)
    return radius_mm * np.stack([np.cos(2 * np.pi * freq_hz * t),
                                 np.sin(2 * np.pi * freq_hz * t)], -1)


@pytest.fixture(autouse=True)
def one_thread():
    """Small networks run fastest on one thread (and the machine is shared); restored after."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


TINY = {"n_ff": 16, "n_rnn": 16, "critic_hidden": 16, "n_envs": 2, "batch_episodes": 2,
        "updates_per_round": 2, "buffer_episodes": 8, "log_every": 100}


# --- the squashed Gaussian policy ---------------------------------------------------------------

@pytest.mark.parametrize("low, high", [(0.0, 1.0), (-1.0, 2.0)])
def test_squashed_log_prob_equals_torchs_tanh_affine_transformed_normal(low, high):
    gen = torch.Generator().manual_seed(0)
    mean = torch.randn(50, 3, generator=gen, dtype=torch.float64)
    log_std = torch.empty(50, 3, dtype=torch.float64).uniform_(-2, 1, generator=gen)
    v = mean + log_std.exp() * torch.randn(50, 3, generator=gen, dtype=torch.float64)
    half = torch.full((3,), (high - low) / 2, dtype=torch.float64)
    reference = TransformedDistribution(Normal(mean, log_std.exp()),
                                        [TanhTransform(), AffineTransform(low + half, half)])
    a = low + half * (torch.tanh(v) + 1)
    expected = reference.log_prob(a).sum(-1)
    np.testing.assert_allclose(squashed_log_prob(v, mean, log_std, half), expected, rtol=1e-6,
                               atol=1e-6)


def test_squashed_density_is_the_derivative_of_the_excitation_cdf():
    # a = (tanh(v) + 1) / 2 in (0, 1): P(a <= x) = Phi((atanh(2x - 1) - mu) / sigma)
    mu, sigma = 0.3, 0.8
    x = torch.linspace(0.02, 0.98, 49, dtype=torch.float64)
    h = 1e-6

    def cdf(y):
        return Normal(mu, sigma).cdf(torch.atanh(2 * y - 1))

    numeric = torch.log((cdf(x + h) - cdf(x - h)) / (2 * h))
    v = torch.atanh(2 * x - 1)[:, None]
    ours = squashed_log_prob(v, torch.full_like(v, mu), torch.full_like(v, math.log(sigma)),
                             torch.tensor([0.5], dtype=torch.float64))
    np.testing.assert_allclose(ours, numeric, atol=1e-6)


def test_policy_samples_stay_in_the_excitation_range_with_finite_log_prob():
    policy = MuSimPolicy(4, 3, n_ff=8, n_rnn=8)
    with torch.no_grad():
        policy.mean.bias.copy_(torch.tensor([40.0, -40.0, 0.0]))  # far into tanh's saturation
    out = policy(torch.randn(5, 20, 4))
    action, log_prob = policy.sample(out, torch.Generator().manual_seed(1))
    assert action.min() >= 0.0 and action.max() <= 1.0
    assert torch.isfinite(log_prob).all()
    assert (action[..., 0] > 0.999).all() and (action[..., 1] < 0.001).all()
    assert log_prob.shape == (5, 20)


def test_policy_log_std_is_clamped():
    policy = MuSimPolicy(4, 2, n_ff=8, n_rnn=8, log_std_min=-3.0, log_std_max=0.5)
    with torch.no_grad():
        policy.log_std.bias.copy_(torch.tensor([100.0, -100.0]))
    out = policy(torch.randn(2, 3, 4))
    assert (out.log_std[..., 0] == 0.5).all() and (out.log_std[..., 1] == -3.0).all()


def test_policy_unrolled_over_an_episode_equals_the_policy_stepped_with_its_state():
    policy = MuSimPolicy(5, 2, n_ff=8, n_rnn=6, seed=3)
    obs = torch.randn(3, 12, 5)
    whole = policy(obs)
    h = policy.initial_state(3)
    for t in range(12):
        step = policy(obs[:, t: t + 1], h)
        h = step.h
        torch.testing.assert_close(step.rates[:, 0], whole.rates[:, t])
        torch.testing.assert_close(step.mean[:, 0], whole.mean[:, t])


def test_same_seed_gives_the_same_networks_and_another_seed_other_ones():
    a, b, c = (MuSimPolicy(5, 2, n_ff=8, n_rnn=6, seed=s) for s in (1, 1, 2))
    for (name, pa), pb, pc in zip(a.named_parameters(), b.parameters(), c.parameters()):
        assert torch.equal(pa, pb), name
        if name.endswith(("weight_l0", "weight")) or name.startswith("rnn."):
            assert not torch.equal(pa, pc), name  # linear biases start at zero in every seed


# --- critics, target update, temperature -------------------------------------------------------

def test_recurrent_critic_prices_taken_actions_as_its_second_layer_unroll():
    critic = TwinCritic(4, 2, hidden=8, kind="rnn", seed=0)
    obs, actions = torch.randn(3, 11, 4), torch.rand(3, 10, 2)
    q1, _ = critic.q(critic.context(obs, actions), actions)
    net = critic.q1
    y, _ = net.rnn_obs(obs)
    z, _ = net.rnn_act(torch.cat([y[:, :-1], actions], -1))
    torch.testing.assert_close(q1, net.head(z).squeeze(-1))


def test_recurrent_critic_history_uses_the_taken_actions_only():
    # Another action at step 4 changes Q at step 4 alone: later steps keep the taken history.
    critic = TwinCritic(4, 2, hidden=8, kind="rnn", seed=0)
    obs, actions = torch.randn(2, 9, 4), torch.rand(2, 8, 2)
    context = critic.context(obs, actions)
    other = actions.clone()
    other[:, 4] = 1.0 - other[:, 4]
    base, changed = critic.q(context, actions)[0], critic.q(context, other)[0]
    differs = (base - changed).abs().amax(0) > 0
    assert differs.tolist() == [t == 4 for t in range(8)]


def test_feedforward_critic_is_a_function_of_the_current_observation_and_action():
    critic = TwinCritic(4, 2, hidden=8, kind="feedforward", seed=0)
    obs, actions = torch.randn(1, 6, 4), torch.rand(1, 5, 2)
    q1, q2 = critic.q(critic.context(obs, actions), actions)
    shuffled = torch.tensor([3, 0, 4, 1, 2])
    q1s, _ = critic.q(critic.context(obs[:, torch.cat([shuffled, torch.tensor([5])])],
                                     actions[:, shuffled]), actions[:, shuffled])
    torch.testing.assert_close(q1s, q1[:, shuffled])
    assert not torch.allclose(q1, q2)  # two independent networks


def test_soft_update_is_the_polyak_average():
    source, target = TwinCritic(3, 2, 4, seed=0), TwinCritic(3, 2, 4, seed=1)
    before = [p.clone() for p in target.parameters()]
    soft_update(target, source, 0.1)
    for new, old, src in zip(target.parameters(), before, source.parameters()):
        torch.testing.assert_close(new, 0.1 * src + 0.9 * old)


@pytest.mark.parametrize("log_prob, direction", [(2.0, +1), (-5.0, -1)])
def test_temperature_step_raises_alpha_below_the_target_entropy_and_lowers_it_above(log_prob,
                                                                                    direction):
    # target entropy -2: log pi = 2 means entropy -2 - ... below target -> alpha up
    log_alpha = torch.zeros(1, requires_grad=True)
    opt = torch.optim.SGD([log_alpha], lr=0.1)
    loss = temperature_loss(log_alpha, torch.full((4, 5), log_prob), target_entropy=-2.0)
    loss.backward()
    opt.step()
    moved = float(log_alpha.detach())
    assert math.copysign(1.0, moved) == direction
    assert moved == pytest.approx(0.1 * (log_prob - 2.0))  # SGD step: lr * (log pi + target)


# --- replay of whole episodes -----------------------------------------------------------------

def _episode(k, length, terminated=False, n_obs=3, n_act=2):
    t = np.arange(length + 1, dtype=np.float32)
    obs = (1000 * k + t)[:, None] + np.arange(n_obs, dtype=np.float32) / 10
    actions = (1000 * k + t[:-1])[:, None] + np.zeros((1, n_act), np.float32)
    return Episode(obs, actions, -(1000 * k + t[:-1]), terminated, condition=k % 3,
                   distance=np.full(length, 0.01 * k))


def test_replay_returns_whole_episodes_aligned_and_padded():
    buffer = EpisodeReplay(10)
    episodes = [_episode(k, 3 + k, terminated=k == 2) for k in range(4)]
    for e in episodes:
        buffer.add(e)
    batch = buffer.sample(4, np.random.default_rng(0))
    assert batch.obs.shape == (4, 7, 3) and batch.actions.shape == (4, 6, 2)
    for row in range(4):
        k = int(batch.obs[row, 0, 0]) // 1000
        e, n = episodes[k], episodes[k].length
        assert int(batch.lengths[row]) == n and int(batch.conditions[row]) == k % 3
        np.testing.assert_array_equal(batch.obs[row, : n + 1], e.obs)
        np.testing.assert_array_equal(batch.actions[row, :n], e.actions)
        np.testing.assert_array_equal(batch.rewards[row, :n], e.rewards)
        # obs[t] precedes action[t]: the same time index in both arrays
        np.testing.assert_array_equal(batch.obs[row, :n, 0] // 1, batch.actions[row, :n, 0])
        assert batch.mask[row].tolist() == [1.0] * n + [0.0] * (6 - n)
        assert batch.not_done[row].tolist() == [1.0] * (n - 1) + [0.0 if k == 2 else 1.0] + \
            [0.0] * (6 - n)
        assert not batch.obs[row, n + 1:].any()


def test_replay_drops_the_oldest_episode_and_samples_distinct_ones():
    buffer = EpisodeReplay(3)
    for k in range(5):
        buffer.add(_episode(k, 2))
    assert sorted(int(e.obs[0, 0]) // 1000 for e in buffer.episodes) == [2, 3, 4]
    batch = buffer.sample(3, np.random.default_rng(1))
    assert sorted(int(x) // 1000 for x in batch.obs[:, 0, 0]) == [2, 3, 4]
    with pytest.raises(ValueError, match="cannot sample 4"):
        buffer.sample(4, np.random.default_rng(1))


def test_replay_state_round_trip_restores_episodes_in_slot_order():
    buffer = EpisodeReplay(4)
    for k in range(6):
        buffer.add(_episode(k, 1 + k % 3, terminated=k == 4))
    restored = EpisodeReplay(4)
    restored.load_state_dict(buffer.state_dict())
    assert restored.position == buffer.position
    for a, b in zip(buffer.episodes, restored.episodes):
        for name in ("obs", "actions", "rewards", "distance"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
        assert (a.terminated, a.condition) == (b.terminated, b.condition)
    rng1, rng2 = np.random.default_rng(5), np.random.default_rng(5)
    assert torch.equal(buffer.sample(3, rng1).obs, restored.sample(3, rng2).obs)


def test_a_buffer_that_keeps_states_gives_them_to_the_critics_and_round_trips_them():
    buffer = EpisodeReplay(4, keep_states=True)
    episodes = []
    for k in range(5):
        e = _episode(k, 2 + k % 2)
        e.states = e.obs + 0.5  # stands in for the undelayed observations
        buffer.add(e)
        episodes.append(e)
    batch = buffer.sample(3, np.random.default_rng(2))
    for row in range(3):
        k, n = int(batch.obs[row, 0, 0]) // 1000, int(batch.lengths[row])
        np.testing.assert_array_equal(batch.critic_obs[row, : n + 1], episodes[k].states)
    restored = EpisodeReplay(4, keep_states=True)
    restored.load_state_dict(buffer.state_dict())
    for a, b in zip(buffer.episodes, restored.episodes):
        np.testing.assert_array_equal(a.states, b.states)
    plain = EpisodeReplay(4)
    plain.add(episodes[0])
    unkept = plain.batch(plain.episodes)
    assert unkept.critic_obs is unkept.obs
    with pytest.raises(ValueError, match="keeps states"):
        plain.load_state_dict(buffer.state_dict())
    with pytest.raises(ValueError, match="needs one beside each observation"):
        EpisodeReplay(2, keep_states=True).add(_episode(0, 2))


# --- episodes in the environment ----------------------------------------------------------------

@pytest.fixture(scope="module")
def arm_env():
    return MuSimEnv(np.stack([circle(), circle(freq_hz=0.5)]), reward="musim")


def test_stored_episode_replays_in_the_env_step_for_step(arm_env):
    policy = MuSimPolicy(32, 6, n_ff=16, n_rnn=16)
    e = run_episodes(policy, [arm_env], [{"seed": 4}], generator=torch.Generator())[0]
    assert e.length == arm_env.episode_steps(e.condition) == 101  # one step per path sample
    obs, _ = arm_env.reset(seed=4)
    np.testing.assert_array_equal(obs, e.obs[0])
    for t in range(e.length):
        obs, reward, _, _, info = arm_env.step(e.actions[t])
        np.testing.assert_array_equal(obs, e.obs[t + 1])
        assert reward == pytest.approx(e.rewards[t]) and info["distance"] == e.distance[t]


def test_lockstep_batch_gives_each_env_the_episode_it_gets_alone():
    # Deterministic actions: batching envs (of different lengths) must not mix their states.
    kin = [circle(duration_s=0.5), circle(duration_s=0.3, freq_hz=2.0)]
    envs = [MuSimEnv(kin) for _ in range(3)]
    resets = [{"options": {"condition": c}} for c in (0, 1, 0)]
    policy = MuSimPolicy(32, 6, n_ff=16, n_rnn=16, seed=2)
    together = run_episodes(policy, envs, resets, deterministic=True)
    for env, reset, got in zip(envs, resets, together):
        alone = run_episodes(policy, [env], [reset], deterministic=True)[0]
        assert got.length == alone.length == (51 if reset["options"]["condition"] == 0 else 31)
        # equal up to float rounding: a batch of 3 and of 1 take other BLAS paths
        np.testing.assert_allclose(got.actions, alone.actions, atol=1e-5)
        np.testing.assert_allclose(got.obs, alone.obs, atol=1e-4)


def test_replayed_unroll_reproduces_the_acting_policy_actions(arm_env):
    policy = MuSimPolicy(32, 6, n_ff=16, n_rnn=16, seed=5)
    e = run_episodes(policy, [arm_env], [{"seed": 0}], deterministic=True)[0]
    with torch.no_grad():
        again = policy.deterministic(policy(torch.from_numpy(e.obs)[None]))[0, :-1]
    np.testing.assert_allclose(again.numpy(), e.actions, atol=1e-6)


def test_simulated_mse_is_the_mean_squared_distance_and_hold_still_is_the_paths_spread(arm_env):
    policy = MuSimPolicy(32, 6, n_ff=16, n_rnn=16)
    ds = simulate(policy, arm_env)
    assert ds.rates.shape == (2, 101, 16) and ds.excitation.shape == (2, 101, 6)
    np.testing.assert_allclose(kinematic_mse(ds), (ds.distance ** 2).mean("time") * 1e4)
    # the hand starts on the path's first point and step t is scored on path sample t
    for c, path in enumerate([circle(), circle(freq_hz=0.5)]):
        expected = np.mean(np.sum((path / 10 - path[0] / 10) ** 2, axis=1))  # cm^2
        assert float(hold_still_mse(ds)[c]) == pytest.approx(expected, rel=1e-6)
    assert float(hold_still_mse(ds)[0]) == pytest.approx(32.0 * (1 - 1 / 101))  # 2 r^2 (1 - 1/101)


# --- neural constraints and ηµSim ---------------------------------------------------------------

def test_constraint_terms_equal_hand_computed_values_on_a_tiny_network():
    policy = MuSimPolicy(2, 1, n_ff=3, n_rnn=2, seed=0)
    obs = torch.randn(2, 4, 2, generator=torch.Generator().manual_seed(0))
    out = policy(obs)
    mask = torch.tensor([[1.0, 1.0, 1.0], [1.0, 1.0, 0.0]])  # 5 valid steps of the first 3
    terms = {k: float(v.detach()) for k, v in constraint_terms(policy, out, mask).items()}
    p = {n: v.detach().numpy() for n, v in policy.named_parameters()}
    weights = sum((p[n] ** 2).sum() for n in ("fc.weight", "rnn.weight_ih_l0", "mean.weight",
                                              "log_std.weight"))
    assert terms["reg_weights"] == pytest.approx(weights, rel=1e-6)
    valid = [(b, t) for b in range(2) for t in range(3) if mask[b, t]]
    rates = np.mean([(out.ff[b, t] ** 2).sum().item() + (out.rates[b, t] ** 2).sum().item()
                     for b, t in valid])
    assert terms["reg_rates"] == pytest.approx(rates, rel=1e-6)
    # the RNN's Jacobian dx_t/dx_{t-1}, by autograd, as the paper's "simple dynamics" term
    rnn = policy.rnn

    def step(x_prev, u):
        return torch.tanh(u @ rnn.weight_ih_l0.T + rnn.bias_ih_l0 + x_prev @ rnn.weight_hh_l0.T
                          + rnn.bias_hh_l0)

    norms = []
    for b, t in valid:
        x_prev = out.rates[b, t - 1].detach() if t > 0 else torch.zeros(2)
        u = out.ff[b, t].detach()
        jac = torch.autograd.functional.jacobian(lambda x, u=u: step(x, u), x_prev)
        norms.append(float((jac ** 2).sum()))
    assert terms["reg_dynamics"] == pytest.approx(np.mean(norms), rel=1e-5)


def test_a_zero_weight_switches_its_constraint_off():
    policy = MuSimPolicy(2, 1, n_ff=3, n_rnn=2)
    out = policy(torch.randn(1, 3, 2))
    terms = constraint_terms(policy, out, torch.ones(1, 3),
                             {"reg_weights": 0.0, "reg_rates": 0.01, "reg_dynamics": 0.0})
    terms = {k: float(v.detach()) for k, v in terms.items()}
    assert terms["reg_weights"] == 0.0 and terms["reg_dynamics"] == 0.0
    assert terms["reg_rates"] > 0.0


def test_nusim_loss_is_zero_on_the_recording_and_grows_with_the_squared_gap():
    rates = torch.rand(2, 5, 3)
    has = torch.ones(2, 5, 3)
    has[1, 3:] = 0.0  # not recorded there
    assert float(nusim_loss(rates, rates.clone(), has)) == 0.0
    off = rates + 0.2
    off[1, 3:] += 50.0  # unrecorded entries do not count
    assert float(nusim_loss(rates, off, has)) == pytest.approx(0.04, rel=1e-5)
    assert float(nusim_loss(rates, rates + 0.4, has)) == pytest.approx(0.16, rel=1e-5)


def test_recordings_must_have_one_row_per_control_step_of_each_condition(arm_env):
    good = np.zeros((2, 101, 3))
    good[0, :10] = np.nan  # unrecorded steps are allowed
    values, has = Recordings(good, units=[0, 4, 7]).tensors(arm_env, n_rnn=16)
    assert values.shape == has.shape == (2, 101, 3) and int(has.sum()) == 2 * 101 * 3 - 30
    with pytest.raises(InputError, match="condition 1: expected .time = 101"):
        Recordings([good[0], good[1, :90]], units=[0, 4, 7]).tensors(arm_env, n_rnn=16)
    with pytest.raises(InputError, match="distinct RNN unit"):
        Recordings(good, units=[0, 0, 16]).tensors(arm_env, n_rnn=16)


def test_nusim_training_pulls_the_constrained_units_to_the_recording():
    kin = circle(duration_s=0.2)

    def make_env():
        return MuSimEnv(kin, reward="musim")

    recorded = np.full((1, 21, 2), 0.5)
    settings = SACSettings(**{**TINY, "n_rounds": 8, "lr": 3e-3, "updates_per_round": 4})
    gap = {}
    for weight in (0.0, 1e4):
        agent, _ = train(make_env, dataclasses.replace(settings, nusim_weight=weight),
                         recordings=Recordings(recorded, units=[3, 9]))
        ds = simulate(agent.policy, make_env())
        gap[weight] = float(((ds.rates.sel(unit=[3, 9]) - 0.5) ** 2).mean())
    assert gap[1e4] < 0.02 < gap[0.0]


# --- settings, checkpoints and resume -----------------------------------------------------------

def test_bad_settings_are_value_errors_and_unknown_keys_input_errors():
    with pytest.raises(ValueError, match="sac.gamma"):
        SACSettings(gamma=1.5)
    with pytest.raises(ValueError, match="sac.critic"):
        SACSettings(critic="lstm")
    with pytest.raises(ValueError, match="sac.start_episodes"):
        SACSettings(batch_episodes=8, start_episodes=4)
    with pytest.raises(InputError, match="musim.sac.batch: unknown key"):
        SACSettings.from_mapping({"batch": 3})


def _make_elbow_env(delay_ms=0.0):
    theta = np.linspace(1.0, 1.3, 21)
    arc = 0.3 * np.stack([np.cos(theta), np.sin(theta)], -1)
    return MuSimEnv(arc, model="elbow2", kinematics_units="m",
                    centre=(arc.min(0) + arc.max(0)) / 2, reward="musim", delay_ms=delay_ms)


def test_resumed_run_equals_the_uninterrupted_run(tmp_path):
    settings = SACSettings(**{**TINY, "n_rounds": 5, "checkpoint_every": 2})
    agent, curves = train(_make_elbow_env, settings)
    path = tmp_path / "sac.pt"
    half = SACSettings(**{**TINY, "n_rounds": 3, "checkpoint_every": 2})
    train(_make_elbow_env, half, checkpoint=path)
    assert load_checkpoint(path)["round"] == 3
    resumed, resumed_curves = train(_make_elbow_env, settings, checkpoint=path)
    for (name, a), b in zip(agent.state_dict().items(), resumed.state_dict().values()):
        if isinstance(a, dict) and "state" in a:  # optimiser
            for sa, sb in zip(a["state"].values(), b["state"].values()):
                assert all(torch.equal(sa[k], sb[k]) for k in sa), name
        elif isinstance(a, dict):
            assert all(torch.equal(a[k], b[k]) for k in a), name
        else:
            assert torch.equal(a, b), name
    for name in curves.data_vars:
        if name != "wall_s":
            np.testing.assert_array_equal(curves[name], resumed_curves[name], err_msg=name)
    policy = policy_from_checkpoint(path)
    for a, b in zip(policy.parameters(), resumed.policy.parameters()):
        assert torch.equal(a, b)


def test_keep_best_returns_the_evaluated_policy_with_the_lowest_mse_and_survives_resume(tmp_path):
    settings = SACSettings(**{**TINY, "n_rounds": 6, "eval_every": 1, "keep": "best",
                              "checkpoint_every": 2})
    agent, curves = train(_make_elbow_env, settings)
    evals = curves["eval_mse"].values
    assert curves.attrs["kept_round"] == int(np.argmin(evals)) + 1
    # the returned policy scores exactly the best evaluation, not the last one
    kept = float(kinematic_mse(simulate(agent.policy, _make_elbow_env(), seed=settings.seed)).mean())
    assert kept == evals.min() < evals[-1]
    last, _ = train(_make_elbow_env, SACSettings(**{**TINY, "n_rounds": 6, "eval_every": 1}))
    assert float(kinematic_mse(simulate(last.policy, _make_elbow_env())).mean()) == evals[-1]
    path = tmp_path / "sac.pt"
    train(_make_elbow_env, SACSettings(**{**TINY, "n_rounds": 3, "eval_every": 1, "keep": "best",
                                          "checkpoint_every": 2}), checkpoint=path)
    resumed, resumed_curves = train(_make_elbow_env, settings, checkpoint=path)
    assert resumed_curves.attrs["kept_round"] == curves.attrs["kept_round"]
    for a, b in zip(agent.policy.parameters(), resumed.policy.parameters()):
        assert torch.equal(a, b)


def test_a_model_file_holds_the_kept_policy_only(tmp_path):
    agent, curves = train(_make_elbow_env, SACSettings(**{**TINY, "n_rounds": 2}))
    save_model(tmp_path / "m.pt", agent, 2, {k: curves[k].values for k in curves.data_vars})
    state = torch.load(tmp_path / "m.pt", weights_only=True)
    assert set(state["agent"]) == {"policy"} and "buffer" not in state
    policy = policy_from_checkpoint(tmp_path / "m.pt")
    for a, b in zip(policy.parameters(), agent.policy.parameters()):
        assert torch.equal(a, b)
    with pytest.raises(ValueError, match="not a µSim SAC file"):  # not resumable
        train(_make_elbow_env, SACSettings(**{**TINY, "n_rounds": 3}), checkpoint=tmp_path / "m.pt")


def test_the_delay_ramp_adds_one_step_every_delay_ramp_rounds_from_its_start():
    ramp = SACSettings(delay_ramp_start=3, delay_ramp_rounds=2)
    assert [ramp.delay_steps_at(r, 4) for r in range(13)] == [0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4, 4]
    assert [SACSettings().delay_steps_at(r, 4) for r in (0, 7)] == [4, 4]
    with pytest.raises(ValueError, match="sac.delay_ramp_start"):
        SACSettings(delay_ramp_start=-1)
    with pytest.raises(ValueError, match="sac.delay_ramp_rounds"):
        SACSettings(delay_ramp_rounds=0)


def _delayed_elbow_env():
    return _make_elbow_env(delay_ms=30.0)


def test_training_envs_follow_the_ramp_and_the_evaluation_env_keeps_the_full_delay():
    made, seen = [], []

    def make_env():
        made.append(_delayed_elbow_env())
        return made[-1]

    evaluation = _delayed_elbow_env()
    settings = SACSettings(**{**TINY, "n_rounds": 6, "delay_ramp_start": 2,
                              "delay_ramp_rounds": 1, "eval_every": 1})
    train(make_env, settings, eval_env=evaluation,
          on_round=lambda r, record: seen.append([e.delay_steps for e in made]))
    assert seen == [[0, 0], [0, 0], [1, 1], [2, 2], [3, 3], [3, 3]]
    assert evaluation.delay_steps == 3


def test_a_critic_of_the_state_trains_as_one_of_the_observation_without_delay_and_not_with_it():
    def run(make_env, critic_input):
        agent, curves = train(make_env, SACSettings(**{**TINY, "n_rounds": 3,
                                                       "critic_input": critic_input}))
        return agent, curves["loss_critic"].values

    (a, loss_a), (b, loss_b) = run(_make_elbow_env, "observation"), run(_make_elbow_env, "state")
    np.testing.assert_array_equal(loss_a, loss_b)
    assert all(torch.equal(x, y) for x, y in zip(a.critic.parameters(), b.critic.parameters()))
    (_, delayed_a), (_, delayed_b) = (run(_delayed_elbow_env, c) for c in ("observation", "state"))
    assert not np.array_equal(delayed_a[np.isfinite(delayed_a)], delayed_b[np.isfinite(delayed_b)])


def test_a_file_written_before_a_setting_existed_reads_it_at_its_default(tmp_path, caplog):
    path = tmp_path / "sac.pt"
    train(_make_elbow_env, SACSettings(**{**TINY, "n_rounds": 1}), checkpoint=path)
    state = torch.load(path, weights_only=True)
    for key in ("critic_input", "delay_ramp_start", "delay_ramp_rounds"):
        del state["settings"][key]
    torch.save(state, path)
    assert saved_settings(load_checkpoint(path))["critic_input"] == "observation"
    with caplog.at_level("INFO", logger="motorloop"):
        _, curves = train(_make_elbow_env, SACSettings(**{**TINY, "n_rounds": 2}),
                          checkpoint=path)
    assert "resumed from" in caplog.text and "at round 1" in caplog.text  # not refused
    assert curves.sizes["round"] == 2


def test_resume_with_other_settings_is_refused(tmp_path):
    path = tmp_path / "sac.pt"
    train(_make_elbow_env, SACSettings(**{**TINY, "n_rounds": 1}), checkpoint=path)
    with pytest.raises(ValueError, match=r"lr: 0.0003 -> 0.001"):
        train(_make_elbow_env, SACSettings(**{**TINY, "n_rounds": 2, "lr": 1e-3}),
              checkpoint=path)


# --- learning -----------------------------------------------------------------------------------

def test_sac_learns_to_track_an_elbow_path_that_the_untrained_controller_misses():
    # elbow2 sweeps 1.8 -> 1.0 rad in 0.4 s (24 cm of hand travel); holding still scores 188 cm^2
    theta = np.linspace(1.8, 1.0, 41)
    arc = 0.3 * np.stack([np.cos(theta), np.sin(theta)], -1)

    def make_env():
        return MuSimEnv(arc, model="elbow2", kinematics_units="m",
                        centre=(arc.min(0) + arc.max(0)) / 2, reward="musim")

    settings = SACSettings(n_rounds=40, n_envs=4, updates_per_round=4, batch_episodes=8,
                           n_ff=32, n_rnn=32, critic_hidden=32, lr=1e-3, tau=0.02,
                           init_temperature=0.05, seed=3, log_every=100)
    env = make_env()
    untrained = MuSimPolicy(env.observation_space.shape[0], 2, 32, 32, seed=3)
    agent, curves = train(make_env, settings)
    trained = simulate(agent.policy, env)
    hold, before = float(hold_still_mse(trained)[0]), float(kinematic_mse(simulate(untrained,
                                                                                   env))[0])
    after = float(kinematic_mse(trained)[0])
    assert hold == pytest.approx(188.1, abs=0.1)
    assert before > hold / 4  # the untrained controller does not reach the bar
    assert after < hold / 4 and after < before / 4
    assert curves.episode_return[-5:].mean() > curves.episode_return[:5].mean()
