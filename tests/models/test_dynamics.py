"""Dynamics MLP and uniform replay of the robot MPC (P3 §2.6)."""

import numpy as np
import pytest
import torch

from motorloop.models.dynamics import DynamicsModel, ReplayBuffer, mse_loss, prediction_distances


@pytest.fixture
def one_thread():
    """Small-matrix training: one thread avoids oversubscribing the shared 2 cores."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


def test_model_has_three_hidden_layers_of_256_and_predicts_batched_next_states():
    model = DynamicsModel(obs_dim=6, action_dim=2)
    linear = [m for m in model.net if isinstance(m, torch.nn.Linear)]
    assert [m.out_features for m in linear] == [256, 256, 256, 6]
    out = model(torch.zeros(500, 6), torch.zeros(500, 2))
    assert out.shape == (500, 6)


def test_model_learns_a_linear_system_with_adam_batch_256(one_thread):
    rng = np.random.default_rng(0)
    a_mat = rng.normal(scale=0.1, size=(4, 4))
    b_mat = rng.normal(scale=0.1, size=(2, 4))
    s = rng.normal(size=(4000, 4)).astype(np.float32)
    a = rng.uniform(-1, 1, size=(4000, 2)).astype(np.float32)
    nxt = (s + s @ a_mat + a @ b_mat).astype(np.float32)
    torch.manual_seed(0)
    model = DynamicsModel(4, 2)
    model.set_normalisation(s, nxt)
    buffer = ReplayBuffer(4, 2)
    buffer.add(s, a, nxt)
    opt = torch.optim.Adam(model.parameters(), lr=1e-3)
    gen = torch.Generator().manual_seed(0)
    with torch.no_grad():
        before = float(mse_loss(model, *map(torch.from_numpy, (s, a, nxt))))
    for _ in range(300):
        loss = mse_loss(model, *buffer.sample(256, gen))
        opt.zero_grad()
        loss.backward()
        opt.step()
    with torch.no_grad():
        after = float(mse_loss(model, *map(torch.from_numpy, (s, a, nxt))))
    assert after < 0.02 * before


def test_prediction_distance_is_the_norm_of_the_standardised_error():
    model = DynamicsModel(2, 1, hidden=4, n_layers=1)
    torch.nn.init.zeros_(model.net[-1].weight)
    torch.nn.init.zeros_(model.net[-1].bias)  # predicts "no change"
    model.delta_std.copy_(torch.tensor([0.5, 2.0]))
    obs = torch.zeros(1, 2)
    d = prediction_distances(model, obs, torch.zeros(1, 1), torch.tensor([[1.5, 8.0]]))
    assert float(d.detach()) == pytest.approx(np.hypot(3.0, 4.0))


def test_replay_samples_uniformly_and_only_after_since():
    buffer = ReplayBuffer(1, 1)
    values = np.arange(100, dtype=np.float32)[:, None]
    buffer.add(values, values, values)
    gen = torch.Generator().manual_seed(0)
    obs, _, _ = buffer.sample(20_000, gen, since=60)
    drawn = obs.numpy().ravel()
    assert drawn.min() == 60 and drawn.max() == 99
    counts = np.bincount(drawn.astype(int) - 60, minlength=40)
    assert counts.min() > 0.8 * 500 and counts.max() < 1.2 * 500


def test_replay_overwrites_the_oldest_transitions_when_full():
    buffer = ReplayBuffer(1, 1, capacity=5)
    for start in (0, 5):
        x = np.arange(start, start + 5, dtype=np.float32)[:, None]
        buffer.add(x, x, x)
    assert len(buffer) == 5 and buffer.n_added == 10
    obs, _, _ = buffer.window()
    assert obs.numpy().ravel().tolist() == [5, 6, 7, 8, 9]


def test_replay_rejects_nan_and_mismatched_transitions():
    buffer = ReplayBuffer(2, 1)
    with pytest.raises(ValueError, match="NaN"):
        buffer.add([[0.0, float("nan")]], [[0.0]], [[0.0, 0.0]])
    with pytest.raises(ValueError, match="shapes"):
        buffer.add([[0.0, 0.0]], [[0.0, 1.0]], [[0.0, 0.0]])
    with pytest.raises(ValueError, match="no transitions"):
        buffer.sample(4, torch.Generator(), since=0)
