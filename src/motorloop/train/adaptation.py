"""P3 §3.4 robot adaptation: MPC with a learned dynamics model when the centre of mass moves.

Protocol (one call of `run_adaptation`):

1. Warm-up trials, centred centre of mass: the two prior policies take turns (no MPC) so that the
   model sees the outcome of both grasps. The model's standardisation is fixed from these data.
2. MPC trials, centred: random shooting through the model; after each trial the model is trained
   on uniform mini-batches of the replay buffer (MSE).
3. The centre of mass moves. From the same model, optimiser and buffer, three arms run the same
   post-switch trials (same block positions): ``none`` (model frozen), ``mse`` (plain regression,
   paper eq. 8) and ``dtdm`` (minimise KL(W_i || W_e), paper eq. 7). W_i is the Weibull fitted to
   the prediction-error distances of the final pre-switch model on the last pre-switch trials; W_e
   is fitted, differentiably, to the distances on each post-switch mini-batch.

Every trial's model error is measured before the model trains on that trial (held out): the mean
of || (s' - f(s, a)) / sigma_delta || over its transitions. Error levels are medians over trials
(the pre-switch level over the last `reference_trials`). "Trials to adapt" (`trials_to_adapt`) is
the first post-switch trial from which the windowed error (the median over `adapt_window` trials)
stays at or below a threshold taken from the pre-switch error: the largest windowed error of the
last `reference_trials` pre-switch trials, times 1 + `adapt_tolerance`.
"""

from __future__ import annotations

import copy
import logging
from collections.abc import Sequence

import numpy as np
import torch
import xarray as xr

from motorloop.analysis.weibull import fit_weibull, fit_weibull_torch, weibull_kl_torch
from motorloop.envs.lift import ACTION_DIM, OBS_DIM, LiftEnv
from motorloop.models.dynamics import DynamicsModel, ReplayBuffer, mse_loss, prediction_distances
from motorloop.train.mpc import lift_roll_cost, plan_action
from motorloop.validation import check_integer, check_positive_real

__all__ = ["ARMS", "adapt_threshold", "dtdm_objective", "run_adaptation", "run_trial",
           "trials_to_adapt", "windowed_error"]

ARMS = ("none", "mse", "dtdm")
log = logging.getLogger(__name__)


def dtdm_objective(distances: torch.Tensor, ideal_shape, ideal_scale) -> torch.Tensor:
    """DTDM objective KL(W_i || W_e), W_e the MLE Weibull of `distances` (paper eq. 7).

    Parameters
    ----------
    distances : torch.Tensor, shape (n,)
        Positive prediction-error distances after the change; gradients flow through the fit.
    ideal_shape, ideal_scale : float or torch.Tensor
        W_i, the Weibull of the distances before the change.

    Returns
    -------
    torch.Tensor
        Scalar, float64, 0 when the two Weibulls coincide.
    """
    shape_e, scale_e = fit_weibull_torch(distances)
    return weibull_kl_torch(ideal_shape, ideal_scale, shape_e, scale_e)


def windowed_error(errors, window: int) -> np.ndarray:
    """Median of ``errors`` over each run of ``window`` consecutive trials (length n - window + 1).

    The median over trials, because one trial in which the block slips far or drops carries an
    error 10-100 times the typical one.
    """
    e = np.asarray(errors, dtype=float)
    window = check_integer(window, "window", 1)
    if e.ndim != 1 or e.size < window:
        raise ValueError(f"errors: expected at least window={window} trials, got shape {e.shape}")
    return np.median(np.lib.stride_tricks.sliding_window_view(e, window), axis=-1)


def adapt_threshold(pre_errors, window: int, tolerance: float) -> float:
    """The error level a run must return to: max of the pre-switch windowed error x (1 + tolerance).

    Parameters
    ----------
    pre_errors : array-like, shape (n,)
        Model error per pre-switch trial (the reference trials), n >= `window`.
    window : int
        Trials per window (`windowed_error`).
    tolerance : float
        Relative margin above the largest pre-switch window, >= 0.

    Returns
    -------
    float
    """
    check_positive_real(tolerance, "tolerance", allow_zero=True)
    return float(windowed_error(pre_errors, window).max() * (1.0 + tolerance))


def trials_to_adapt(errors, threshold: float, window: int) -> float:
    """First post-switch trial k from which every windowed error stays <= `threshold`.

    Parameters
    ----------
    errors : array-like, shape (n,)
        Model error per post-switch trial.
    threshold : float
        From `adapt_threshold`.
    window : int
        Trials per window (`windowed_error`).

    Returns
    -------
    float
        k (0 = the first post-switch window is already back), NaN if the last window is above
        the threshold (the run never adapts) or there are fewer than `window` trials.
    """
    e = np.asarray(errors, dtype=float)
    if e.size < window:
        return float("nan")
    above = np.nonzero(~(windowed_error(e, window) <= threshold))[0]
    if above.size == 0:
        return 0.0
    k = int(above[-1]) + 1
    return float(k) if k <= e.size - window else float("nan")


def _generator(*key: int) -> torch.Generator:
    # One independent stream per (purpose, arm or trial) key, so arms stay paired.
    state = np.random.SeedSequence(list(key)).generate_state(1)[0]
    return torch.Generator().manual_seed(int(state))


def run_trial(env: LiftEnv, act, seed: int, episode_steps: int) -> dict:
    """One trial: reset with `seed`, then `episode_steps` steps of ``act(obs) -> (action, prior)``.

    Returns
    -------
    dict
        ``obs`` (T + 1, S), ``action`` (T, A), ``roll`` (T,) rad after each step, ``prior`` (T,)
        index of the prior that produced each action, ``lifted`` (bool).
    """
    obs = np.zeros((episode_steps + 1, OBS_DIM))
    actions = np.zeros((episode_steps, ACTION_DIM))
    roll = np.zeros(episode_steps)
    prior = np.zeros(episode_steps, dtype=int)
    obs[0] = env.reset(seed=seed)
    for t in range(episode_steps):
        a, k = act(obs[t])
        actions[t], prior[t] = np.clip(a, -1.0, 1.0), k
        obs[t + 1] = env.step(actions[t])
        roll[t] = env.roll
    return {"obs": obs, "action": actions, "roll": roll, "prior": prior, "lifted": env.lifted}


def _tensors(trial):
    o = torch.as_tensor(trial["obs"], dtype=torch.float32)
    return o[:-1], torch.as_tensor(trial["action"], dtype=torch.float32), o[1:]


@torch.no_grad()
def _trial_distances(model, trial) -> np.ndarray:
    return prediction_distances(model, *_tensors(trial)).double().numpy()


def _train(model, opt, buffer, n_updates, batch_size, gen, objective, since, ideal):
    """`n_updates` Adam steps; returns per-step (objective value, batch MSE)."""
    losses, mses = np.zeros(n_updates), np.zeros(n_updates)
    for i in range(n_updates):
        obs, act, nxt = buffer.sample(batch_size, gen, since=since)
        if objective == "mse":
            loss = mse_loss(model, obs, act, nxt)
        else:
            loss = dtdm_objective(prediction_distances(model, obs, act, nxt).double(), *ideal)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses[i] = float(loss.detach())
        with torch.no_grad():
            mses[i] = float(mse_loss(model, obs, act, nxt))
    return losses, mses


def run_adaptation(env: LiftEnv, priors: Sequence, *, com_pre: float = 0.0,
                   com_post: float = 0.08, n_warmup_trials: int = 20, n_pre_trials: int = 20,
                   n_post_trials: int = 40, episode_steps: int = 30, updates_per_trial: int = 50,
                   batch_size: int = 256, lr: float = 1e-3, hidden: int = 256, n_layers: int = 3,
                   buffer_capacity: int = 1_000_000, n_candidates: int = 500, horizon: int = 15,
                   lift_weight: float = 0.5,
                   arms: Sequence[str] = ARMS, replay: str = "since_switch",
                   reset_optimizer: bool = True,
                   reference_trials: int = 5, adapt_window: int = 5,
                   adapt_tolerance: float = 0.1, seed: int = 0) -> xr.Dataset:
    """Train with the centred centre of mass, move it, and compare model updates (Fig 8).

    Parameters
    ----------
    env : LiftEnv
        The environment (its centre of mass is set here).
    priors : sequence of two policies
        Prior for the centred and for the off-centre centre of mass (``sample(obs, generator)``).
    com_pre, com_post : float
        Centre-of-mass offset (m along the long axis) before and after the switch.
    n_warmup_trials, n_pre_trials, n_post_trials : int
        Trials driven by the priors, MPC trials before the switch, and MPC trials per arm after it.
    episode_steps : int
        Steps per trial.
    updates_per_trial : int
        Adam steps after each trial (none for the ``none`` arm after the switch).
    batch_size, lr, hidden, n_layers, buffer_capacity : int or float
        Dynamics model and its training (paper: 256, 1e-3, 256, 3, 10^6).
    n_candidates, horizon : int
        Random-shooting MPC (paper: 500 rollouts of 15 steps).
    lift_weight : float
        Weight (rad per m) of the height shortfall in the MPC cost, see
        `motorloop.train.mpc.lift_roll_cost` (0: the paper's pure |roll| cost).
    arms : sequence of str
        Subset of ``("none", "mse", "dtdm")``.
    replay : {"since_switch", "all"}
        Which transitions the post-switch updates sample uniformly: those after the switch
        (W_e is the error distribution of the changed environment) or the whole buffer.
    reset_optimizer : bool
        Start each updating arm with a fresh Adam (True) instead of the pre-switch moment
        estimates. Those belong to the MSE objective; the DTDM gradients have another scale,
        and with the old estimates the first DTDM steps were far too large (measured: held-out
        error x100 after one post-switch trial).
    reference_trials : int
        Last pre-switch trials that define W_i (distances of the final pre-switch model on their
        transitions), the pre-switch error level and the adaptation threshold (their held-out
        errors); at least `adapt_window`.
    adapt_window, adapt_tolerance : int, float
        Criterion of `trials_to_adapt`: the threshold is `adapt_threshold` of the reference
        trials' held-out errors.
    seed : int
        Seeds the model, the mini-batches, the MPC noise and the block positions (trial i uses
        block seed ``seed + i`` in every arm, so arms are compared on the same trials).

    Returns
    -------
    xarray.Dataset
        Per (arm, trial): ``model_error``, ``mean_abs_roll_deg``, ``max_abs_roll_deg``,
        ``lifted``, ``off_centre_fraction``; per (arm, trial, step): ``abs_roll_deg``; per
        (arm, iteration): ``loss`` (the arm's objective) and ``batch_mse``; summaries
        ``error_pre`` (median held-out error of the last `reference_trials` before the switch),
        ``adapt_threshold`` (`adapt_threshold` of those trials), and per arm ``error_post_last`` (median over the last `adapt_window` trials),
        ``trials_to_adapt``, ``mean_abs_roll_post_deg`` (all post-switch trials and steps),
        ``lift_rate_post``; ``mean_abs_roll_pre_deg`` (last `adapt_window` pre-switch trials);
        coords ``phase`` and ``com_offset`` per trial; attrs with the seeds, sizes and W_i.
    """
    n_warmup_trials = check_integer(n_warmup_trials, "n_warmup_trials", 1)
    n_pre_trials = check_integer(n_pre_trials, "n_pre_trials", 1)
    n_post_trials = check_integer(n_post_trials, "n_post_trials", 1)
    episode_steps = check_integer(episode_steps, "episode_steps", 1)
    updates_per_trial = check_integer(updates_per_trial, "updates_per_trial", 1)
    reference_trials = check_integer(reference_trials, "reference_trials", 1)
    adapt_window = check_integer(adapt_window, "adapt_window", 1)
    arms = tuple(arms)
    if not arms or any(a not in ARMS for a in arms) or len(set(arms)) != len(arms):
        raise ValueError(f"arms: expected distinct names from {ARMS}, got {arms}")
    if replay not in ("since_switch", "all"):
        raise ValueError(f"replay: expected 'since_switch' or 'all', got {replay!r}")
    if len(priors) != 2:
        raise ValueError(f"priors: expected two policies (centred, off-centre), got {len(priors)}")
    if reference_trials > n_pre_trials:
        raise ValueError(f"reference_trials: {reference_trials} exceeds n_pre_trials "
                         f"{n_pre_trials}")
    if adapt_window > min(reference_trials, n_post_trials):
        raise ValueError(f"adapt_window: {adapt_window} exceeds reference_trials "
                         f"{reference_trials} or n_post_trials {n_post_trials}")
    check_positive_real(adapt_tolerance, "adapt_tolerance", allow_zero=True)
    env.set_com(com_post)  # validates the post-switch offset before any work
    env.set_com(com_pre)

    torch.manual_seed(seed)
    model = DynamicsModel(OBS_DIM, ACTION_DIM, hidden=hidden, n_layers=n_layers)
    opt = torch.optim.Adam(model.parameters(), lr=lr)
    buffer = ReplayBuffer(OBS_DIM, ACTION_DIM, capacity=int(buffer_capacity))
    n_pre_total = n_warmup_trials + n_pre_trials
    n_trials = n_pre_total + n_post_trials

    cost = lift_roll_cost(env.target_z, lift_weight)

    def mpc_act(m, gen):
        def act(obs):
            p = plan_action(m, priors, obs, n_candidates, horizon, gen, cost=cost)
            return p.action, p.prior
        return act

    def prior_act(k, gen):
        def act(obs):
            a = priors[k].sample(torch.as_tensor(obs, dtype=torch.float32)[None], gen)[0]
            return a.double().numpy(), k
        return act

    def learn(record, m, o, buf, trial, objective, since=0, ideal=None):
        # Held-out error first (the model has not seen this trial), then store and train.
        record["errors"].append(_trial_distances(m, trial))
        buf.add(trial["obs"][:-1], trial["action"], trial["obs"][1:])
        if objective is None:  # the frozen arm
            loss = mse = np.full(updates_per_trial, np.nan)
        else:
            loss, mse = _train(m, o, buf, updates_per_trial, batch_size, record["gen"],
                               objective, since, ideal)
        record["loss"].append(loss)
        record["mse"].append(mse)
        record["trials"].append(trial)

    lists = ("trials", "errors", "loss", "mse")
    shared = {"gen": _generator(seed, 1), **{key: [] for key in lists}}

    # 1. warm-up: both priors, centred centre of mass; standardisation from all of it.
    warm = [run_trial(env, prior_act(i % 2, _generator(seed, 2, i)), seed + i, episode_steps)
            for i in range(n_warmup_trials)]
    model.set_normalisation(np.concatenate([t["obs"][:-1] for t in warm]),
                            np.concatenate([t["obs"][1:] for t in warm]))
    for trial in warm:
        learn(shared, model, opt, buffer, trial, "mse")
    log.info("warm-up: %d trials, model error %.3f -> %.3f", n_warmup_trials,
             shared["errors"][0].mean(), shared["errors"][-1].mean())

    # 2. MPC with the centred centre of mass, model trained online.
    for i in range(n_warmup_trials, n_pre_total):
        trial = run_trial(env, mpc_act(model, _generator(seed, 3, i)), seed + i, episode_steps)
        learn(shared, model, opt, buffer, trial, "mse")
        log.info("pre-switch trial %d: error %.3f, mean |roll| %.2f deg", i,
                 shared["errors"][-1].mean(), np.degrees(np.abs(trial["roll"]).mean()))

    # W_i: distances of the final pre-switch model on the transitions of the last pre-switch
    # trials, which it was trained on, as W_e is fitted to distances on the mini-batches it is
    # being trained on. The pre-switch error level (for trials_to_adapt) is the held-out one.
    last = shared["trials"][n_pre_total - reference_trials:]
    reference = np.concatenate([_trial_distances(model, t) for t in last])
    ideal = fit_weibull(reference, "pre-switch prediction-error distances")
    held_out = shared["errors"][n_pre_total - reference_trials:]
    error_pre = float(np.median([e.mean() for e in held_out]))  # see windowed_error
    threshold = adapt_threshold([e.mean() for e in held_out], adapt_window, adapt_tolerance)
    since = buffer.n_added if replay == "since_switch" else 0

    # 3. the switch, then one branch per arm from the same state.
    env.set_com(com_post)
    per_arm = {}
    for a_idx, arm in enumerate(arms):
        m = copy.deepcopy(model)
        o = torch.optim.Adam(m.parameters(), lr=lr)
        if not reset_optimizer:
            o.load_state_dict(opt.state_dict())
        buf = copy.deepcopy(buffer)
        record = {"gen": _generator(seed, 4, a_idx), **{key: [] for key in lists}}
        for i in range(n_pre_total, n_trials):
            trial = run_trial(env, mpc_act(m, _generator(seed, 5, i)), seed + i, episode_steps)
            learn(record, m, o, buf, trial, None if arm == "none" else arm, since,
                  (ideal.shape, ideal.scale))
            log.info("%s trial %d: error %.3f, mean |roll| %.2f deg", arm, i,
                     record["errors"][-1].mean(), np.degrees(np.abs(trial["roll"]).mean()))
        per_arm[arm] = {key: shared[key] + record[key] for key in lists}
    env.set_com(com_pre)
    return _to_dataset(per_arm, arms, n_warmup_trials, n_pre_total, n_trials, episode_steps,
                       com_pre, com_post, ideal, error_pre, threshold, adapt_window,
                       adapt_tolerance, env.n_substeps * float(env.model.opt.timestep),
                       {"seed": seed, "n_warmup_trials": n_warmup_trials,
                        "n_pre_trials": n_pre_trials, "n_post_trials": n_post_trials,
                        "episode_steps": episode_steps, "updates_per_trial": updates_per_trial,
                        "batch_size": batch_size, "lr": lr, "hidden": hidden,
                        "n_layers": n_layers, "n_candidates": n_candidates, "horizon": horizon,
                        "lift_weight": lift_weight, "replay": replay,
                        "reset_optimizer": int(reset_optimizer),
                        "reference_trials": reference_trials})


def _to_dataset(per_arm, arms, n_warmup, n_pre_total, n_trials, steps, com_pre, com_post, ideal,
                error_pre, threshold, window, tolerance, control_dt, attrs) -> xr.Dataset:
    def stack(fn):
        return np.array([[fn(t) for t in per_arm[a]["trials"]] for a in arms])

    abs_roll = np.degrees(np.abs(stack(lambda t: t["roll"])))
    errors = np.array([[e.mean() for e in per_arm[a]["errors"]] for a in arms])
    loss = np.array([np.concatenate(per_arm[a]["loss"]) for a in arms])
    mse = np.array([np.concatenate(per_arm[a]["mse"]) for a in arms])
    phase = np.array(["warmup"] * n_warmup + ["pre"] * (n_pre_total - n_warmup)
                     + ["post"] * (n_trials - n_pre_total))
    com = np.where(np.arange(n_trials) < n_pre_total, com_pre, com_post)
    post = slice(n_pre_total, n_trials)
    ds = xr.Dataset(
        {
            "model_error": (("arm", "trial"), errors),
            "abs_roll_deg": (("arm", "trial", "step"), abs_roll),
            "mean_abs_roll_deg": (("arm", "trial"), abs_roll.mean(-1)),
            "max_abs_roll_deg": (("arm", "trial"), abs_roll.max(-1)),
            "lifted": (("arm", "trial"), stack(lambda t: t["lifted"])),
            "off_centre_fraction": (("arm", "trial"), stack(lambda t: np.mean(t["prior"] == 1))),
            "loss": (("arm", "iteration"), loss),
            "batch_mse": (("arm", "iteration"), mse),
            "error_pre": error_pre,
            "adapt_threshold": threshold,
            "error_post_last": ("arm", np.median(errors[:, -window:], axis=-1)),
            "trials_to_adapt": ("arm", [trials_to_adapt(errors[k, post], threshold, window)
                                        for k in range(len(arms))]),
            "mean_abs_roll_post_deg": ("arm", abs_roll[:, post].mean((1, 2))),
            "mean_abs_roll_pre_deg": abs_roll[0, n_pre_total - window:n_pre_total].mean(),
            "lift_rate_post": ("arm", stack(lambda t: t["lifted"])[:, post].mean(-1)),
        },
        coords={"arm": list(arms), "trial": np.arange(n_trials), "step": np.arange(steps),
                "iteration": np.arange(loss.shape[1]), "phase": ("trial", phase),
                "com_offset": ("trial", com)},
        attrs={**attrs, "switch_trial": n_pre_total, "control_dt_s": control_dt,
               "com_pre": com_pre, "com_post": com_post, "ideal_shape": ideal.shape,
               "ideal_scale": ideal.scale, "adapt_window": window, "adapt_tolerance": tolerance,
               "error_units": "norm of standardised state error", "roll_units": "deg"},
    )
    ds["model_error"].attrs["description"] = "held-out mean prediction distance per trial"
    return ds
