"""DDPG + HER prior policies for the lift (P3 §2.6: the paper's method), usable as Gaussian priors.

The paper trains each prior (centred / off-centre centre of mass) with DDPG and Hindsight
Experience Replay at the defaults of its reference. Here stable-baselines3's ``DDPG`` and
``HerReplayBuffer`` train on `LiftGoalEnv`, a goal-conditioned view of `LiftEnv`:

- achieved goal: the block's position and roll, ``(object_x, object_y, object_z, roll)``;
- desired goal: the block lifted straight up to ``LiftEnv.target_z`` without roll,
  ``(x0, y0, target_z, 0)``, with ``(x0, y0)`` where the block lies at the start;
- sparse reward 0 when the block is within ``distance_threshold_m`` of the goal (Fetch: 5 cm) and
  its roll within ``roll_tolerance_deg`` (the subjects' error cue: 5 deg), else -1; HER relabels
  the goal with achieved goals of the same episode.

Putting the roll into the goal is what makes each prior "lift the block with minimal roll" for
its centre of mass: a lift away from the centre of mass rolls the block and does not reach it.

The MPC samples candidate actions from the priors as stochastic policies of the 26-entry state
alone (`train.mpc.plan_action`), so the trained actor is turned into a `GaussianPolicy`
(`actor_to_prior`): its deterministic output is the mean and the exploration noise's sd the std.
The actor sees standardised goals and observation; since both goals are affine in the state
(the desired goal with the block's current (x, y), which is (x0, y0) until the block moves), that
input map folds exactly into the first linear layer, and the prior saves and loads like a
behaviour-cloned one (`GaussianPolicy.from_state_dict`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, fields
from typing import ClassVar

import gymnasium
import numpy as np
import torch
from stable_baselines3 import DDPG, HerReplayBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.noise import NormalActionNoise
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from motorloop.envs.lift import ACTION_DIM, OBS_DIM, OBS_NAMES, ROLL_INDEX, LiftEnv
from motorloop.train.prior_policy import GaussianPolicy, evaluate_policy, summarise_priors
from motorloop.validation import check_choice, check_integer, check_positive_real, check_real

__all__ = [
    "GOAL_NAMES",
    "DDPGHERSettings",
    "LiftGoalEnv",
    "actor_to_prior",
    "desired_goal",
    "make_ddpg",
    "observation_stats",
    "train_ddpg_her_prior",
    "train_prior_policies_ddpg_her",
]

log = logging.getLogger("motorloop")

GOAL_NAMES = ("object_x", "object_y", "object_z", "roll")
GOAL_DIM = len(GOAL_NAMES)
_GOAL = [OBS_NAMES.index(name) for name in GOAL_NAMES]
_OBJECT_X, _OBJECT_Y, _OBJECT_Z = _GOAL[:3]
# Floor of the standardisation sd, as the normaliser of OpenAI baselines' HER (norm_eps = 0.01):
# the block's height, roll and velocities barely vary under the random actions the statistics
# come from.
_STD_FLOOR = 0.01
_GOAL_STRATEGIES = ("future", "final", "episode")


@dataclass(frozen=True)
class DDPGHERSettings:
    """DDPG + HER settings (config ``dtdm.robot.priors.ddpg_her``); defaults are the paper profile's.

    Attributes
    ----------
    total_timesteps : int
        Environment steps per prior (SPEC: of the order of 1e6 for pick-and-place).
    learning_starts : int
        Uniformly random steps before the first update (at least one episode).
    learning_rate : float
        Adam step size of actor and critic (baselines HER: 1e-3 both).
    buffer_size : int
        Replay capacity in transitions (baselines HER: 1e6).
    batch_size : int
        Transitions per update (baselines HER: 256).
    gamma : float
        Discount (SB3 zoo Fetch DDPG/TD3/SAC + HER: 0.95).
    tau : float
        Soft target update rate (baselines HER polyak 0.95, so 0.05).
    train_freq_episodes, gradient_steps : int
        ``gradient_steps`` updates after every ``train_freq_episodes`` episodes (baselines HER:
        40 batches per cycle of 2 rollouts).
    n_sampled_goal : int
        Relabelled goals per real transition (baselines replay_k: 4).
    goal_selection_strategy : str
        ``future`` (baselines), ``final`` or ``episode``.
    action_noise_std : float
        Sd of the Gaussian exploration noise (baselines noise_eps: 0.2); also the prior's std.
    net_arch : tuple of int
        Hidden widths of actor and critic (baselines HER: 3 x 256).
    distance_threshold_m : float
        Goal reached within this distance (FetchPickAndPlace: 0.05 m).
    roll_tolerance_deg : float
        ... and with |roll| within this (P3 error cue: 5 deg).
    norm_episodes : int
        Random-action episodes whose states give the input standardisation.
    """

    total_timesteps: int = 1_000_000
    learning_starts: int = 1000
    learning_rate: float = 1e-3
    buffer_size: int = 1_000_000
    batch_size: int = 256
    gamma: float = 0.95
    tau: float = 0.05
    train_freq_episodes: int = 2
    gradient_steps: int = 40
    n_sampled_goal: int = 4
    goal_selection_strategy: str = "future"
    action_noise_std: float = 0.2
    net_arch: tuple = (256, 256, 256)
    distance_threshold_m: float = 0.05
    roll_tolerance_deg: float = 5.0
    norm_episodes: int = 10

    def __post_init__(self):
        for name in ("total_timesteps", "learning_starts", "buffer_size", "batch_size",
                     "train_freq_episodes", "gradient_steps", "n_sampled_goal", "norm_episodes"):
            check_integer(getattr(self, name), f"ddpg_her.{name}", 1)
        for name in ("learning_rate", "distance_threshold_m", "roll_tolerance_deg",
                     "action_noise_std"):
            check_positive_real(getattr(self, name), f"ddpg_her.{name}")
        check_real(self.gamma, "ddpg_her.gamma", 0, 1)
        check_real(self.tau, "ddpg_her.tau", 0, 1, exclusive_minimum=True)
        check_choice(self.goal_selection_strategy, _GOAL_STRATEGIES,
                     "ddpg_her.goal_selection_strategy")
        arch = self.net_arch
        if isinstance(arch, (str, bytes)) or not hasattr(arch, "__len__") or len(arch) < 1:
            raise ValueError(f"ddpg_her.net_arch: expected a list of layer widths, got {arch!r}")
        object.__setattr__(self, "net_arch",
                           tuple(check_integer(width, "ddpg_her.net_arch", 1) for width in arch))

    @classmethod
    def from_config(cls, mapping: dict) -> DDPGHERSettings:
        """Settings from the config mapping; unknown keys are an error (as in the schema)."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(mapping) - known)
        if unknown:
            raise ValueError(f"ddpg_her: unknown settings {unknown}; expected some of "
                             f"{sorted(known)}")
        return cls(**mapping)


def desired_goal(obs, target_z: float) -> np.ndarray:
    """The lift goal seen from a state: the block straight above where it is, unrolled.

    Parameters
    ----------
    obs : array-like, shape (..., OBS_DIM)
        `LiftEnv` observations.
    target_z : float
        World height (m) of the lifted block centre (`LiftEnv.target_z`).

    Returns
    -------
    numpy.ndarray, shape (..., GOAL_DIM)
        ``(object_x, object_y, target_z, 0)``.
    """
    o = np.asarray(obs, dtype=np.float64)
    goal = np.zeros(o.shape[:-1] + (GOAL_DIM,))
    goal[..., 0], goal[..., 1], goal[..., 2] = o[..., _OBJECT_X], o[..., _OBJECT_Y], target_z
    return goal


def _box(n: int) -> gymnasium.spaces.Box:
    return gymnasium.spaces.Box(-np.inf, np.inf, (n,), np.float32)


class LiftGoalEnv(gymnasium.Env):
    """`LiftEnv` as a goal-conditioned Gymnasium env (dict observation, ``compute_reward``).

    Parameters
    ----------
    env : LiftEnv
        The simulation, with the centre of mass set; episodes reset it with a block seed drawn
        from the env's seeded ``np_random``.
    episode_steps : int
        Steps before an episode is truncated (no terminal states: the task is to hold the lift).
    distance_threshold : float
        Position tolerance (m) of the goal.
    roll_tolerance : float
        Roll tolerance (rad) of the goal.
    """

    metadata: ClassVar[dict] = {"render_modes": []}

    def __init__(self, env: LiftEnv, episode_steps: int, distance_threshold: float,
                 roll_tolerance: float):
        super().__init__()
        self.env = env
        self.episode_steps = check_integer(episode_steps, "episode_steps", 1)
        self.distance_threshold = float(distance_threshold)
        self.roll_tolerance = float(roll_tolerance)
        self.observation_space = gymnasium.spaces.Dict(
            {"observation": _box(OBS_DIM), "achieved_goal": _box(GOAL_DIM),
             "desired_goal": _box(GOAL_DIM)})
        self.action_space = gymnasium.spaces.Box(-1.0, 1.0, (ACTION_DIM,), np.float32)
        self._goal = np.zeros(GOAL_DIM)
        self._t = 0

    def _observation(self, obs) -> dict:
        return {"observation": obs.astype(np.float32),
                "achieved_goal": obs[_GOAL].astype(np.float32),
                "desired_goal": self._goal.astype(np.float32)}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode; `seed` (first reset) seeds the sequence of block placements."""
        super().reset(seed=seed)
        obs = self.env.reset(seed=int(self.np_random.integers(2**31 - 1)))
        self._goal, self._t = desired_goal(obs, self.env.target_z), 0
        return self._observation(obs), {}

    def step(self, action):
        """One `LiftEnv` step; reward and ``info["is_success"]`` from `compute_reward`."""
        obs = self._observation(self.env.step(action))
        self._t += 1
        reward = float(self.compute_reward(obs["achieved_goal"], obs["desired_goal"], {}))
        return obs, reward, False, self._t >= self.episode_steps, {"is_success": reward == 0.0}

    def compute_reward(self, achieved_goal, desired_goal, info) -> np.ndarray:
        """Sparse reward, batched over leading axes: 0 if the goal is reached, else -1."""
        achieved, desired = np.asarray(achieved_goal), np.asarray(desired_goal)
        distance = np.linalg.norm(achieved[..., :3] - desired[..., :3], axis=-1)
        far = distance > self.distance_threshold
        rolled = np.abs(achieved[..., 3] - desired[..., 3]) > self.roll_tolerance
        return -(far | rolled).astype(np.float32)


def observation_stats(env: LiftEnv, n_episodes: int, episode_steps: int, seed: int):
    """Mean and sd (floored at 0.01) of the states under uniformly random actions.

    Parameters
    ----------
    env : LiftEnv
        Environment with the centre of mass set.
    n_episodes, episode_steps : int
        Random-action episodes (block seeds ``seed + episode``) and their length.
    seed : int
        Seeds the block placements and the actions.

    Returns
    -------
    tuple of numpy.ndarray, shape (OBS_DIM,)
        ``(mean, std)``.
    """
    n_episodes = check_integer(n_episodes, "n_episodes", 1)
    rng = np.random.default_rng(seed)
    states = []
    for e in range(n_episodes):
        states.append(env.reset(seed=seed + e))
        for _ in range(check_integer(episode_steps, "episode_steps", 1)):
            states.append(env.step(rng.uniform(-1.0, 1.0, ACTION_DIM)))
    states = np.array(states)
    return states.mean(axis=0), np.maximum(states.std(axis=0), _STD_FLOOR)


class _StandardisedGoalFeatures(BaseFeaturesExtractor):
    """Input of actor and critic: standardised achieved goal, desired goal, observation (in this
    order). Both goals live in the block coordinates and share their standardisation."""

    def __init__(self, observation_space, obs_mean, obs_std):
        super().__init__(observation_space, features_dim=OBS_DIM + 2 * GOAL_DIM)
        mean = torch.as_tensor(obs_mean, dtype=torch.float32)
        std = torch.as_tensor(obs_std, dtype=torch.float32)
        self.register_buffer("obs_mean", mean)
        self.register_buffer("obs_std", std)
        self.register_buffer("goal_mean", mean[_GOAL].clone())
        self.register_buffer("goal_std", std[_GOAL].clone())

    def forward(self, observations: dict) -> torch.Tensor:
        return torch.cat([(observations["achieved_goal"] - self.goal_mean) / self.goal_std,
                          (observations["desired_goal"] - self.goal_mean) / self.goal_std,
                          (observations["observation"] - self.obs_mean) / self.obs_std], dim=-1)


def _feature_map(obs_mean, obs_std, target_z: float):
    """The actor's input as ``P z + c`` of the standardised state z (see the module notes)."""
    mean = np.asarray(obs_mean, dtype=np.float64)
    std = np.asarray(obs_std, dtype=np.float64)
    proj = np.zeros((OBS_DIM + 2 * GOAL_DIM, OBS_DIM))
    const = np.zeros(OBS_DIM + 2 * GOAL_DIM)
    for i, j in enumerate(_GOAL):  # achieved goal: entries of the state
        proj[i, j] = 1.0
    proj[GOAL_DIM, _OBJECT_X] = proj[GOAL_DIM + 1, _OBJECT_Y] = 1.0  # desired (x, y): the block's
    const[GOAL_DIM + 2] = (target_z - mean[_OBJECT_Z]) / std[_OBJECT_Z]
    const[GOAL_DIM + 3] = (0.0 - mean[ROLL_INDEX]) / std[ROLL_INDEX]
    proj[2 * GOAL_DIM:] = np.eye(OBS_DIM)
    return torch.as_tensor(proj), torch.as_tensor(const)


@torch.no_grad()
def actor_to_prior(actor: nn.Module, obs_mean, obs_std, target_z: float,
                   action_std: float) -> GaussianPolicy:
    """The DDPG actor as a squashed `GaussianPolicy` of the state alone.

    Parameters
    ----------
    actor : torch.nn.Module
        SB3 DDPG actor (``model.actor``) whose ``mu`` is Linear/ReLU layers, then Linear, Tanh,
        fed by `_StandardisedGoalFeatures` with `obs_mean`, `obs_std`.
    obs_mean, obs_std : array-like, shape (OBS_DIM,)
        The standardisation the actor was trained with.
    target_z : float
        Height (m) of the desired goal (`LiftEnv.target_z`).
    action_std : float
        Std of the prior (the exploration noise's sd).

    Returns
    -------
    GaussianPolicy
        In eval mode; its mean equals the actor's action on the dict observation with goal
        `desired_goal` (up to float32 rounding).
    """
    linears = [m for m in actor.mu if isinstance(m, nn.Linear)]
    if not linears or not isinstance(actor.mu[-1], nn.Tanh):
        raise ValueError("actor: expected an SB3 DDPG actor (Linear layers ending in Tanh)")
    prior = GaussianPolicy(obs_mean, obs_std, hidden=[m.out_features for m in linears[:-1]],
                           squash=True)
    proj, const = _feature_map(obs_mean, obs_std, target_z)
    ours = [m for m in prior.net if isinstance(m, nn.Linear)]
    w = linears[0].weight.double()
    ours[0].weight.copy_(w @ proj)
    ours[0].bias.copy_(linears[0].bias.double() + w @ const)
    for mine, theirs in zip(ours[1:], linears[1:]):
        mine.weight.copy_(theirs.weight)
        mine.bias.copy_(theirs.bias)
    prior.log_std.fill_(float(np.log(action_std)))
    return prior.eval()


class _ProgressLog(BaseCallback):
    """Logs the training success rate (last 100 episodes) every `every` steps."""

    def __init__(self, every: int, label: str):
        super().__init__()
        self.every, self.label = every, label

    def _on_step(self) -> bool:
        if self.num_timesteps % self.every == 0:
            rate = np.mean(self.model.ep_success_buffer) if self.model.ep_success_buffer else 0.0
            log.info("%s: %d steps, training success rate %.2f", self.label,
                     self.num_timesteps, rate)
        return True


def make_ddpg(goal_env: LiftGoalEnv, settings: DDPGHERSettings, obs_mean, obs_std,
              seed: int) -> DDPG:
    """An untrained SB3 DDPG with a HER replay buffer on `goal_env` (CPU, seeded).

    Parameters
    ----------
    goal_env : LiftGoalEnv
        The training environment.
    settings : DDPGHERSettings
        DDPG and HER settings.
    obs_mean, obs_std : array-like, shape (OBS_DIM,)
        Input standardisation of actor and critic (`observation_stats`).
    seed : int
        SB3 seed: network initialisation, exploration noise, replay sampling, env resets.

    Returns
    -------
    stable_baselines3.DDPG
    """
    model = DDPG(
        "MultiInputPolicy", goal_env, learning_rate=settings.learning_rate,
        buffer_size=settings.buffer_size, learning_starts=settings.learning_starts,
        batch_size=settings.batch_size, tau=settings.tau, gamma=settings.gamma,
        train_freq=(settings.train_freq_episodes, "episode"),
        gradient_steps=settings.gradient_steps,
        action_noise=NormalActionNoise(np.zeros(ACTION_DIM),
                                       np.full(ACTION_DIM, settings.action_noise_std)),
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs={"n_sampled_goal": settings.n_sampled_goal,
                              "goal_selection_strategy": settings.goal_selection_strategy},
        policy_kwargs={"net_arch": list(settings.net_arch),
                       "features_extractor_class": _StandardisedGoalFeatures,
                       "features_extractor_kwargs": {"obs_mean": np.asarray(obs_mean).tolist(),
                                                     "obs_std": np.asarray(obs_std).tolist()}},
        seed=seed, device="cpu", verbose=0)
    # A logger with no outputs: SB3's default one makes an empty SB3-<time> folder in the
    # system's temporary directory at every learn(), one per trained prior.
    model.set_logger(Logger(folder=None, output_formats=[]))
    return model


def train_ddpg_her_prior(env: LiftEnv, settings: DDPGHERSettings, episode_steps: int,
                         seed: int, label: str = "ddpg_her") -> tuple[GaussianPolicy, dict]:
    """Train one prior with DDPG + HER on `env` as it is (centre of mass already set).

    Parameters
    ----------
    env : LiftEnv
        Environment with this prior's centre of mass.
    settings : DDPGHERSettings
        DDPG and HER settings.
    episode_steps : int
        Training episode length (the trial length).
    seed : int
        Seeds the standardisation episodes, SB3 (networks, noise, replay, block placements).
    label : str
        Name in the progress log.

    Returns
    -------
    tuple
        ``(prior, info)``: the `GaussianPolicy` and ``{"train_success_rate": goal success
        over the last 100 training episodes (with exploration noise)}``.
    """
    episode_steps = check_integer(episode_steps, "episode_steps", 1)
    if settings.learning_starts < episode_steps:
        raise ValueError(f"ddpg_her.learning_starts: HER samples from finished episodes, so it "
                         f"must be >= episode_steps ({episode_steps}), got "
                         f"{settings.learning_starts}")
    mean, std = observation_stats(env, settings.norm_episodes, episode_steps, seed)
    goal_env = LiftGoalEnv(env, episode_steps, settings.distance_threshold_m,
                           np.radians(settings.roll_tolerance_deg))
    model = make_ddpg(goal_env, settings, mean, std, seed)
    every = max(settings.total_timesteps // 10, 1)
    model.learn(settings.total_timesteps, callback=_ProgressLog(every, label))
    prior = actor_to_prior(model.actor, mean, std, env.target_z, settings.action_noise_std)
    successes = model.ep_success_buffer
    return prior, {"train_success_rate": float(np.mean(successes)) if successes else 0.0}


def train_prior_policies_ddpg_her(env: LiftEnv, settings: DDPGHERSettings,
                                  com_offsets=(0.0, 0.08), episode_steps: int = 30,
                                  n_eval_episodes: int = 40, seed: int = 0):
    """Train one DDPG + HER prior per centre-of-mass case and measure how often each lifts.

    Parameters
    ----------
    env : LiftEnv
        Environment; its centre of mass is restored afterwards.
    settings : DDPGHERSettings
        DDPG and HER settings (the same for every prior).
    com_offsets : sequence of float
        Centre of mass each prior is trained with, m along the long axis.
    episode_steps : int
        Length of training and evaluation episodes.
    n_eval_episodes : int
        Episodes of the (stochastic) success-rate check, as for behaviour cloning.
    seed : int
        Base seed; prior k uses ``seed + 10_000 k`` for training and ``+ 5_000`` for evaluation.

    Returns
    -------
    tuple
        ``(priors, report)`` as `prior_policy.train_prior_policies`, with ``train_success_rate``
        (goal success of the last training episodes) in place of ``demo_success_rate``.
    """
    restore = env.com_offset
    priors, evaluations, train_rates = [], [], []
    for k, com in enumerate(com_offsets):
        base = seed + 10_000 * k
        env.set_com(com)
        prior, info = train_ddpg_her_prior(env, settings, episode_steps, base,
                                           label=f"ddpg_her prior {k} (com {com} m)")
        evaluations.append(evaluate_policy(env, prior, n_eval_episodes, episode_steps,
                                           base + 5_000))
        priors.append(prior)
        train_rates.append(info["train_success_rate"])
    env.set_com(restore)
    report = summarise_priors(
        priors, evaluations, com_offsets, "DDPG + HER (stable-baselines3)",
        extra={"train_success_rate": train_rates},
        attrs={"total_timesteps": int(settings.total_timesteps)})
    return priors, report
