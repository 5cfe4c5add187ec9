"""One P1 training step (64 trials x 100 steps, forward + backward + Adam) on MotorNet's arm26:
ours (E/I RNN + task net + composite loss) vs MotorNet's own ``PolicyGRU`` loop on the same
effector (``RandomTargetReach``, L1 endpoint loss), one thread each.

Prints ours, the reference and the ratio (reference / ours; > 1 means ours is faster).

    python bench/bench_p1_training.py [--repeats 7]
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

from motorloop.models.controller import build_controller
from motorloop.tasks.reaching import Timing, grid_conditions, make_batch
from motorloop.train.supervised import batch_tensors, composite_loss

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


def our_step(controller, batch, refs, optimizer, generator):
    params = [p for g in optimizer.param_groups for p in g["params"]]
    out = controller.rollout(batch.joint0, batch.task_input, noise=True, generator=generator,
                             record_hidden=False)
    loss, _ = composite_loss(out, refs)
    optimizer.zero_grad()
    loss.backward()
    torch.nn.utils.clip_grad_norm_(params, 1.0)
    optimizer.step()
    controller.rnn.project_()


def timed_pair(fn_a, fn_b, repeats):
    """Median times of two steps run alternately, so that load from other processes on a shared
    machine falls on both alike."""
    fn_a(), fn_b()  # warm-up
    times_a, times_b = [], []
    for _ in range(repeats):
        for fn, times in ((fn_a, times_a), (fn_b, times_b)):
            start = time.perf_counter()
            fn()
            times.append(time.perf_counter() - start)
    return statistics.median(times_a), statistics.median(times_b)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=9)
    args = parser.parse_args()
    torch.set_num_threads(1)

    env = RandomTargetReach(effector=RigidTendonArm26(muscle=RigidTendonHillMuscle()),
                            max_ep_duration=STEPS * 0.01)
    policy = PolicyGRU(env.observation_space.shape[0], HIDDEN, env.n_muscles, device="cpu")
    ref_opt = torch.optim.Adam(policy.parameters(), lr=1e-3)

    controller = build_controller(n_units=HIDDEN, seed=0, env_options={"feedback_noise": 0.1})
    rng = np.random.default_rng(0)
    conds = grid_conditions(15)
    # trials cut to exactly 100 steps: short delays and the quick reaches of the grid
    timing = Timing(target_on_s=(0.1, 0.1), delay_s=(0.2, 0.2), hold_s=0.0)
    quick = np.flatnonzero(conds.durations[:, 0] <= 0.6)
    batch = make_batch(conds, timing, rng, index=rng.choice(quick, BATCH), catch_fraction=0.1,
                       n_steps=STEPS)
    refs = batch_tensors(batch)
    ours_opt = torch.optim.Adam(controller.parameters(), lr=1e-3)
    gen = torch.Generator().manual_seed(0)

    ours, ref = timed_pair(lambda: our_step(controller, batch, refs, ours_opt, gen),
                           lambda: reference_step(env, policy, ref_opt), args.repeats)
    print(f"P1 training step, {BATCH} trials x {STEPS} steps, forward + backward + Adam, 1 thread: "
          f"ours (E/I RNN N={HIDDEN} + task net + composite loss) {ours:.3f} s, MotorNet PolicyGRU "
          f"(hidden {HIDDEN}) {ref:.3f} s, ratio {ref / ours:.2f}x")


if __name__ == "__main__":
    main()
