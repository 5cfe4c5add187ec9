"""Zeroth-order random-shooting MPC over the prior policies (P3 §2.6, §3.4).

At every step, R candidate trajectories of T steps are sampled: candidate i follows prior policy
``i mod K`` (so the priors share the candidates equally), drawing its actions from that prior at
the states the dynamics model predicts. The cost of a candidate is the sum over its T predicted
states of the per-state cost (the paper: |roll|; see `lift_roll_cost`); the first action of the
cheapest candidate is executed, and the plan is redone at the next step. All candidates advance
together: one batched model call and one call per prior per horizon step, no Python loop over
candidates.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np
import torch

from motorloop.envs.lift import OBS_NAMES, ROLL_INDEX
from motorloop.validation import check_finite, check_integer, check_positive_real

__all__ = ["Plan", "abs_roll_cost", "lift_roll_cost", "plan_action"]

_OBJECT_Z = OBS_NAMES.index("object_z")


class Plan(NamedTuple):
    """Result of one planning step."""

    action: np.ndarray            # first action of the cheapest candidate, shape (action_dim,)
    best: int                     # its index
    prior: int                    # the prior policy it was drawn from
    costs: torch.Tensor           # (R,) predicted cost of every candidate
    first_actions: torch.Tensor   # (R, action_dim)


def abs_roll_cost(states: torch.Tensor) -> torch.Tensor:
    """Per-state cost |roll| (the paper's c(s, a)), for states of shape (..., OBS_DIM)."""
    return states[..., ROLL_INDEX].abs()


def lift_roll_cost(target_z: float, lift_weight: float) -> Callable[[torch.Tensor], torch.Tensor]:
    """Per-state cost |roll| + lift_weight * max(0, target_z - block height).

    With ``lift_weight = 0`` this is the paper's cost. A pure roll cost is cheapest for a block
    that is never lifted, and a replanning controller then keeps postponing the lift (measured
    here: no lift in most MPC trials); the height term (rad per m) makes lifting part of the task,
    as the 5 cm lift is for the subjects.

    Parameters
    ----------
    target_z : float
        World height (m) the block centre should reach (`LiftEnv.target_z`).
    lift_weight : float
        Weight of the height shortfall, >= 0.
    """
    check_positive_real(lift_weight, "lift_weight", allow_zero=True)
    if not np.isfinite(target_z):
        raise ValueError(f"target_z: expected a finite height, got {target_z}")

    def cost(states: torch.Tensor) -> torch.Tensor:
        shortfall = (target_z - states[..., _OBJECT_Z]).clamp_min(0.0)
        return states[..., ROLL_INDEX].abs() + lift_weight * shortfall

    return cost


@torch.no_grad()
def plan_action(model: Callable, priors: Sequence, obs, n_candidates: int = 500,
                horizon: int = 15, generator: torch.Generator | None = None,
                cost: Callable[[torch.Tensor], torch.Tensor] = abs_roll_cost,
                action_low: float = -1.0, action_high: float = 1.0) -> Plan:
    """Choose the next action by random shooting through a dynamics model.

    Parameters
    ----------
    model : callable
        ``model(states (R, S), actions (R, A)) -> next states (R, S)``, batched.
    priors : sequence of policies
        Each has ``sample(states (n, S), generator) -> actions (n, A)``.
    obs : array-like, shape (S,)
        The current (real) state.
    n_candidates : int
        R, candidate action sequences (paper: 500); at least one per prior.
    horizon : int
        T, steps per candidate (paper: 15).
    generator : torch.Generator, optional
        Source of the priors' noise (pass one for reproducible plans).
    cost : callable
        Per-state cost on predicted states, summed over the horizon.
    action_low, action_high : float
        Actions are clipped to this box before entering the model, as the environment clips them.

    Returns
    -------
    Plan
    """
    n_candidates = check_integer(n_candidates, "n_candidates", 1)
    horizon = check_integer(horizon, "horizon", 1)
    if len(priors) < 1:
        raise ValueError("priors: need at least one prior policy")
    if n_candidates < len(priors):
        raise ValueError(f"n_candidates: {n_candidates} is fewer than the {len(priors)} priors")
    state = torch.as_tensor(np.asarray(obs, dtype=np.float32))
    if state.ndim != 1:
        raise ValueError(f"obs: expected a 1-D state, got shape {tuple(state.shape)}")
    check_finite(state.numpy(), "obs")
    owner = torch.arange(n_candidates) % len(priors)
    groups = [torch.nonzero(owner == k).squeeze(1) for k in range(len(priors))]
    states = state.expand(n_candidates, -1).clone()
    total = torch.zeros(n_candidates, dtype=torch.float64)
    first = None
    for _ in range(horizon):
        actions = None
        for prior, idx in zip(priors, groups):
            a = prior.sample(states[idx], generator)
            if actions is None:
                actions = torch.empty((n_candidates, a.shape[-1]), dtype=a.dtype)
            actions[idx] = a
        actions = actions.clamp(action_low, action_high)
        if first is None:
            first = actions.clone()
        states = model(states, actions)
        total += cost(states).to(torch.float64)
    # A model that diverged on some candidate must not make it look cheap.
    total = torch.where(torch.isfinite(total), total, torch.full_like(total, float("inf")))
    best = int(torch.argmin(total))
    return Plan(first[best].double().numpy(), best, int(owner[best]), total, first)
