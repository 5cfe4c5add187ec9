"""Dynamics model of the robot MPC (P3 §2.6): MLP 3 x 256, Adam 1e-3, batch 256, uniform replay.

The network predicts the standardised change of the state, s' = s + sigma_delta * net((s - mu) /
sigma, a); predicting the change keeps the identity map free, and standardising gives positions
(m), velocities (m per step) and angles (rad) one scale, so that the prediction error is one
distance: the norm of the standardised error, the d_p of the DTDM objective.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from motorloop.validation import check_integer

__all__ = ["DynamicsModel", "ReplayBuffer", "mse_loss", "prediction_distances"]

_STD_FLOOR = 1e-6  # a state entry that never changed in the data (e.g. yaw of a flat block)


class DynamicsModel(nn.Module):
    """Deterministic next-state model s' = f(s, a).

    Parameters
    ----------
    obs_dim, action_dim : int
        Sizes of the state and the action.
    hidden : int
        Units per hidden layer (paper: 256).
    n_layers : int
        Hidden layers (paper: 3), ReLU.

    Notes
    -----
    Call `set_normalisation` once with representative data before training; the statistics are
    buffers (saved with the state dict) and stay fixed afterwards, so the meaning of the error
    distance does not drift while the model adapts.
    """

    def __init__(self, obs_dim: int, action_dim: int, hidden: int = 256, n_layers: int = 3):
        super().__init__()
        for name, value in (("obs_dim", obs_dim), ("action_dim", action_dim),
                            ("hidden", hidden), ("n_layers", n_layers)):
            check_integer(value, name, 1)
        self.obs_dim, self.action_dim = int(obs_dim), int(action_dim)
        layers, width = [], obs_dim + action_dim
        for _ in range(n_layers):
            layers += [nn.Linear(width, hidden), nn.ReLU()]
            width = hidden
        layers.append(nn.Linear(width, obs_dim))
        self.net = nn.Sequential(*layers)
        self.register_buffer("obs_mean", torch.zeros(obs_dim))
        self.register_buffer("obs_std", torch.ones(obs_dim))
        self.register_buffer("delta_std", torch.ones(obs_dim))

    def set_normalisation(self, obs, next_obs) -> None:
        """Fix the standardisation from transitions (arrays of shape (n, obs_dim), n >= 2)."""
        obs = torch.as_tensor(obs, dtype=torch.float32)
        next_obs = torch.as_tensor(next_obs, dtype=torch.float32)
        if obs.ndim != 2 or obs.shape != next_obs.shape or obs.shape[1] != self.obs_dim:
            raise ValueError("set_normalisation: expected two arrays of shape "
                             f"(n, {self.obs_dim}), got {tuple(obs.shape)} and "
                             f"{tuple(next_obs.shape)}")
        if obs.shape[0] < 2:
            raise ValueError("set_normalisation: needs at least 2 transitions")
        self.obs_mean.copy_(obs.mean(0))
        self.obs_std.copy_(obs.std(0).clamp_min(_STD_FLOOR))
        self.delta_std.copy_((next_obs - obs).std(0).clamp_min(_STD_FLOOR))

    def normalised_delta(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """Network output: the predicted state change in units of ``delta_std``."""
        return self.net(torch.cat([(obs - self.obs_mean) / self.obs_std, action], dim=-1))

    def forward(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """Predicted next state, shape (..., obs_dim), for batched states and actions."""
        return obs + self.delta_std * self.normalised_delta(obs, action)


def prediction_distances(model: DynamicsModel, obs, action, next_obs) -> torch.Tensor:
    """Norm of the standardised prediction error per transition, || (s' - f(s, a)) / sigma_delta ||.

    Returns
    -------
    torch.Tensor, shape (n,)
        Differentiable in the model's parameters.
    """
    target = (next_obs - obs) / model.delta_std
    return torch.linalg.vector_norm(model.normalised_delta(obs, action) - target, dim=-1)


def mse_loss(model: DynamicsModel, obs, action, next_obs) -> torch.Tensor:
    """Plain regression objective (paper eq. 8) on the standardised state change."""
    target = (next_obs - obs) / model.delta_std
    return ((model.normalised_delta(obs, action) - target) ** 2).mean()


class ReplayBuffer:
    """Fixed-capacity ring buffer of transitions (s, a, s') with uniform sampling.

    Parameters
    ----------
    obs_dim, action_dim : int
        Sizes of the state and the action.
    capacity : int
        Most transitions kept (paper: 10^6); the oldest are overwritten.
    """

    def __init__(self, obs_dim: int, action_dim: int, capacity: int = 1_000_000):
        self.capacity = check_integer(capacity, "capacity", 1)
        self.obs_dim, self.action_dim = int(obs_dim), int(action_dim)
        # Storage grows by doubling up to the capacity: 10^6 transitions preallocated would take
        # ~220 MB per buffer, and the adaptation experiment copies the buffer once per arm.
        size = min(self.capacity, 4096)
        self.obs = np.zeros((size, obs_dim), dtype=np.float32)
        self.action = np.zeros((size, action_dim), dtype=np.float32)
        self.next_obs = np.zeros((size, obs_dim), dtype=np.float32)
        self.n_added = 0  # total transitions ever added (a clock for `since`)

    def _reserve(self, n: int) -> None:
        size = self.obs.shape[0]
        if size >= self.capacity or self.n_added + n <= size:
            return
        new = min(self.capacity, max(2 * size, self.n_added + n))
        for name in ("obs", "action", "next_obs"):
            old = getattr(self, name)
            grown = np.zeros((new, old.shape[1]), dtype=old.dtype)
            grown[:size] = old
            setattr(self, name, grown)

    def __len__(self) -> int:
        return min(self.n_added, self.capacity)

    def add(self, obs, action, next_obs) -> None:
        """Append transitions: arrays of shape (n, obs_dim), (n, action_dim), (n, obs_dim)."""
        obs, action, next_obs = (np.asarray(x, dtype=np.float32) for x in (obs, action, next_obs))
        n = obs.shape[0]
        if (obs.shape != (n, self.obs_dim) or next_obs.shape != obs.shape
                or action.shape != (n, self.action_dim)):
            raise ValueError(f"add: shapes {obs.shape}, {action.shape}, {next_obs.shape} do not "
                             f"match (n, {self.obs_dim}), (n, {self.action_dim})")
        if not all(np.isfinite(x).all() for x in (obs, action, next_obs)):
            raise ValueError("add: transitions contain NaN or infinite values")
        self._reserve(n)
        idx = (self.n_added + np.arange(n)) % self.capacity
        self.obs[idx], self.action[idx], self.next_obs[idx] = obs, action, next_obs
        self.n_added += n

    def sample(self, batch_size: int, generator: torch.Generator, since: int = 0):
        """Uniform mini-batch (with replacement) of the transitions added at or after `since`.

        Parameters
        ----------
        batch_size : int
            Transitions to draw.
        generator : torch.Generator
            Source of the indices.
        since : int
            Value of `n_added` from which transitions count (0: the whole buffer).

        Returns
        -------
        tuple of torch.Tensor
            ``(obs, action, next_obs)``, float32.
        """
        first = max(int(since), self.n_added - self.capacity, 0)
        n = self.n_added - first
        if n < 1:
            raise ValueError(f"sample: no transitions added since {since}")
        idx = (first + torch.randint(n, (int(batch_size),), generator=generator).numpy()) \
            % self.capacity
        return tuple(torch.from_numpy(a[idx]) for a in (self.obs, self.action, self.next_obs))

    def window(self, since: int = 0):
        """All transitions added at or after `since`, in order, as float32 tensors."""
        first = max(int(since), self.n_added - self.capacity, 0)
        idx = np.arange(first, self.n_added) % self.capacity
        return tuple(torch.from_numpy(a[idx]) for a in (self.obs, self.action, self.next_obs))
