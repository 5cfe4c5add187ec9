"""Random-shooting MPC (P3 §3.4): the cheapest sampled sequence wins, candidates batched."""

import numpy as np
import pytest
import torch

from motorloop.envs.lift import OBS_DIM, OBS_NAMES, ROLL_INDEX
from motorloop.train.mpc import abs_roll_cost, lift_roll_cost, plan_action


class ConstantPrior:
    """Always the same action (a deterministic 'policy' with a known outcome)."""

    def __init__(self, value):
        self.value = float(value)

    def sample(self, obs, generator=None):
        return torch.full((obs.shape[0], 1), self.value)


class NoisyPrior:
    def __init__(self, scale):
        self.scale = scale

    def sample(self, obs, generator=None):
        return self.scale * torch.randn((obs.shape[0], 1), generator=generator)


class Integrator:
    """s' = s + a on a 1-D state; counts calls and records batch sizes."""

    def __init__(self):
        self.batch_sizes = []

    def __call__(self, states, actions):
        self.batch_sizes.append(states.shape[0])
        return states + actions


def _abs(states):
    return states[..., 0].abs()


def test_mpc_picks_the_prior_that_drives_the_state_to_zero():
    # From s = -3 with horizon 3: pushing +1 costs |-2| + |-1| + |0| = 3, pushing -1 costs 15.
    plan = plan_action(Integrator(), [ConstantPrior(-1.0), ConstantPrior(1.0)], [-3.0],
                       n_candidates=10, horizon=3, cost=_abs)
    assert plan.prior == 1
    assert plan.action.tolist() == [1.0]
    expected = torch.tensor([15.0, 3.0] * 5, dtype=torch.float64)
    torch.testing.assert_close(plan.costs, expected)


def test_mpc_returns_the_first_action_of_the_lowest_cost_candidate():
    gen = torch.Generator().manual_seed(0)
    plan = plan_action(Integrator(), [NoisyPrior(0.5)], [2.0], n_candidates=64, horizon=4,
                       generator=gen, cost=_abs)
    assert plan.best == int(torch.argmin(plan.costs))
    np.testing.assert_allclose(plan.action, plan.first_actions[plan.best].numpy())
    assert float(plan.costs[plan.best]) == pytest.approx(float(plan.costs.min()))


def test_all_candidates_advance_in_one_batched_model_call_per_step():
    model = Integrator()
    plan_action(model, [ConstantPrior(0.1), ConstantPrior(-0.1)], [0.0], n_candidates=500,
                horizon=15, cost=_abs)
    assert model.batch_sizes == [500] * 15


def test_candidates_whose_prediction_diverges_are_never_chosen():
    def model(states, actions):
        nxt = states + actions
        nxt[actions[:, 0] < 0] = float("nan")  # the -1 prior's rollouts blow up
        return nxt

    plan = plan_action(model, [ConstantPrior(-1.0), ConstantPrior(1.0)], [5.0], n_candidates=4,
                       horizon=2, cost=_abs)
    assert plan.prior == 1
    assert torch.isinf(plan.costs[0])


def test_a_fixed_generator_gives_the_same_plan():
    def plan():
        return plan_action(Integrator(), [NoisyPrior(1.0), NoisyPrior(0.2)], [1.0],
                           n_candidates=50, horizon=5, generator=torch.Generator().manual_seed(3),
                           cost=_abs)

    a, b = plan(), plan()
    assert a.best == b.best
    torch.testing.assert_close(a.costs, b.costs)


def test_abs_roll_cost_reads_the_roll_entry_and_lift_cost_adds_the_height_shortfall():
    states = torch.zeros((2, OBS_DIM))
    states[0, ROLL_INDEX], states[1, ROLL_INDEX] = -0.2, 0.1
    z = OBS_NAMES.index("object_z")
    states[:, z] = torch.tensor([0.5, 0.3])
    torch.testing.assert_close(abs_roll_cost(states), torch.tensor([0.2, 0.1]))
    cost = lift_roll_cost(target_z=0.4, lift_weight=5.0)
    torch.testing.assert_close(cost(states), torch.tensor([0.2, 0.1 + 5.0 * 0.1]))


def test_nan_state_and_bad_sizes_raise_value_error():
    priors = [ConstantPrior(1.0)]
    with pytest.raises(ValueError, match="NaN"):
        plan_action(Integrator(), priors, [float("nan")], cost=_abs)
    with pytest.raises(ValueError, match="n_candidates"):
        plan_action(Integrator(), [ConstantPrior(1.0), ConstantPrior(-1.0)], [0.0],
                    n_candidates=1, cost=_abs)
    with pytest.raises(ValueError, match="horizon"):
        plan_action(Integrator(), priors, [0.0], horizon=0, cost=_abs)
    with pytest.raises(ValueError, match="lift_weight"):
        lift_roll_cost(0.4, -1.0)
