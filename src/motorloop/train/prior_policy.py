"""Stochastic prior policies for the lift (P3 §2.6, §3.4): one per centre-of-mass case.

The paper trains the two priors with DDPG + HER (`train.ddpg_her`, the paper profile). SPEC's
decision lets the default and tiny profiles fit them by behaviour cloning instead: a scripted
reach-grasp-lift controller that grasps at a chosen point of the block (its centre, or above the
shifted centre of mass) is run with Gaussian action noise, and a Gaussian policy (MLP mean,
state-independent log-std) is fitted to the executed actions by maximum likelihood. The noise
makes the demonstrations visit the states a noisy policy reaches, and the fitted std makes the
prior stochastic, as the MPC needs.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
import xarray as xr
from torch import nn

from motorloop.envs.lift import ACTION_DIM, OBS_DIM, OBS_NAMES, LiftEnv
from motorloop.validation import check_integer, check_positive_real, check_real

__all__ = [
    "GaussianPolicy",
    "collect_demonstrations",
    "evaluate_policy",
    "fit_prior_policy",
    "holding",
    "scripted_action",
    "summarise_priors",
    "train_prior_policies",
]

_I = {name: i for i, name in enumerate(OBS_NAMES)}
_GAIN = 15.0          # proportional gain: 1 action unit = 5 cm, so a 10 cm error saturates
_HOVER = 0.05         # m above the grasp point while moving over it
_NEAR = 0.01          # m: close the fingers when the grasp point is this close
_ALIGNED = 0.01       # m: start descending when aligned this well in x, y


def holding(obs, half_size) -> bool:
    """Whether the fingers are closed on the block, which lies between them.

    Parameters
    ----------
    obs : array-like, shape (OBS_DIM,)
        Observation of `LiftEnv`.
    half_size : sequence of float
        Block half-extents (x, y, z) in m.
    """
    o = np.asarray(obs, dtype=float)
    rel = o[_I["rel_x"]:_I["rel_z"] + 1]
    width = o[_I["finger_r"]] + o[_I["finger_l"]]
    # The first squeeze overshoots to ~4 cm on a 5 cm block before it settles at ~4.7 cm.
    on_block = 2 * half_size[1] - 0.02 < width < 2 * half_size[1] + 0.006
    # |rel_z| grows as a held block rolls (8 cm from the grasp, 20 deg: 2.7 cm): still held.
    return bool(on_block and abs(rel[0]) < half_size[0] - 0.01 and abs(rel[1]) < 0.02
                and abs(rel[2]) < 0.05)


def scripted_action(obs, grasp_offset: float, half_size, lift_target_z: float) -> np.ndarray:
    """Memoryless grasp-and-lift controller: the demonstrator of behaviour cloning.

    Phases follow from the observation alone (so an MLP can clone them): move over the grasp
    point with the fingers open, descend, close when the grasp point is reached, then lift to
    `lift_target_z` and hold. A block held between the fingers is lifted wherever it was grasped
    (as a subject lifts once the digits are placed): under MPC the two priors may take turns
    before the grasp, and a prior that let go of a block grasped at the other prior's point would
    drop it. Fingers closed on nothing re-open.

    Parameters
    ----------
    obs : array-like, shape (OBS_DIM,)
        Observation of `LiftEnv`.
    grasp_offset : float
        Grasp point along the block's long axis, m from its centre.
    half_size : sequence of float
        Block half-extents (x, y, z) in m (`BlockSpec.half_size`).
    lift_target_z : float
        World height (m) to lift the block centre to.

    Returns
    -------
    numpy.ndarray, shape (4,)
        Action in [-1, 1].
    """
    o = np.asarray(obs, dtype=float)
    half_width = float(half_size[1])
    grip = o[_I["grip_x"]:_I["grip_z"] + 1]
    block = o[_I["object_x"]:_I["object_z"] + 1]
    width = o[_I["finger_r"]] + o[_I["finger_l"]]
    d = block + np.array([grasp_offset, 0.0, 0.0]) - grip
    a = np.zeros(ACTION_DIM)
    if holding(o, half_size):  # lift to the target height and hold
        a[2] = _GAIN * (lift_target_z - block[2])
        a[3] = -1.0
    elif np.linalg.norm(d) < _NEAR and width >= 2 * half_width - 0.02:  # at the grasp point: close
        a[:3] = _GAIN * d
        a[3] = -1.0
    elif np.linalg.norm(d[:2]) < _ALIGNED and width > 2 * half_width + 0.02:  # aligned: descend
        a[:3] = _GAIN * d
        a[3] = 1.0
    else:  # move over the grasp point, fingers open
        a[:2] = _GAIN * d[:2]
        a[2] = _GAIN * (block[2] + _HOVER - grip[2]) if np.linalg.norm(d[:2]) > _ALIGNED else 0.0
        a[3] = 1.0
    return np.clip(a, -1.0, 1.0)


def collect_demonstrations(env: LiftEnv, grasp_offset: float, n_episodes: int,
                           episode_steps: int, noise_std: float, seed: int,
                           foreign_fraction: float = 0.3) -> xr.Dataset:
    """Run the scripted controller with Gaussian action noise; record what was executed.

    A `foreign_fraction` of the episodes grasp at a random point of the block instead; only
    their holding steps are marked for training, so the cloned prior learns to keep lifting a
    block that the other prior grasped, without learning to grasp anywhere but at its own point.

    Parameters
    ----------
    env : LiftEnv
        Environment, with the centre of mass already set for this prior.
    grasp_offset : float
        Where the controller grasps (m along the long axis).
    n_episodes, episode_steps : int
        Number and length of the demonstrations.
    noise_std : float
        Std of the Gaussian noise added to every action dimension before clipping.
    seed : int
        Seeds the block positions (``seed + episode``), the noise and the foreign grasps.
    foreign_fraction : float
        Share of episodes grasping at a uniformly drawn point within 3 cm of the block's ends.

    Returns
    -------
    xarray.Dataset
        ``obs`` (episode, step, obs_dim), ``action`` (episode, step, action_dim: executed,
        clipped), ``train`` (episode, step: used for cloning), ``grasp_offset`` and ``lifted``
        (episode).
    """
    n_episodes = check_integer(n_episodes, "n_episodes", 1)
    episode_steps = check_integer(episode_steps, "episode_steps", 1)
    check_positive_real(noise_std, "noise_std", allow_zero=True)
    check_real(foreign_fraction, "foreign_fraction", 0, 1)
    rng = np.random.default_rng(seed)
    half = env.block.half_size
    target_z = env.target_z
    obs = np.zeros((n_episodes, episode_steps, OBS_DIM))
    act = np.zeros((n_episodes, episode_steps, ACTION_DIM))
    train = np.ones((n_episodes, episode_steps), dtype=bool)
    offsets = np.full(n_episodes, float(grasp_offset))
    lifted = np.zeros(n_episodes, dtype=bool)
    for e in range(n_episodes):
        foreign = rng.uniform() < foreign_fraction
        if foreign:
            offsets[e] = rng.uniform(-(half[0] - 0.03), half[0] - 0.03)
        o = env.reset(seed=seed + e)
        for t in range(episode_steps):
            a = scripted_action(o, offsets[e], half, target_z)
            a = np.clip(a + noise_std * rng.standard_normal(ACTION_DIM), -1.0, 1.0)
            obs[e, t], act[e, t] = o, a
            train[e, t] = not foreign or holding(o, half)
            o = env.step(a)
        lifted[e] = env.lifted
    return xr.Dataset(
        {"obs": (("episode", "step", "obs_dim"), obs),
         "action": (("episode", "step", "action_dim"), act),
         "train": (("episode", "step"), train),
         "grasp_offset": ("episode", offsets),
         "lifted": ("episode", lifted)},
        coords={"obs_dim": list(OBS_NAMES)},
        attrs={"own_grasp_offset": float(grasp_offset), "com_offset": env.com_offset,
               "noise_std": float(noise_std), "foreign_fraction": float(foreign_fraction),
               "seed": int(seed)},
    )


class GaussianPolicy(nn.Module):
    """Stochastic policy a ~ N(mu(s), diag(sigma^2)), mu an MLP on standardised observations.

    Parameters
    ----------
    obs_mean, obs_std : array-like, shape (OBS_DIM,)
        Standardisation of the input (from the demonstrations; std floored to avoid 0).
    hidden : int or sequence of int
        Widths of the hidden (ReLU) layers; an int means two layers of that width.
    squash : bool
        Pass the mean through tanh (the DDPG actor's output layer, see `train.ddpg_her`).
    """

    def __init__(self, obs_mean, obs_std, hidden: int | Sequence[int] = 128,
                 squash: bool = False):
        super().__init__()
        widths = [hidden, hidden] if isinstance(hidden, (int, np.integer)) else list(hidden)
        if not widths or not all(isinstance(w, (int, np.integer)) and w >= 1 for w in widths):
            raise ValueError(f"hidden: expected positive layer widths, got {hidden!r}")
        self.register_buffer("obs_mean", torch.as_tensor(obs_mean, dtype=torch.float32))
        self.register_buffer("obs_std", torch.as_tensor(obs_std, dtype=torch.float32))
        self.register_buffer("squash", torch.tensor(bool(squash)))
        layers, width_in = [], OBS_DIM
        for width in widths:
            layers += [nn.Linear(width_in, int(width)), nn.ReLU()]
            width_in = int(width)
        layers.append(nn.Linear(width_in, ACTION_DIM))
        if squash:
            layers.append(nn.Tanh())
        self.net = nn.Sequential(*layers)
        self.log_std = nn.Parameter(torch.full((ACTION_DIM,), -1.0))

    @classmethod
    def from_state_dict(cls, state: dict) -> GaussianPolicy:
        """Rebuild a policy from its ``policy.state_dict()`` (as a checkpoint of
        :mod:`motorloop.io.checkpoints` holds it); the layer widths are read from the weights.
        State dicts saved before ``squash`` existed load as unsquashed policies."""
        if "net.0.weight" not in state or "obs_mean" not in state:
            raise ValueError("state: not a GaussianPolicy state dict (net.0.weight, obs_mean "
                             "missing)")
        layers = sorted(int(key.split(".")[1]) for key in state
                        if key.startswith("net.") and key.endswith(".weight"))
        state = {"squash": torch.tensor(False), **state}
        policy = cls(torch.zeros(OBS_DIM), torch.ones(OBS_DIM),
                     hidden=[int(state[f"net.{i}.weight"].shape[0]) for i in layers[:-1]],
                     squash=bool(state["squash"]))
        policy.load_state_dict(state)
        return policy.eval()

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """Mean action for observations of shape (..., OBS_DIM)."""
        return self.net((obs - self.obs_mean) / self.obs_std)

    @torch.no_grad()
    def sample(self, obs: torch.Tensor, generator: torch.Generator | None = None) -> torch.Tensor:
        """Draw actions for a batch of observations (not clipped: the env and the MPC clip)."""
        mean = self(obs)
        noise = torch.randn(mean.shape, generator=generator, dtype=mean.dtype)
        return mean + torch.exp(self.log_std) * noise


def fit_prior_policy(demos: xr.Dataset, n_steps: int, batch_size: int = 256, lr: float = 1e-3,
                     hidden: int = 128, seed: int = 0) -> GaussianPolicy:
    """Behaviour cloning: maximum-likelihood Gaussian policy on demonstration (obs, action) pairs.

    Parameters
    ----------
    demos : xarray.Dataset
        Output of `collect_demonstrations` (pairs with ``train`` False are left out).
    n_steps : int
        Adam steps.
    batch_size : int
        Mini-batch size (uniform over all pairs).
    lr : float
        Adam learning rate.
    hidden : int
        Hidden width of the policy.
    seed : int
        Seeds the initialisation and the mini-batches.

    Returns
    -------
    GaussianPolicy
        In eval mode; ``attrs``-like metadata in ``policy.info`` (final negative log-likelihood).
    """
    n_steps = check_integer(n_steps, "n_steps", 1)
    batch_size = check_integer(batch_size, "batch_size", 1)
    keep = (demos["train"].values.reshape(-1) if "train" in demos
            else np.ones(demos["obs"].shape[0] * demos["obs"].shape[1], dtype=bool))
    obs = torch.as_tensor(demos["obs"].values.reshape(-1, OBS_DIM)[keep], dtype=torch.float32)
    act = torch.as_tensor(demos["action"].values.reshape(-1, ACTION_DIM)[keep],
                          dtype=torch.float32)
    if not (torch.isfinite(obs).all() and torch.isfinite(act).all()):
        raise ValueError("demos: obs or action contain NaN or infinite values")
    torch.manual_seed(seed)
    gen = torch.Generator().manual_seed(seed)
    policy = GaussianPolicy(obs.mean(0), obs.std(0).clamp_min(1e-3), hidden=hidden)
    opt = torch.optim.Adam(policy.parameters(), lr=lr)
    nll = torch.tensor(float("nan"))
    for _ in range(n_steps):
        idx = torch.randint(obs.shape[0], (batch_size,), generator=gen)
        mean = policy(obs[idx])
        var = torch.exp(2 * policy.log_std)
        nll = 0.5 * (((act[idx] - mean) ** 2) / var + 2 * policy.log_std).sum(-1).mean()
        opt.zero_grad()
        nll.backward()
        opt.step()
    policy.eval()
    policy.info = {"nll": float(nll.detach()), "n_pairs": int(obs.shape[0])}
    return policy


@torch.no_grad()
def evaluate_policy(env: LiftEnv, policy: GaussianPolicy, n_episodes: int, episode_steps: int,
                    seed: int) -> xr.Dataset:
    """Run the stochastic policy and report whether each episode lifted the block.

    Parameters
    ----------
    env : LiftEnv
        Environment with the centre of mass set.
    policy : GaussianPolicy
        The prior to evaluate (sampled, not its mean).
    n_episodes, episode_steps : int
        Episodes and their length.
    seed : int
        Block positions ``seed + episode`` and the action noise.

    Returns
    -------
    xarray.Dataset
        ``lifted`` and ``max_abs_roll`` (rad) per episode, ``roll`` (episode, step);
        ``attrs["success_rate"]``.
    """
    n_episodes = check_integer(n_episodes, "n_episodes", 1)
    episode_steps = check_integer(episode_steps, "episode_steps", 1)
    gen = torch.Generator().manual_seed(seed)
    lifted = np.zeros(n_episodes, dtype=bool)
    roll = np.zeros((n_episodes, episode_steps))
    for e in range(n_episodes):
        o = env.reset(seed=seed + e)
        for t in range(episode_steps):
            a = policy.sample(torch.as_tensor(o, dtype=torch.float32)[None], gen)[0]
            o = env.step(a.double().numpy())
            roll[e, t] = env.roll
        lifted[e] = env.lifted
    return xr.Dataset(
        {"lifted": ("episode", lifted),
         "max_abs_roll": ("episode", np.abs(roll).max(axis=1)),
         "roll": (("episode", "step"), roll)},
        attrs={"success_rate": float(lifted.mean()), "com_offset": env.com_offset,
               "roll_units": "rad"},
    )


def train_prior_policies(env: LiftEnv, com_offsets=(0.0, 0.08), n_demo_episodes: int = 60,
                         episode_steps: int = 30, noise_std: float = 0.1,
                         foreign_fraction: float = 0.3, bc_steps: int = 3000,
                         n_eval_episodes: int = 40, batch_size: int = 256, lr: float = 1e-3,
                         hidden: int = 128, seed: int = 0):
    """Behaviour-clone one prior per centre-of-mass case and measure how often each lifts.

    Prior k is cloned from the scripted controller grasping above ``com_offsets[k]`` with the
    centre of mass there, and evaluated (stochastically) on the same case.

    Parameters
    ----------
    env : LiftEnv
        Environment; its centre of mass is restored afterwards.
    com_offsets : sequence of float
        Centre of mass (= grasp point) of each prior, m along the long axis.
    n_demo_episodes, episode_steps, noise_std, foreign_fraction : int, int, float, float
        Demonstrations per prior, see `collect_demonstrations`.
    bc_steps, batch_size, lr, hidden : int, int, float, int
        Behaviour cloning, see `fit_prior_policy`.
    n_eval_episodes : int
        Episodes of the success-rate check (block seeds disjoint from the demonstrations').
    seed : int
        Base seed; prior k uses ``seed + 10_000 k`` for demonstrations, fit and evaluation.

    Returns
    -------
    tuple
        ``(priors, report)``: the list of `GaussianPolicy` and an `xarray.Dataset` with
        ``success_rate``, ``demo_success_rate``, ``median_max_abs_roll_deg`` and ``action_std``
        per prior.
    """
    restore = env.com_offset
    priors, evaluations, demo_rates = [], [], []
    for k, com in enumerate(com_offsets):
        base = seed + 10_000 * k
        env.set_com(com)
        demos = collect_demonstrations(env, com, n_demo_episodes, episode_steps, noise_std, base,
                                       foreign_fraction)
        policy = fit_prior_policy(demos, bc_steps, batch_size=batch_size, lr=lr, hidden=hidden,
                                  seed=base)
        evaluations.append(evaluate_policy(env, policy, n_eval_episodes, episode_steps,
                                           base + 5_000))
        priors.append(policy)
        own = demos["grasp_offset"].values == com
        demo_rates.append(float(demos["lifted"].values[own].mean()))
    env.set_com(restore)
    report = summarise_priors(
        priors, evaluations, com_offsets,
        "behaviour cloning of a scripted grasp-and-lift controller",
        extra={"demo_success_rate": demo_rates},
        attrs={"n_demo_episodes": int(n_demo_episodes)})
    return priors, report


def summarise_priors(priors, evaluations, com_offsets, method: str, extra=None,
                     attrs=None) -> xr.Dataset:
    """The report of `train_prior_policies` (any training method): one row per prior.

    Parameters
    ----------
    priors : sequence of GaussianPolicy
        The priors, in the order of `com_offsets`.
    evaluations : sequence of xarray.Dataset
        `evaluate_policy` of each prior on its own centre of mass.
    com_offsets : sequence of float
        Centre of mass of each prior (m).
    method : str
        How the priors were trained (``attrs["method"]``).
    extra : dict, optional
        Further per-prior variables of the method, name -> one value per prior.
    attrs : dict, optional
        Further attributes of the method.

    Returns
    -------
    xarray.Dataset
        ``success_rate``, ``median_max_abs_roll_deg`` and ``action_std`` (prior, action_dim)
        plus `extra`; coordinates ``prior`` (centred / off_centre for two priors) and
        ``com_offset``.
    """
    n = len(priors)
    if len(evaluations) != n or len(com_offsets) != n:
        raise ValueError(f"priors, evaluations, com_offsets: expected one each per prior, got "
                         f"{n}, {len(evaluations)}, {len(com_offsets)}")
    data = {
        "success_rate": ("prior", [ev.attrs["success_rate"] for ev in evaluations]),
        "median_max_abs_roll_deg": (
            "prior", [float(np.degrees(np.median(ev["max_abs_roll"].values))) for ev in evaluations]),
        "action_std": (("prior", "action_dim"),
                       np.array([torch.exp(p.log_std).detach().numpy() for p in priors])),
    }
    data.update({name: ("prior", list(values)) for name, values in (extra or {}).items()})
    return xr.Dataset(
        data,
        coords={"prior": ["centred", "off_centre"][:n] if n <= 2 else list(range(n)),
                "com_offset": ("prior", [float(c) for c in com_offsets])},
        attrs={"n_eval_episodes": int(evaluations[0].sizes["episode"]), "method": method,
               **(attrs or {})},
    )
