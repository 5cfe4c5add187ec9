"""One P1 training step (64 trials x 100 steps, forward + backward + Adam) on MotorNet's arm26:
ours (E/I RNN + task net + composite loss) vs MotorNet's own ``PolicyGRU`` loop on the same
effector (``RandomTargetReach``, L1 endpoint loss), one thread each; then stacked training
(:func:`motorloop.train.supervised.train_group`): one step of K = 8 models against 8 steps of
one model, and its time per model against MotorNet's loop.

The steps are those of ``train_group``: each model's noise drawn from its own generator, one
rollout of the stack, the composite loss per model, per-model gradient clipping, Adam, Dale's
projection, with denormals flushed (:func:`~motorloop.train.supervised.flush_denormals`, as
in training; for the reference loop too). One model alone is the stack of one (what ``train``
runs).

Prints ours, the reference and the ratio (reference / ours; > 1 means ours is faster), and

    stacked K=8: X.Xx per model vs one at a time

the time of 8 single steps divided by the time of one stacked step of 8.

    python bench/bench_p1_training.py [--repeats 9] [--models 8]
"""

import argparse
import statistics
import time

import numpy as np
import torch
from motornet.effector import RigidTendonArm26
from motornet.environment import RandomTargetReach
from motornet.muscle import RigidTendonHillMuscle
from motornet.policy import PolicyGRU

from motorloop.models.controller import (RolloutNoise, StackedControllers, build_controller,
                                         draw_noise)
from motorloop.tasks.reaching import Timing, grid_conditions, make_batch
from motorloop.train.supervised import (LossWeights, clip_per_model, composite_loss,
                                        flush_denormals, stacked_batch_tensors)

BATCH, STEPS, HIDDEN = 64, 100, 100


def reference_step(env, policy, optimizer):
    h = policy.init_hidden(BATCH)
    obs, _ = env.reset(options={"batch_size": BATCH})
    xy = []
    for _ in range(STEPS):
        action, h = policy(obs, h)
        obs, _, _, _, info = env.step(action)
        xy.append(info["states"]["fingertip"])
    loss = torch.mean(torch.abs(torch.stack(xy, 1) - env.goal[:, None]))
    optimizer.zero_grad()
    loss.backward()
    torch.nn.utils.clip_grad_norm_(policy.parameters(), 1.0)
    optimizer.step()


def stacked_trainer(n_models, batch):
    """One training step of ``n_models`` stacked models on ``batch`` (each model its own
    noise), as train_group takes it."""
    controllers = [build_controller(n_units=HIDDEN, seed=k, env_options={"feedback_noise": 0.1})
                   for k in range(n_models)]
    stack = StackedControllers(controllers)
    params = list(stack.weights)
    optimizer = torch.optim.Adam(params, lr=1e-3)
    refs = stacked_batch_tensors([batch] * n_models, batch.n_steps)
    joint0, task_input = (np.stack([x] * n_models) for x in (batch.joint0, batch.task_input))
    generators = [torch.Generator().manual_seed(k) for k in range(n_models)]

    def step():
        noise = RolloutNoise.stack([draw_noise(stack.rnn, BATCH, batch.n_steps, 0.1, gen)
                                    for gen in generators], batch.n_steps)
        out = stack.rollout(joint0, task_input, noise)
        loss, _ = composite_loss(out, refs, [LossWeights()] * n_models)
        optimizer.zero_grad()
        loss.sum().backward()
        clip_per_model(params, 1.0)
        optimizer.step()
        stack.project_()
    return step


def timed(fns, repeats):
    """Median times of steps run in turn, so that load from other processes on a shared
    machine falls on all alike."""
    for fn in fns:
        fn()  # warm-up
    times = [[] for _ in fns]
    for _ in range(repeats):
        for fn, own in zip(fns, times):
            start = time.perf_counter()
            fn()
            own.append(time.perf_counter() - start)
    return [statistics.median(t) for t in times]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=9)
    parser.add_argument("--models", type=int, default=8)
    args = parser.parse_args()
    torch.set_num_threads(1)

    env = RandomTargetReach(effector=RigidTendonArm26(muscle=RigidTendonHillMuscle()),
                            max_ep_duration=STEPS * 0.01)
    policy = PolicyGRU(env.observation_space.shape[0], HIDDEN, env.n_muscles, device="cpu")
    ref_opt = torch.optim.Adam(policy.parameters(), lr=1e-3)

    rng = np.random.default_rng(0)
    conds = grid_conditions(15)
    # trials cut to exactly 100 steps: short delays and the quick reaches of the grid
    timing = Timing(target_on_s=(0.1, 0.1), delay_s=(0.2, 0.2), hold_s=0.0)
    quick = np.flatnonzero(conds.durations[:, 0] <= 0.6)
    batch = make_batch(conds, timing, rng, index=rng.choice(quick, BATCH), catch_fraction=0.1,
                       n_steps=STEPS)

    k = args.models
    with flush_denormals():  # as train_group runs, for all three alike
        ours, stacked, ref = timed([stacked_trainer(1, batch), stacked_trainer(k, batch),
                                    lambda: reference_step(env, policy, ref_opt)], args.repeats)
    print(f"P1 training step, {BATCH} trials x {STEPS} steps, forward + backward + Adam, 1 thread: "
          f"ours (E/I RNN N={HIDDEN} + task net + composite loss) {ours:.3f} s, MotorNet PolicyGRU "
          f"(hidden {HIDDEN}) {ref:.3f} s, ratio {ref / ours:.2f}x")
    print(f"stacked K={k}: {k * ours / stacked:.1f}x per model vs one at a time "
          f"({stacked:.3f} s per step of {k} models, {ours:.3f} s per step of one)")
    print(f"stacked K={k} throughput: {stacked / k:.4f} s per model-step, MotorNet PolicyGRU "
          f"{ref:.3f} s per step, ratio {ref * k / stacked:.1f}x")


if __name__ == "__main__":
    main()
