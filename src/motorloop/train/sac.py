"""Soft actor-critic for the µSim controller (P2 §3.9-3.13), replaying whole episodes.

Algorithm (Haarnoja et al. 2018, SAC with automatic temperature, as in the µSim reference code):
twin critics with Polyak-averaged target copies, ``gamma = 0.99``, Adam for critic, policy and
temperature, target entropy ``-n_actions``. Each update takes the critic, policy and temperature
losses on one batch with the networks as they are (the policy is scored by the critic before this
update's critic step, so one unroll of the critic serves both), steps all three, then moves the
target copies.

Replay and the RNN state. The buffer holds whole episodes (observations, actions, rewards, whether
the episode terminated, its condition). An update samples ``batch_episodes`` distinct episodes,
pads them to the longest, and unrolls the policy and the critics over each from its first step with
a zero RNN state, exactly as the episode was acted (the acting policy starts every episode at zero
too). No hidden state is stored, so none goes stale, and no burn-in is needed: µSim episodes are
one recorded condition (a few hundred control steps). The unroll over ``obs_0 .. obs_L`` gives, in
one pass, the policy's actions at every step: those at ``t < L`` for the policy loss and the
temperature, those at ``t + 1`` for the critic target

    y_t = r_t + gamma (1 - terminated_t) (min_i Q'_i(h_{t+1}, a'_{t+1}) - alpha log pi(a'_{t+1})),

which bootstraps from the last observation of an episode cut at the path's end (a time limit) and
not of one ended by the env's termination rule. Losses are means over the valid steps of the batch.

Data collection runs ``n_envs`` env copies in lockstep (:func:`~.musim_rollout.run_episodes`): one
*round* is one episode per env followed by ``updates_per_round`` updates. Each round draws its
resets and action noise, and each update its episodes and noise, from a generator seeded by
``(seed, round[, update])``; a checkpoint at the end of a round holds the networks, the optimisers,
the temperature, the replay buffer, the curves and the best evaluated policy so far, so a run
resumed from it continues exactly as the uninterrupted run. With ``keep: best`` the run returns
the evaluated policy with the lowest deterministic MSE on the training conditions (the evaluation
of a SAC policy swings from one evaluation to the next), else the last one.

Delayed feedback (§2.6). With the env's sensory delay the policy acts on old observations, but
the critics may read the present state instead (``critic_input: state``, the env's undelayed
observation, kept beside each observation in the replay): they only train the policy and are
discarded after training, so what the policy (the model of motor cortex) sees is unchanged, while
Q-values of the delayed observation and the action would depend on steps the critic cannot see.
``delay_ramp_start`` adds a curriculum: the training envs run without delay before that round and
gain one control step of delay every ``delay_ramp_rounds`` rounds up to the configured one; the
evaluation env (``eval_mse``, ``keep: best``) always has the full delay.

Neural constraints (§3.12) are added to the policy loss; ``T`` is the number of valid steps in the
batch, ``u_t`` the feed-forward layer's activity, ``x_t`` the RNN's:

- weights (alpha = 0.001): ``||W_U||^2 + ||W_I||^2 + ||W_Z||^2 + ||W_S||^2``, the input weights of
  the feed-forward and RNN layers and the output weights of the mean and log-std heads (the
  reference code's set; squared Frobenius norms);
- firing rates (beta = 0.01): ``(1/T) sum_t (||u_t||^2 + ||x_t||^2)``, both layers as in the
  reference code;
- simple dynamics (zeta = 0.1): ``(1/T) sum_t ||diag(1 - x_t^2) W_H||_F^2``, the squared Frobenius
  norm of the RNN's Jacobian ``dx_t/dx_{t-1}`` (the paper cites its ref. [21] for the term; this
  form is the reference code's ``_policy_loss_2``);
- ηµSim (§3.13, weight 1e4): ``mean (x_t[units] - n_t)^2`` over the recorded units, the valid
  steps of the sampled episodes and the time points that have a recording
  (:class:`Recordings`).

The paper's equations are lost from its text; it averages over "the cumulative time points", as
here, where the reference code sums over the batch (so its weights would scale with the batch
size). Each weight is a setting; 0 switches its term off (and skips computing it).
"""

from __future__ import annotations

import copy
import logging
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
import xarray as xr

from motorloop.errors import InputError, dataclass_kwargs
from motorloop.io import checkpoints
from motorloop.models.musim_controller import CRITIC_KINDS, MuSimPolicy, PolicyOutput, TwinCritic
from motorloop.train.musim_rollout import Episode, kinematic_mse, run_episodes, simulate
from motorloop.validation import check_choice, check_integer, check_positive_real, check_real

__all__ = [
    "CHECKPOINT_FORMAT",
    "CURVES",
    "MODEL_FORMAT",
    "RESUMABLE",
    "EpisodeBatch",
    "EpisodeReplay",
    "Recordings",
    "SACAgent",
    "SACSettings",
    "constraint_terms",
    "load_checkpoint",
    "nusim_loss",
    "policy_from_checkpoint",
    "save_checkpoint",
    "save_model",
    "saved_settings",
    "soft_update",
    "temperature_loss",
    "train",
]

log = logging.getLogger("motorloop")

CHECKPOINT_FORMAT = "motorloop-p2-sac-checkpoint-1"
MODEL_FORMAT = "motorloop-p2-sac-model-1"
# Settings that do not change what a run computes up to a round; a resumed run may change them.
RESUMABLE = ("n_rounds", "checkpoint_every", "log_every", "eval_every")
CURVES = ("env_steps", "updates", "episode_return", "kinematic_mse", "eval_mse", "loss_critic",
          "loss_policy", "loss_temperature", "alpha", "entropy", "reg_weights", "reg_rates",
          "reg_dynamics", "loss_nusim", "wall_s")
KEEP = ("last", "best")
CRITIC_INPUTS = ("observation", "state")
_UPDATE_KEYS = ("loss_critic", "loss_policy", "loss_temperature", "entropy", "reg_weights",
                "reg_rates", "reg_dynamics", "loss_nusim")


@dataclass(frozen=True)
class SACSettings:
    """Settings of a µSim SAC run (one ``musim.sac`` config block).

    Defaults: the paper's values where it gives them (gamma, widths, constraint weights), else the
    reference code's (tau, lr, initial temperature, log-std clamp, 8 episodes a batch); the run's
    sizes (rounds, envs, updates, buffer) are ours.

    Attributes
    ----------
    n_rounds : int
        Rounds of training; a round is one episode in each env, then ``updates_per_round``
        updates.
    n_envs : int
        Environment copies stepped in lockstep.
    updates_per_round : int
        Gradient updates after each round (once the buffer holds ``start_episodes``).
    batch_episodes : int
        Whole episodes per update.
    buffer_episodes : int
        Replay capacity in episodes (the oldest is dropped first).
    start_episodes : int or None
        Episodes in the buffer before the first update (None: ``batch_episodes``).
    gamma, tau : float
        Discount (0.99) and Polyak rate of the target critics (0.005).
    lr : float
        Adam step size of critic, policy and temperature.
    init_temperature : float
        Initial alpha (the reference code: 1).
    target_entropy : float or None
        None: ``-n_actions``. The entropy is that of the excitations in ``[low, high]`` (the
        reference code's convention; stable-baselines3 measures it in ``[-1, 1]``, where the same
        number asks for ``log 2`` nats less per muscle).
    grad_clip : float or None
        Gradient-norm clip of critic and policy (None: none).
    n_ff, n_rnn : int
        Policy widths (256, 256).
    critic : {"rnn", "feedforward"}
        Critic kind (SPEC: two RNN layers; the reference code: feed-forward).
    critic_hidden : int
        Critic width (256).
    critic_input : {"observation", "state"}
        What the critics read beside the action: the policy's observation (the reference
        code), or the present state, the observation without the env's sensory delay (the
        same thing when there is no delay). The critic only trains the policy, which sees the
        delayed observation either way.
    delay_ramp_start : int or None
        A curriculum for a delayed env: the training envs run without delay before this round,
        then one control step more every ``delay_ramp_rounds`` rounds up to their configured
        delay (the evaluation env always has it). None: the full delay from the first round.
    delay_ramp_rounds : int
        Rounds per added step of delay.
    log_std_min, log_std_max : float
        Clamp of the policy's log-std (-20, 2).
    l2_weight, rate_weight, dynamics_weight : float
        Neural constraints alpha = 0.001, beta = 0.01, zeta = 0.1 (0: off).
    nusim_weight : float
        ηµSim weight (1e4); used only when recordings are given.
    seed : int
        Seed of the initial weights and of every random draw of the run.
    checkpoint_every, log_every : int
        Rounds between checkpoints and between progress lines.
    eval_every : int
        Rounds between deterministic evaluations on every condition (``eval_mse``; 0: never).
    keep : {"last", "best"}
        The policy a run returns: that of the last round, or the evaluated one with the lowest
        ``eval_mse`` (needs ``eval_every``; the evaluation env holds only training conditions,
        so this selection never sees a test condition).
    """

    n_rounds: int = 1000
    n_envs: int = 4
    updates_per_round: int = 4
    batch_episodes: int = 8
    buffer_episodes: int = 1000
    start_episodes: int | None = None
    gamma: float = 0.99
    tau: float = 0.005
    lr: float = 3e-4
    init_temperature: float = 1.0
    target_entropy: float | None = None
    grad_clip: float | None = None
    n_ff: int = 256
    n_rnn: int = 256
    critic: str = "rnn"
    critic_hidden: int = 256
    critic_input: str = "observation"
    delay_ramp_start: int | None = None
    delay_ramp_rounds: int = 1
    log_std_min: float = -20.0
    log_std_max: float = 2.0
    l2_weight: float = 0.001
    rate_weight: float = 0.01
    dynamics_weight: float = 0.1
    nusim_weight: float = 1e4
    seed: int = 0
    checkpoint_every: int = 10
    log_every: int = 10
    eval_every: int = 0
    keep: str = "last"

    def __post_init__(self):
        for name in ("n_rounds", "eval_every", "seed"):
            check_integer(getattr(self, name), f"sac.{name}", 0)
        for name in ("n_envs", "updates_per_round", "batch_episodes", "buffer_episodes", "n_ff",
                     "n_rnn", "critic_hidden", "checkpoint_every", "log_every",
                     "delay_ramp_rounds"):
            check_integer(getattr(self, name), f"sac.{name}", 1)
        # None (the defaults) switches the curriculum off and starts updating after one batch
        if self.delay_ramp_start is not None:
            check_integer(self.delay_ramp_start, "sac.delay_ramp_start", 0)
        start = self.start_episodes
        if start is not None:
            check_integer(start, "sac.start_episodes (at least batch_episodes)",
                          self.batch_episodes)
        if self.buffer_episodes < (start or self.batch_episodes):
            raise ValueError(f"sac.buffer_episodes ({self.buffer_episodes}) must hold at least "
                             f"start_episodes/batch_episodes")
        check_real(self.gamma, "sac.gamma", 0, 1)
        check_real(self.tau, "sac.tau", 0, 1, exclusive_minimum=True)
        for name in ("lr", "init_temperature"):
            check_positive_real(getattr(self, name), f"sac.{name}")
        for name in ("l2_weight", "rate_weight", "dynamics_weight", "nusim_weight"):
            check_positive_real(getattr(self, name), f"sac.{name}", allow_zero=True)
        if self.grad_clip is not None:
            check_positive_real(self.grad_clip, "sac.grad_clip")
        if self.target_entropy is not None:
            check_real(self.target_entropy, "sac.target_entropy")
        check_choice(self.keep, KEEP, "sac.keep")
        if self.keep == "best" and not self.eval_every:
            raise ValueError("sac.keep: best needs evaluations (sac.eval_every >= 1)")
        check_choice(self.critic_input, CRITIC_INPUTS, "sac.critic_input")
        check_choice(self.critic, CRITIC_KINDS, "sac.critic")
        if not (check_real(self.log_std_min, "sac.log_std_min")
                < check_real(self.log_std_max, "sac.log_std_max")):
            raise ValueError(f"sac.log_std_min < log_std_max needed, got {self.log_std_min}, "
                             f"{self.log_std_max}")

    @classmethod
    def from_mapping(cls, block: Mapping | None, source="config", prefix="musim.sac"):
        """Build from a config block; an unknown key is an :class:`InputError` naming it."""
        return cls(**dataclass_kwargs(block, cls, source, prefix))

    @property
    def first_update_episodes(self) -> int:
        return self.batch_episodes if self.start_episodes is None else self.start_episodes

    def delay_steps_at(self, round_index: int, full: int) -> int:
        """Control steps of delay of the training envs in round ``round_index`` (0-based) when
        their configured delay is ``full`` steps (``delay_ramp_start``)."""
        start = self.delay_ramp_start
        if start is None:
            return full
        if round_index < start:
            return 0
        return min(full, (round_index - start) // self.delay_ramp_rounds + 1)


# --- replay ----------------------------------------------------------------------------------


@dataclass
class EpisodeBatch:
    """Sampled episodes padded to the longest (``T`` steps).

    Attributes
    ----------
    obs : Tensor (B, T + 1, n_obs)
    actions : Tensor (B, T, n_actions)
    rewards, mask, not_done : Tensor (B, T)
        ``mask`` is 1 on an episode's steps, 0 on padding; ``not_done`` is 0 at the last step of
        a terminated episode (no bootstrap) and on padding.
    conditions, lengths : Tensor (B,) int64
    critic_obs : Tensor (B, T + 1, n_obs)
        What the critics read: the episodes' states when the buffer keeps them, else ``obs``.
    """

    obs: torch.Tensor
    actions: torch.Tensor
    rewards: torch.Tensor
    mask: torch.Tensor
    not_done: torch.Tensor
    conditions: torch.Tensor
    lengths: torch.Tensor
    critic_obs: torch.Tensor


class EpisodeReplay:
    """Ring buffer of whole episodes; sampling draws distinct episodes uniformly.

    Parameters
    ----------
    capacity : int
        Episodes kept; adding one more replaces the oldest.
    keep_states : bool
        Also keep each episode's undelayed states (``Episode.states``), which batches then give
        the critics.
    """

    def __init__(self, capacity: int, keep_states: bool = False):
        self.capacity = check_integer(capacity, "capacity", 1)
        self.keep_states = bool(keep_states)
        self.episodes: list[Episode] = []
        self.position = 0  # slot the next episode is written to once the buffer is full

    def __len__(self) -> int:
        return len(self.episodes)

    def add(self, episode: Episode) -> None:
        if episode.length < 1 or episode.obs.shape[0] != episode.length + 1:
            raise ValueError(f"an episode needs L >= 1 steps and L + 1 observations, got "
                             f"{episode.length} steps and {episode.obs.shape[0]} observations")
        states = None
        if self.keep_states:
            if episode.states is None or episode.states.shape != episode.obs.shape:
                raise ValueError("this buffer keeps states: an episode needs one beside each "
                                 "observation")
            states = episode.states
        stored = Episode(episode.obs, episode.actions, episode.rewards, bool(episode.terminated),
                         int(episode.condition), episode.distance, states=states)
        if len(self.episodes) < self.capacity:
            self.episodes.append(stored)
        else:
            self.episodes[self.position] = stored
            self.position = (self.position + 1) % self.capacity

    def sample(self, n: int, rng: np.random.Generator) -> EpisodeBatch:
        """``n`` distinct episodes drawn uniformly with ``rng``, padded to the longest."""
        if n > len(self.episodes):
            raise ValueError(f"cannot sample {n} episodes from a buffer of {len(self.episodes)}")
        chosen = [self.episodes[i] for i in rng.choice(len(self.episodes), n, replace=False)]
        return self.batch(chosen)

    def batch(self, episodes: Sequence[Episode]) -> EpisodeBatch:
        """Pad ``episodes`` into one :class:`EpisodeBatch` (in the given order)."""
        b, t = len(episodes), max(e.length for e in episodes)
        n_obs, n_act = episodes[0].obs.shape[1], episodes[0].actions.shape[1]
        obs = np.zeros((b, t + 1, n_obs), np.float32)
        states = np.zeros_like(obs) if self.keep_states else None
        actions = np.zeros((b, t, n_act), np.float32)
        rewards, mask, not_done = (np.zeros((b, t), np.float32) for _ in range(3))
        for k, e in enumerate(episodes):
            n = e.length
            obs[k, : n + 1], actions[k, :n], rewards[k, :n] = e.obs, e.actions, e.rewards
            if states is not None:
                states[k, : n + 1] = e.states
            mask[k, :n] = 1.0
            not_done[k, :n] = 1.0
            if e.terminated:
                not_done[k, n - 1] = 0.0
        f = torch.from_numpy
        obs = f(obs)
        return EpisodeBatch(obs, f(actions), f(rewards), f(mask), f(not_done),
                            torch.tensor([e.condition for e in episodes]),
                            torch.tensor([e.length for e in episodes]),
                            obs if states is None else f(states))

    def state_dict(self) -> dict:
        """Tensors only (loadable with ``weights_only=True``), episodes in slot order."""
        eps = self.episodes
        cat = (lambda xs: torch.from_numpy(np.concatenate(xs))) if eps else \
            (lambda xs: torch.zeros(0))
        states = {"states": cat([e.states for e in eps])} if self.keep_states else {}
        return {"capacity": self.capacity, "position": self.position, **states,
                "obs": cat([e.obs for e in eps]), "actions": cat([e.actions for e in eps]),
                "rewards": cat([e.rewards for e in eps]),
                "distance": cat([e.distance for e in eps]),
                "lengths": torch.tensor([e.length for e in eps], dtype=torch.int64),
                "terminated": torch.tensor([e.terminated for e in eps], dtype=torch.bool),
                "conditions": torch.tensor([e.condition for e in eps], dtype=torch.int64)}

    def load_state_dict(self, state: dict) -> None:
        if int(state["capacity"]) != self.capacity:
            raise ValueError(f"the saved buffer holds {int(state['capacity'])} episodes, this "
                             f"one {self.capacity}")
        if ("states" in state) != self.keep_states:
            raise ValueError(f"the saved buffer {'keeps' if 'states' in state else 'lacks'} "
                             f"states, this one {'keeps' if self.keep_states else 'lacks'} them")
        lengths = state["lengths"].tolist()
        steps = np.cumsum([0] + lengths)
        obs_at = steps + np.arange(len(lengths) + 1)  # each episode has one observation more
        self.episodes = [
            Episode(state["obs"][obs_at[k]: obs_at[k + 1]].numpy(),
                    state["actions"][steps[k]: steps[k + 1]].numpy(),
                    state["rewards"][steps[k]: steps[k + 1]].numpy(),
                    bool(state["terminated"][k]), int(state["conditions"][k]),
                    state["distance"][steps[k]: steps[k + 1]].numpy(),
                    states=state["states"][obs_at[k]: obs_at[k + 1]].numpy()
                    if self.keep_states else None)
            for k in range(len(lengths))]
        self.position = int(state["position"])


# --- losses ----------------------------------------------------------------------------------


@torch.no_grad()
def soft_update(target: torch.nn.Module, source: torch.nn.Module, tau: float) -> None:
    """Polyak averaging ``theta' <- tau theta + (1 - tau) theta'`` of every parameter."""
    for t, s in zip(target.parameters(), source.parameters()):
        t.lerp_(s, tau)


def temperature_loss(log_alpha: torch.Tensor, log_prob: torch.Tensor, target_entropy: float,
                     mask: torch.Tensor | None = None) -> torch.Tensor:
    """``-log_alpha * mean(log pi + target_entropy)`` (SAC's dual step on the temperature).

    Its gradient raises alpha when the policy's entropy ``-mean(log pi)`` is below the target
    and lowers it when above.
    """
    gap = (log_prob.detach() + target_entropy)
    gap = gap.mean() if mask is None else (gap * mask).sum() / mask.sum()
    return -(log_alpha * gap).sum()


def constraint_terms(policy: MuSimPolicy, out: PolicyOutput, mask: torch.Tensor,
                     weights: Mapping[str, float] | None = None) -> dict[str, torch.Tensor]:
    """The unweighted neural constraints of §3.12 (formulas in the module docstring).

    Parameters
    ----------
    policy : MuSimPolicy
    out : PolicyOutput
        The policy's unroll; its first ``mask.shape[1]`` steps are scored.
    mask : Tensor (batch, time)
        1 on valid steps.
    weights : mapping, optional
        ``{"reg_weights": w, "reg_rates": w, "reg_dynamics": w}``; a term whose weight is 0 is
        not computed (returned as 0). None computes all three.

    Returns
    -------
    dict with ``reg_weights``, ``reg_rates``, ``reg_dynamics`` (scalar tensors).
    """
    on = {k: weights is None or weights[k] > 0 for k in ("reg_weights", "reg_rates",
                                                           "reg_dynamics")}
    zero = torch.zeros(())
    k = mask.shape[1]
    m = mask[..., None]
    n = mask.sum()
    terms = {"reg_weights": zero, "reg_rates": zero, "reg_dynamics": zero}
    if on["reg_weights"]:
        terms["reg_weights"] = sum(w.square().sum() for w in (
            policy.fc.weight, policy.rnn.weight_ih_l0, policy.mean.weight, policy.log_std.weight))
    x = out.rates[:, :k]
    if on["reg_rates"]:
        terms["reg_rates"] = ((out.ff[:, :k].square() * m).sum() + (x.square() * m).sum()) / n
    if on["reg_dynamics"]:
        # ||diag(g) W_H||_F^2 = sum_i g_i^2 ||W_H[i, :]||^2 with g = 1 - x^2
        row_norms = policy.rnn.weight_hh_l0.square().sum(1)
        terms["reg_dynamics"] = (((1.0 - x.square()).square() * row_norms) * m).sum() / n
    return terms


@dataclass(frozen=True)
class Recordings:
    """Recorded unit activity that a subset of RNN units must follow (ηµSim, P2 §3.13).

    Parameters
    ----------
    rates : array (condition, time, unit) or list of (time, unit) arrays
        One row per control step of each condition's episode (``env.episode_steps(c)`` rows;
        NaN where a unit has no recording at a step, e.g. before the recorded window).
    units : sequence of int
        The RNN unit each recorded column constrains (distinct).
    source : str
        Where the rates came from, for error messages.
    """

    rates: object
    units: Sequence[int]
    source: str = "recordings"

    def tensors(self, env, n_rnn: int) -> tuple[torch.Tensor, torch.Tensor]:
        """Validated (rates, has-value mask), each (condition, max steps, n_units), float32."""
        units = [int(u) for u in self.units]
        if not units or len(set(units)) != len(units) or not all(0 <= u < n_rnn for u in units):
            raise InputError(self.source, "units", f"need distinct RNN unit indices in "
                             f"[0, {n_rnn}), got {list(self.units)}")
        rows = [np.asarray(r, dtype=float) for r in self.rates]
        if len(rows) != env.n_conditions:
            raise InputError(self.source, "rates", f"{len(rows)} conditions, the environment has "
                             f"{env.n_conditions}")
        width = max(env.episode_steps(c) for c in range(env.n_conditions))
        values = np.zeros((len(rows), width, len(units)), np.float32)
        has = np.zeros_like(values)
        for c, r in enumerate(rows):
            steps = env.episode_steps(c)
            if r.shape != (steps, len(units)):
                raise InputError(self.source, "rates", f"condition {c}: expected (time = "
                                 f"{steps} control steps, {len(units)} units), got {r.shape}")
            if np.isinf(r).any():
                raise InputError(self.source, "rates", f"condition {c}: infinite values")
            values[c, :steps] = np.nan_to_num(r)
            has[c, :steps] = np.isfinite(r)
        if not has.any():
            raise InputError(self.source, "rates", "no finite value")
        return torch.from_numpy(values), torch.from_numpy(has)


def nusim_loss(rates: torch.Tensor, recorded: torch.Tensor, has: torch.Tensor) -> torch.Tensor:
    """Mean squared difference between constrained units and their recordings where recorded.

    ``rates``, ``recorded`` and ``has`` are (batch, time, n_units); 0 when nothing is recorded.
    """
    n = has.sum()
    if n == 0:
        return torch.zeros(())
    return ((rates - recorded).square() * has).sum() / n


def _masked_mean(x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    return (x * mask).sum() / mask.sum()


# --- the agent -------------------------------------------------------------------------------


class SACAgent:
    """Policy, twin critic, target critic, temperature and their optimisers.

    Parameters
    ----------
    n_obs, n_actions : int
    action_low, action_high : float or sequence
        Excitation bounds (the env's action space).
    settings : SACSettings
    recordings : tuple of Tensor, optional
        ``Recordings.tensors(...)`` and the unit indices, for the ηµSim term.
    """

    def __init__(self, n_obs: int, n_actions: int, action_low, action_high,
                 settings: SACSettings, recordings: tuple | None = None):
        s = settings
        self.settings = s
        self.policy = MuSimPolicy(n_obs, n_actions, s.n_ff, s.n_rnn, action_low, action_high,
                                  s.log_std_min, s.log_std_max, seed=s.seed)
        self.critic = TwinCritic(n_obs, n_actions, s.critic_hidden, s.critic, seed=s.seed + 1)
        self.critic_target = copy.deepcopy(self.critic)
        self.critic_target.requires_grad_(False)
        self.log_alpha = torch.tensor([math.log(s.init_temperature)], requires_grad=True)
        self.target_entropy = float(-n_actions if s.target_entropy is None else s.target_entropy)
        self.policy_optim = torch.optim.Adam(self.policy.parameters(), lr=s.lr)
        self.critic_optim = torch.optim.Adam(self.critic.parameters(), lr=s.lr)
        self.alpha_optim = torch.optim.Adam([self.log_alpha], lr=s.lr)
        self.recordings = recordings
        self._weights = {"reg_weights": s.l2_weight, "reg_rates": s.rate_weight,
                         "reg_dynamics": s.dynamics_weight}

    @property
    def alpha(self) -> float:
        return float(self.log_alpha.detach().exp())

    def _apply(self, optim, params: list, grads) -> None:
        optim.zero_grad(set_to_none=True)
        for p, g in zip(params, grads):
            p.grad = g
        if self.settings.grad_clip is not None:
            torch.nn.utils.clip_grad_norm_(params, self.settings.grad_clip)
        optim.step()

    def update(self, batch: EpisodeBatch, generator: torch.Generator) -> dict[str, float]:
        """One SAC update on a batch of whole episodes; returns its losses and terms.

        Critic and policy losses are both taken with the critic as it is before this update's
        step (one unroll of its context serves both); the policy's gradient reaches only the
        policy.
        """
        s = self.settings
        t = batch.rewards.shape[1]
        mask = batch.mask
        alpha = self.log_alpha.detach().exp()
        out = self.policy(batch.obs)
        action, log_prob = self.policy.sample(out, generator)  # steps 0 .. T

        with torch.no_grad():
            q1, q2 = self.critic_target.q(
                self.critic_target.context(batch.critic_obs, batch.actions), action)
            soft_value = torch.minimum(q1, q2) - alpha * log_prob
            target = batch.rewards + s.gamma * batch.not_done * soft_value[:, 1:]
        context = self.critic.context(batch.critic_obs, batch.actions)
        q1, q2 = self.critic.q(context, batch.actions)
        critic_loss = _masked_mean((q1 - target).square(), mask) + \
            _masked_mean((q2 - target).square(), mask)

        q1, q2 = self.critic.q(tuple(c.detach() for c in context), action[:, :t])
        actor = _masked_mean(alpha * log_prob[:, :t] - torch.minimum(q1, q2), mask)
        terms = constraint_terms(self.policy, out, mask, self._weights)
        policy_loss = actor + sum(self._weights[k] * v for k, v in terms.items())
        terms["loss_nusim"] = torch.zeros(())
        if self.recordings is not None and s.nusim_weight > 0:
            values, has, units = self.recordings
            rows = batch.conditions
            present = has[rows, :t] * mask[..., None]
            terms["loss_nusim"] = nusim_loss(out.rates[:, :t, units], values[rows, :t], present)
            policy_loss = policy_loss + s.nusim_weight * terms["loss_nusim"]
        alpha_loss = temperature_loss(self.log_alpha, log_prob[:, :t], self.target_entropy, mask)

        # every gradient before any step: each loss reaches only its own parameters
        steps = [(self.critic_optim, list(self.critic.parameters()), critic_loss),
                 (self.policy_optim, list(self.policy.parameters()), policy_loss),
                 (self.alpha_optim, [self.log_alpha], alpha_loss)]
        grads = [torch.autograd.grad(loss, params) for _, params, loss in steps]
        for (optim, params, _), g in zip(steps, grads):
            self._apply(optim, params, g)
        soft_update(self.critic_target, self.critic, s.tau)
        return {"loss_critic": float(critic_loss.detach()),
                "loss_policy": float(policy_loss.detach()),
                "loss_temperature": float(alpha_loss.detach()),
                "entropy": float(-_masked_mean(log_prob[:, :t].detach(), mask)),
                **{k: float(v.detach()) for k, v in terms.items()}}

    def state_dict(self) -> dict:
        return {"policy": self.policy.state_dict(), "critic": self.critic.state_dict(),
                "critic_target": self.critic_target.state_dict(),
                "log_alpha": self.log_alpha.detach().clone(),
                "policy_optim": self.policy_optim.state_dict(),
                "critic_optim": self.critic_optim.state_dict(),
                "alpha_optim": self.alpha_optim.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        self.policy.load_state_dict(state["policy"])
        self.critic.load_state_dict(state["critic"])
        self.critic_target.load_state_dict(state["critic_target"])
        with torch.no_grad():
            self.log_alpha.copy_(state["log_alpha"])
        self.policy_optim.load_state_dict(state["policy_optim"])
        self.critic_optim.load_state_dict(state["critic_optim"])
        self.alpha_optim.load_state_dict(state["alpha_optim"])


# --- checkpoints -----------------------------------------------------------------------------


def _dims(agent: SACAgent) -> dict:
    p = agent.policy
    return {"n_obs": p.n_obs, "n_actions": p.n_actions,
            "action_low": p.action_low.tolist(),
            "action_high": (p.action_low + 2 * p.half_range).tolist()}


def save_checkpoint(path, agent: SACAgent, buffer: EpisodeReplay, rounds: int, curves: dict,
                    meta: dict | None = None, best: dict | None = None) -> None:
    """Write a resumable checkpoint atomically (temporary file + rename).

    ``best`` is the run's best evaluated policy so far (``keep: best``): ``round``,
    ``eval_mse`` and ``policy`` (a state dict).
    """
    checkpoints.save_checkpoint(path, {
        "settings": asdict(agent.settings), "dims": _dims(agent), "agent": agent.state_dict(),
        "buffer": buffer.state_dict(), "round": int(rounds), "curves": _plain_curves(curves),
        "meta": dict(meta or {}), "best": best}, CHECKPOINT_FORMAT)


def save_model(path, agent: SACAgent, rounds: int, curves: dict, meta: dict | None = None) -> None:
    """Write the trained controller: its policy, settings, sizes, curves and ``meta``.

    Without critics, optimisers or replay (a run continues only from :func:`save_checkpoint`'s
    files), so a model file is small enough to commit.
    """
    checkpoints.save_checkpoint(path, {
        "settings": asdict(agent.settings), "dims": _dims(agent),
        "agent": {"policy": agent.policy.state_dict()}, "round": int(rounds),
        "curves": _plain_curves(curves), "meta": dict(meta or {})}, MODEL_FORMAT)


def _plain_curves(curves: dict) -> dict:
    return {k: [float(x) for x in v] for k, v in curves.items()}


def load_checkpoint(path, formats: Sequence[str] = (CHECKPOINT_FORMAT,)) -> dict:
    """Read a µSim SAC checkpoint (``weights_only=True``) of one of ``formats``.

    Raises
    ------
    ValueError
        If the file is unreadable or not of those formats.
    """
    return checkpoints.load_checkpoint(path, formats, "µSim SAC file")


def policy_from_checkpoint(path) -> MuSimPolicy:
    """The trained policy of a checkpoint, ready for :func:`~.musim_rollout.simulate`."""
    state = load_checkpoint(path, (MODEL_FORMAT, CHECKPOINT_FORMAT))
    s, d = SACSettings(**state["settings"]), state["dims"]
    policy = MuSimPolicy(d["n_obs"], d["n_actions"], s.n_ff, s.n_rnn, d["action_low"],
                         d["action_high"], s.log_std_min, s.log_std_max)
    policy.load_state_dict(state["agent"]["policy"])
    return policy


def saved_settings(state: dict) -> dict:
    """A file's SAC settings, each setting it predates at its default (which it ran with)."""
    return asdict(SACSettings(**state["settings"]))


def _check_resumable(path, state: dict, agent: SACAgent) -> None:
    saved, now = saved_settings(state), asdict(agent.settings)
    differ = sorted(k for k in now if k not in RESUMABLE and saved.get(k) != now[k])
    if differ:
        changes = ", ".join(f"{k}: {saved.get(k)!r} -> {now[k]!r}" for k in differ)
        raise ValueError(f"{path}: written with other settings ({changes}); only "
                         f"{', '.join(RESUMABLE)} may change on resume")
    if state["dims"] != _dims(agent):
        raise ValueError(f"{path}: written for observation/action sizes {state['dims']}, the "
                         f"environment has {_dims(agent)}")


# --- training --------------------------------------------------------------------------------


def _streams(seed: int, *key: int) -> tuple[np.random.Generator, torch.Generator]:
    """The numpy and torch generators of one round or update, a function of (seed, key)."""
    rng_np, rng_torch = np.random.SeedSequence([int(seed), *map(int, key)]).spawn(2)
    gen = torch.Generator().manual_seed(int(rng_torch.generate_state(1, np.uint64)[0] >> 1))
    return np.random.default_rng(rng_np), gen


def _check_envs(envs: Sequence) -> None:
    first = envs[0]
    for k, env in enumerate(envs[1:], 1):
        if (env.observation_space.shape != first.observation_space.shape
                or env.action_space != first.action_space
                or env.n_conditions != first.n_conditions):
            raise ValueError(f"make_env() gave env {k} with other spaces or conditions than env 0")


def curves_dataset(curves: dict, attrs: dict | None = None) -> xr.Dataset:
    """Training curves (one value per round) as a Dataset over ``round``."""
    n = len(curves["wall_s"])
    ds = xr.Dataset({k: ("round", np.asarray(v, dtype=float)) for k, v in curves.items()},
                    coords={"round": np.arange(n)})
    ds["wall_s"].attrs["units"] = "s"
    for k in ("kinematic_mse", "eval_mse"):
        ds[k].attrs["units"] = "cm^2"
    ds.attrs.update(attrs or {})
    return ds


def train(make_env: Callable[[], object], settings: SACSettings, *,
          recordings: Recordings | None = None, eval_env=None,
          checkpoint: str | os.PathLike | None = None,
          on_round: Callable[[int, dict], None] | None = None,
          meta: dict | None = None) -> tuple[SACAgent, xr.Dataset]:
    """Train the µSim controller with SAC (resuming from ``checkpoint`` if it exists).

    Parameters
    ----------
    make_env : callable
        ``make_env()`` returns a new :class:`~motorloop.envs.musim.MuSimEnv`; it is called
        ``settings.n_envs`` times and every copy must have the same spaces and conditions.
    settings : SACSettings
    recordings : Recordings, optional
        Turns on the ηµSim term (weight ``settings.nusim_weight``).
    eval_env : MuSimEnv, optional
        Where ``eval_mse`` is measured (default: the first training env). Give one without
        ``terminate_distance`` when training terminates episodes: the MSE of an episode covers
        only the steps it ran.
    checkpoint : path, optional
        Written every ``checkpoint_every`` rounds and at the end; if it exists when the run
        starts, training resumes from it (same settings apart from ``n_rounds``,
        ``checkpoint_every``, ``log_every``, ``eval_every``).
    on_round : callable, optional
        ``on_round(round, record)`` after each round (progress bars, tests).
    meta : dict, optional
        Stored in every checkpoint as given.

    Returns
    -------
    agent : SACAgent
        With the policy that ``settings.keep`` selects (critics and optimisers as of the last
        round).
    curves : xarray.Dataset
        Over ``round``: :data:`CURVES` (``env_steps``, ``updates`` cumulative; means over the
        round's episodes and updates; NaN where a round had no update or no evaluation);
        attribute ``kept_round``: the round whose policy ``agent`` holds.
        ``kinematic_mse`` is that of the round's exploring episodes, each over the steps it ran;
        ``eval_mse`` that of the deterministic controller on every condition of ``eval_env``.
    """
    s = settings
    envs = [make_env() for _ in range(s.n_envs)]
    _check_envs(envs)
    env = envs[0]
    eval_env = env if eval_env is None else eval_env
    space = env.action_space
    agent = SACAgent(env.observation_space.shape[0], space.shape[0], space.low, space.high, s)
    if recordings is not None:
        values, has = recordings.tensors(env, s.n_rnn)
        agent.recordings = (values, has, torch.tensor([int(u) for u in recordings.units]))
    buffer = EpisodeReplay(s.buffer_episodes, keep_states=s.critic_input == "state")
    curves = {k: [] for k in CURVES}
    start, best = 0, None
    if checkpoint is not None and Path(checkpoint).is_file():
        state = load_checkpoint(checkpoint)
        _check_resumable(checkpoint, state, agent)
        agent.load_state_dict(state["agent"])
        buffer.load_state_dict(state["buffer"])
        start, best = int(state["round"]), state.get("best")
        curves = {k: list(state["curves"][k]) for k in CURVES}
        log.info("resumed from %s at round %d", checkpoint, start)
    steps = int(curves["env_steps"][-1]) if start else 0
    updates = int(curves["updates"][-1]) if start else 0
    elapsed = curves["wall_s"][-1] if start else 0.0
    for r in range(start, s.n_rounds):
        t0 = time.perf_counter()
        delay = s.delay_steps_at(r, env.max_delay_steps)
        if delay != env.delay_steps:
            log.info("round %d: training with a delay of %d control steps", r + 1, delay)
        for e in envs:
            e.set_delay_steps(delay)
        rng, gen = _streams(s.seed, 0, r)
        resets = [{"seed": int(x)} for x in rng.integers(0, 2**31 - 1, size=s.n_envs)]
        episodes = run_episodes(agent.policy, envs, resets, generator=gen)
        for e in episodes:
            buffer.add(e)
        steps += sum(e.length for e in episodes)
        stats = []
        if len(buffer) >= s.first_update_episodes:
            for j in range(s.updates_per_round):
                rng_u, gen_u = _streams(s.seed, 1, r, j)
                stats.append(agent.update(buffer.sample(s.batch_episodes, rng_u), gen_u))
            updates += len(stats)
        eval_mse = math.nan
        if s.eval_every and (r + 1) % s.eval_every == 0:
            eval_mse = float(kinematic_mse(simulate(agent.policy, eval_env, seed=s.seed)).mean())
            if s.keep == "best" and (best is None or eval_mse < best["eval_mse"]):
                best = {"round": r + 1, "eval_mse": eval_mse,
                        "policy": {k: v.detach().clone()
                                   for k, v in agent.policy.state_dict().items()}}
        elapsed += time.perf_counter() - t0
        record = {"env_steps": steps, "updates": updates,
                  "episode_return": float(np.mean([e.rewards.sum() for e in episodes])),
                  "kinematic_mse": float(np.mean([e.kinematic_mse() for e in episodes])),
                  "eval_mse": eval_mse, "alpha": agent.alpha, "wall_s": elapsed,
                  **{k: float(np.mean([u[k] for u in stats])) if stats else math.nan
                     for k in _UPDATE_KEYS}}
        for k in CURVES:
            curves[k].append(record[k])
        if (r + 1) % s.log_every == 0 or r + 1 == s.n_rounds:
            log.info("round %d/%d steps %d updates %d return %.3g mse %.3g cm2 eval %.3g cm2 "
                     "alpha %.3g critic %.3g policy %.3g %.1f s", r + 1, s.n_rounds, steps,
                     updates, record["episode_return"], record["kinematic_mse"], eval_mse,
                     record["alpha"], record["loss_critic"], record["loss_policy"], elapsed)
        if on_round is not None:
            on_round(r, record)
        if checkpoint is not None and ((r + 1) % s.checkpoint_every == 0 or r + 1 == s.n_rounds):
            save_checkpoint(checkpoint, agent, buffer, r + 1, curves, meta, best)
    attrs = {k: (str(v) if v is None else v) for k, v in asdict(s).items()}
    attrs["kept_round"] = len(curves["wall_s"])
    if s.keep == "best" and best is not None:
        agent.policy.load_state_dict(best["policy"])
        attrs["kept_round"] = int(best["round"])
        log.info("kept the policy of round %d (deterministic MSE %.3g cm2 on the training "
                 "conditions)", best["round"], best["eval_mse"])
    return agent, curves_dataset(curves, attrs)
