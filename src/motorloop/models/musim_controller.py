"""The µSim controller of P2 §3.10-3.11: the RNN policy (the model of motor cortex) and its critics.

Policy (§3.11), for an observation sequence ``s_0 .. s_T`` from the start of an episode::

    u_t = tanh(W_U s_t + b_U)                            feed-forward layer (N1 = 256)
    x_t = tanh(W_I u_t + b_I + W_H x_{t-1} + b_H)        RNN layer, x_{-1} = 0 (N2 = 256)
    mean_t = W_Z x_t + b_Z,  log_std_t = clamp(W_S x_t + b_S, log_std_min, log_std_max)
    a_t = low + (high - low) (tanh(v_t) + 1) / 2,        v_t ~ N(mean_t, exp(log_std_t)^2)

so the excitation of every muscle lies in ``[low, high]`` (the env's ``[0, 1]``). ``x`` is the
activity compared with recorded motor cortex; :class:`PolicyOutput` returns it with the first
layer's ``u``. Weights follow the reference code: Xavier-uniform linear layers with zero biases,
the RNN in PyTorch's default range ``U(-1/sqrt(N2), 1/sqrt(N2))``, all drawn from ``seed``.

Critics (§3.10): two independent Q networks (twin Q, the minimum is used) of one of two kinds.

- ``rnn`` (SPEC: two RNN layers of 256): the first layer reads the observations, the second the
  first's state and the action::

      y_t = tanh(V_1 s_t + c_1 + U_1 y_{t-1})
      z_t = tanh(V_2 [y_t, a_t] + c_2 + U_2 z_{t-1}),   Q_t = w . z_t + c

  The history ``z_{t-1}`` is that of the actions taken; the value of any other action ``a`` at
  step t (the policy's, the target's) replaces ``a_t`` in the last step only, so one unroll over
  the episode prices every alternative action at once (:meth:`TwinCritic.context`, then
  :meth:`TwinCritic.q`).
- ``feedforward`` (the reference code's double critic): ``Q = MLP([s_t, a_t])`` with two ReLU
  layers of the same width.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import nn

from motorloop.validation import check_integer

__all__ = [
    "CRITIC_KINDS",
    "FeedForwardQ",
    "MuSimPolicy",
    "PolicyOutput",
    "RecurrentQ",
    "TwinCritic",
    "ablated_policy",
    "squashed_log_prob",
]

CRITIC_KINDS = ("rnn", "feedforward")
_LOG2 = math.log(2.0)


def _init_linear(layer: nn.Linear, gen: torch.Generator) -> None:
    nn.init.xavier_uniform_(layer.weight, generator=gen)
    nn.init.zeros_(layer.bias)


def _init_rnn(rnn: nn.RNN, gen: torch.Generator) -> None:
    bound = 1.0 / math.sqrt(rnn.hidden_size)
    for p in rnn.parameters():
        nn.init.uniform_(p, -bound, bound, generator=gen)


def squashed_log_prob(v: torch.Tensor, mean: torch.Tensor, log_std: torch.Tensor,
                      half_range: torch.Tensor) -> torch.Tensor:
    """log density of ``a = low + half_range (tanh(v) + 1)`` for ``v ~ N(mean, exp(log_std)^2)``.

    Change of variables: ``log N(v) - sum log(half_range (1 - tanh(v)^2))`` over the last axis,
    with ``log(1 - tanh(v)^2) = 2 (log 2 - v - softplus(-2 v))`` (exact and finite where tanh
    rounds to 1).
    """
    z = (v - mean) * torch.exp(-log_std)
    log_normal = -0.5 * z.square() - log_std - 0.5 * math.log(2.0 * math.pi)
    log_jacobian = torch.log(half_range) + 2.0 * (_LOG2 - v - F.softplus(-2.0 * v))
    return (log_normal - log_jacobian).sum(-1)


@dataclass
class PolicyOutput:
    """One unroll of the policy over (batch, time).

    Attributes
    ----------
    mean, log_std : Tensor (batch, time, n_actions)
        The Gaussian before squashing (log_std clamped).
    ff : Tensor (batch, time, n_ff)
        First-layer activity ``u``.
    rates : Tensor (batch, time, n_rnn)
        RNN activity ``x`` (the model of motor cortex).
    h : Tensor (batch, n_rnn)
        The RNN state after the last step (to carry on step by step).
    """

    mean: torch.Tensor
    log_std: torch.Tensor
    ff: torch.Tensor
    rates: torch.Tensor
    h: torch.Tensor


class MuSimPolicy(nn.Module):
    """Feed-forward -> RNN -> squashed Gaussian policy over muscle excitations (P2 §3.11).

    Parameters
    ----------
    n_obs, n_actions : int
        Observation size and number of muscles.
    n_ff, n_rnn : int
        Widths of the feed-forward and RNN layers (N1 = N2 = 256 in the paper).
    action_low, action_high : float or sequence
        Bounds of the excitations (the env's action space; [0, 1] for muscles).
    log_std_min, log_std_max : float
        Clamp of the log standard deviation (reference code: -20, 2).
    seed : int
        Seed of the initial weights.
    """

    def __init__(self, n_obs: int, n_actions: int, n_ff: int = 256, n_rnn: int = 256,
                 action_low=0.0, action_high=1.0, log_std_min: float = -20.0,
                 log_std_max: float = 2.0, seed: int = 0):
        super().__init__()
        for name, value in (("n_obs", n_obs), ("n_actions", n_actions), ("n_ff", n_ff),
                            ("n_rnn", n_rnn)):
            check_integer(value, name, 1)
        if not log_std_min < log_std_max:
            raise ValueError(f"need log_std_min < log_std_max, got {log_std_min}, {log_std_max}")
        low = torch.as_tensor(action_low, dtype=torch.float32).expand(n_actions).clone()
        high = torch.as_tensor(action_high, dtype=torch.float32).expand(n_actions).clone()
        if not (torch.isfinite(low).all() and torch.isfinite(high).all() and (high > low).all()):
            raise ValueError(f"action bounds must be finite with high > low, got {low.tolist()}, "
                             f"{high.tolist()}")
        self.n_obs, self.n_actions, self.n_ff, self.n_rnn = n_obs, n_actions, n_ff, n_rnn
        self.log_std_min, self.log_std_max = float(log_std_min), float(log_std_max)
        self.register_buffer("action_low", low)
        self.register_buffer("half_range", 0.5 * (high - low))
        self.fc = nn.Linear(n_obs, n_ff)
        self.rnn = nn.RNN(n_ff, n_rnn, nonlinearity="tanh", batch_first=True)
        self.mean = nn.Linear(n_rnn, n_actions)
        self.log_std = nn.Linear(n_rnn, n_actions)
        gen = torch.Generator().manual_seed(int(seed))
        for layer in (self.fc, self.mean, self.log_std):
            _init_linear(layer, gen)
        _init_rnn(self.rnn, gen)

    def initial_state(self, batch_size: int) -> torch.Tensor:
        """The RNN state before an episode's first step (zeros, as in the reference code)."""
        return torch.zeros(batch_size, self.n_rnn, device=self.fc.weight.device)

    def forward(self, obs: torch.Tensor, h: torch.Tensor | None = None) -> PolicyOutput:
        """Unroll over ``obs`` (batch, time, n_obs) from state ``h`` (batch, n_rnn; None: zeros)."""
        if obs.ndim != 3 or obs.shape[-1] != self.n_obs:
            raise ValueError(f"obs must be (batch, time, {self.n_obs}), got {tuple(obs.shape)}")
        ff = torch.tanh(self.fc(obs))
        h0 = None if h is None else h.unsqueeze(0)
        rates, h_last = self.rnn(ff, h0)
        log_std = self.log_std(rates).clamp(self.log_std_min, self.log_std_max)
        return PolicyOutput(self.mean(rates), log_std, ff, rates, h_last[0])

    def squash(self, v: torch.Tensor) -> torch.Tensor:
        """Excitations ``low + half_range (tanh(v) + 1)``."""
        return self.action_low + self.half_range * (torch.tanh(v) + 1.0)

    def sample(self, out: PolicyOutput,
               generator: torch.Generator | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """Reparameterised draw: (excitations (..., n_actions), log-probability (...))."""
        noise = torch.randn(out.mean.shape, generator=generator, device=out.mean.device)
        v = out.mean + torch.exp(out.log_std) * noise
        return self.squash(v), squashed_log_prob(v, out.mean, out.log_std, self.half_range)

    def deterministic(self, out: PolicyOutput) -> torch.Tensor:
        """The squashed mean (the evaluation action)."""
        return self.squash(out.mean)


def ablated_policy(policy: MuSimPolicy, zero_inputs: Sequence[int] = (),
                   recurrent: bool = False) -> MuSimPolicy:
    """A copy of ``policy`` with inputs or recurrent connections removed (P2 Fig. 4 ablations).

    Parameters
    ----------
    policy : MuSimPolicy
        Left unchanged.
    zero_inputs : sequence of int
        Observation slots the copy ignores: their columns of ``W_U`` are zero, which is exactly
        the policy fed 0 in those slots (the first layer is affine, so a zero weight and a zero
        input add the same exact 0 to every pre-activation).
    recurrent : bool
        Also zero ``W_H``: ``x_t = tanh(W_I u_t + b_I + b_H)`` depends on the current input only.
        The biases stay: ``b_I + b_H`` is one constant drive that PyTorch happens to store in two
        halves, not a connection between units.

    Returns
    -------
    MuSimPolicy
    """
    index = [int(i) for i in zero_inputs]
    bad = [i for i in index if not 0 <= i < policy.n_obs]
    if bad:
        raise ValueError(f"zero_inputs {bad} outside the {policy.n_obs} observation slots")
    ablated = copy.deepcopy(policy)
    with torch.no_grad():
        ablated.fc.weight[:, index] = 0.0
        if recurrent:
            ablated.rnn.weight_hh_l0.zero_()
    return ablated


class RecurrentQ(nn.Module):
    """One Q network of two RNN layers (see the module docstring).

    Parameters
    ----------
    n_obs, n_actions, hidden : int
    gen : torch.Generator
        Source of the initial weights.
    """

    def __init__(self, n_obs: int, n_actions: int, hidden: int, gen: torch.Generator):
        super().__init__()
        self.hidden = hidden
        self.rnn_obs = nn.RNN(n_obs, hidden, nonlinearity="tanh", batch_first=True)
        self.rnn_act = nn.RNN(hidden + n_actions, hidden, nonlinearity="tanh", batch_first=True)
        self.head = nn.Linear(hidden, 1)
        _init_rnn(self.rnn_obs, gen)
        _init_rnn(self.rnn_act, gen)
        _init_linear(self.head, gen)

    def context(self, obs: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        """Pre-activation of the second layer without its action term, at steps 0 .. T.

        ``obs`` (batch, T + 1, n_obs) and the actions taken ``actions`` (batch, T, n_actions);
        returns (batch, T + 1, hidden).
        """
        y, _ = self.rnn_obs(obs)
        z, _ = self.rnn_act(torch.cat([y[:, :-1], actions], -1))
        z_prev = torch.cat([torch.zeros_like(z[:, :1]), z], 1)
        r = self.rnn_act
        w_y = r.weight_ih_l0[:, : self.hidden]
        return y @ w_y.T + z_prev @ r.weight_hh_l0.T + (r.bias_ih_l0 + r.bias_hh_l0)

    def q(self, context: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        """Q at steps 0 .. k-1 of ``context`` for ``actions`` (batch, k, n_actions)."""
        w_a = self.rnn_act.weight_ih_l0[:, self.hidden:]
        k = actions.shape[1]
        return self.head(torch.tanh(context[:, :k] + actions @ w_a.T)).squeeze(-1)


class FeedForwardQ(nn.Module):
    """One Q network ``MLP([s_t, a_t])`` with two ReLU layers (the reference code's critic)."""

    def __init__(self, n_obs: int, n_actions: int, hidden: int, gen: torch.Generator):
        super().__init__()
        self.layers = nn.ModuleList([nn.Linear(n_obs + n_actions, hidden),
                                     nn.Linear(hidden, hidden), nn.Linear(hidden, 1)])
        for layer in self.layers:
            _init_linear(layer, gen)

    def context(self, obs: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        """The observations themselves (a feed-forward Q has no history)."""
        return obs

    def q(self, context: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        x = torch.cat([context[:, : actions.shape[1]], actions], -1)
        x = F.relu(self.layers[0](x))
        x = F.relu(self.layers[1](x))
        return self.layers[2](x).squeeze(-1)


class TwinCritic(nn.Module):
    """Two independent Q networks of one kind (``rnn`` or ``feedforward``).

    Parameters
    ----------
    n_obs, n_actions : int
    hidden : int
        Width of each layer (256 in the paper).
    kind : {"rnn", "feedforward"}
    seed : int
        Seed of the initial weights.
    """

    def __init__(self, n_obs: int, n_actions: int, hidden: int = 256, kind: str = "rnn",
                 seed: int = 0):
        super().__init__()
        for name, value in (("n_obs", n_obs), ("n_actions", n_actions), ("hidden", hidden)):
            check_integer(value, name, 1)
        if kind not in CRITIC_KINDS:
            raise ValueError(f"critic kind must be one of {CRITIC_KINDS}, got {kind!r}")
        self.kind = kind
        net = RecurrentQ if kind == "rnn" else FeedForwardQ
        gen = torch.Generator().manual_seed(int(seed))
        self.q1 = net(n_obs, n_actions, hidden, gen)
        self.q2 = net(n_obs, n_actions, hidden, gen)

    def context(self, obs: torch.Tensor,
                actions: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Each network's summary of an episode: ``obs`` (B, T + 1, ·), ``actions`` (B, T, ·)."""
        return self.q1.context(obs, actions), self.q2.context(obs, actions)

    def q(self, context: tuple[torch.Tensor, torch.Tensor],
          actions: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(Q1, Q2), each (batch, k), of ``actions`` (batch, k, n_actions) at steps 0 .. k-1."""
        return self.q1.q(context[0], actions), self.q2.q(context[1], actions)
