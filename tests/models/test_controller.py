"""Controller: the rollout loop is the E/I RNN step + readout wired to the arm."""

import numpy as np
import pytest
import torch

from motorloop.envs.arm import N_FEEDBACK, ArmEnv
from motorloop.models.controller import (
    Controller,
    RolloutNoise,
    StackedControllers,
    build_controller,
    draw_noise,
)
from motorloop.models.ei_rnn import EIRNN
from motorloop.models.task_net import TaskNet
from motorloop.tasks.reaching import Timing, center_out_conditions, make_batch

CONDS = center_out_conditions(radii=(0.05,), reach_duration_s=0.1)
BATCH = make_batch(CONDS, Timing(target_on_s=(0.02, 0.02), delay_s=(0.05, 0.05)),
                   np.random.default_rng(0))


def test_rollout_equals_stepping_the_modules_by_hand():
    ctrl = build_controller(n_units=20, seed=3)
    with torch.no_grad():
        out = ctrl.rollout(BATCH.joint0, BATCH.task_input, noise=False)
        fb, _ = ctrl.env.reset(options={"joint_state": torch.tensor(BATCH.joint0)})
        task = ctrl.task_net(torch.tensor(BATCH.task_input))
        h = torch.zeros(BATCH.n_trials, 20)
        pos = []
        for k in range(BATCH.n_steps):
            a, h = ctrl.rnn(torch.cat([fb, task[:, k]], dim=1), h)
            fb, *_ = ctrl.env.step(a)
            pos.append(ctrl.env.states["fingertip"])
    assert torch.allclose(out.pos, torch.stack(pos, 1), atol=1e-5)
    assert torch.allclose(out.hidden[:, -1], h, atol=1e-5)


def test_rollout_shapes_and_force_normalisation():
    ctrl = build_controller(n_units=20, seed=0, env_options={"feedback_noise": 0.1})
    out = ctrl.rollout(BATCH.joint0, BATCH.task_input, noise=True,
                       generator=torch.Generator().manual_seed(0))
    b, t = BATCH.n_trials, BATCH.n_steps
    assert out.pos.shape == (b, t, 2) and out.vel.shape == (b, t, 2)
    assert out.force.shape == (b, t, 6) and out.hidden.shape == (b, t, 20)
    fmax = ctrl.env.muscle.max_iso_force.reshape(-1)
    assert torch.allclose(out.force_norm * fmax, out.force, rtol=1e-5)
    assert ((out.excitation > 0) & (out.excitation < 1)).all()


def test_same_generator_seed_same_noisy_rollout():
    ctrl = build_controller(n_units=20, seed=0, env_options={"feedback_noise": 0.1})
    run = lambda: ctrl.rollout(BATCH.joint0, BATCH.task_input, noise=True,
                               generator=torch.Generator().manual_seed(7)).pos
    assert torch.equal(run(), run())


def test_noisy_rollout_without_generator_is_a_value_error():
    with pytest.raises(ValueError, match="Generator"):
        build_controller(n_units=20).rollout(BATCH.joint0, BATCH.task_input, noise=True)


def test_mismatched_input_sizes_are_a_value_error():
    with pytest.raises(ValueError, match="inputs"):
        Controller(EIRNN(n_inputs=N_FEEDBACK + 5, n_units=20), TaskNet(4), ArmEnv())


def test_feedback_noise_has_the_requested_sd_and_is_added_to_the_clean_feedback():
    ctrl = build_controller(n_units=20, seed=0, env_options={"feedback_noise": 0.1})
    noise = draw_noise(ctrl.rnn, 500, 3, 0.1, torch.Generator().manual_seed(0))
    assert float(noise.feedback0.std()) == pytest.approx(0.1, rel=0.05)
    assert float(noise.feedback.std()) == pytest.approx(0.1, rel=0.05)
    assert noise.recurrent.shape == (1, 500, 3, 20) and noise.h0.shape == (1, 500, 20)
    quiet = draw_noise(ctrl.rnn, 500, 3, 0.0, torch.Generator().manual_seed(0))
    assert not quiet.feedback.any() and not quiet.feedback0.any() and quiet.recurrent.any()


def test_two_stacked_controllers_run_exactly_their_own_rollouts():
    controllers = [build_controller(n_units=20, seed=s, env_options={"feedback_noise": 0.1})
                   for s in (1, 2)]
    # model 1's trials are shorter: its inputs and noise are padded to model 0's length
    short = BATCH.n_steps - 5
    own = [c.rollout(BATCH.joint0, BATCH.task_input[:, :n], noise=True,
                     generator=torch.Generator().manual_seed(k))
           for k, (c, n) in enumerate(zip(controllers, (BATCH.n_steps, short)))]
    draws = [draw_noise(c.rnn, BATCH.n_trials, n, 0.1, torch.Generator().manual_seed(k))
             for k, (c, n) in enumerate(zip(controllers, (BATCH.n_steps, short)))]
    padded = np.pad(BATCH.task_input[:, :short], ((0, 0), (0, 5), (0, 0)))
    stacked = StackedControllers(controllers).rollout(
        np.stack([BATCH.joint0] * 2), np.stack([BATCH.task_input, padded]),
        RolloutNoise.stack(draws, BATCH.n_steps), record_hidden=True)
    for k, n in enumerate((BATCH.n_steps, short)):
        assert torch.allclose(stacked.pos[k, :, :n], own[k].pos, atol=1e-6)
        assert torch.allclose(stacked.hidden[k, :, :n], own[k].hidden, atol=1e-6)


def test_stacking_controllers_of_different_sizes_is_a_value_error():
    with pytest.raises(ValueError, match="shapes"):
        StackedControllers([build_controller(n_units=20), build_controller(n_units=30)])


def test_write_back_gives_each_controller_its_own_stacked_weights():
    controllers = [build_controller(n_units=20, seed=s) for s in (1, 2)]
    stack = StackedControllers(controllers)
    with torch.no_grad():
        dict(stack.named_stacked())["rnn.b"][1] += 1.0
    stack.write_back()
    assert torch.equal(controllers[1].rnn.b, torch.ones(20))
    assert torch.equal(controllers[0].rnn.b, torch.zeros(20))
