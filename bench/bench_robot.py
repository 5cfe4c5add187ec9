"""Robot lift: env steps and MPC steps per second vs raw MuJoCo stepping of the same model.

Prints, each as ours / reference / ratio:
  1. LiftEnv.step (Gymnasium-Robotics step + our observation) vs mujoco.mj_step x n_substeps;
  2. one MPC control step (500 x 15 random shooting + env step) vs the same raw physics step;
  3. batched random shooting vs the same plan with one Python loop per candidate.

    python bench/bench_robot.py
"""

import time

import mujoco
import numpy as np
import torch

from motorloop.envs.lift import ACTION_DIM, OBS_DIM, LiftEnv
from motorloop.models.dynamics import DynamicsModel
from motorloop.train.mpc import lift_roll_cost, plan_action
from motorloop.train.prior_policy import GaussianPolicy

N_ENV, N_MPC, N_LOOP = 400, 20, 1
R, T = 500, 15


def _rate(fn, n):
    start = time.perf_counter()
    for _ in range(n):
        fn()
    return n / (time.perf_counter() - start)


def _loop_plan(model, priors, obs, cost, gen):
    # Reference: the same random shooting with one rollout at a time.
    best, best_cost = None, float("inf")
    with torch.no_grad():
        for i in range(R):
            s = torch.as_tensor(obs, dtype=torch.float32)[None]
            total, first = 0.0, None
            for _ in range(T):
                a = priors[i % len(priors)].sample(s, gen).clamp(-1, 1)
                first = a if first is None else first
                s = model(s, a)
                total += float(cost(s)[0])
            if total < best_cost:
                best, best_cost = first, total
    return best


def main():
    torch.set_num_threads(1)
    env = LiftEnv()
    obs = env.reset(seed=0)
    zero = np.zeros(ACTION_DIM)
    ours_env = _rate(lambda: env.step(zero), N_ENV)
    model, data = env.model, env.data
    raw = _rate(lambda: mujoco.mj_step(model, data, nstep=env.n_substeps), N_ENV)
    print(f"env steps/s: LiftEnv {ours_env:.0f}, raw mj_step x{env.n_substeps} {raw:.0f}, "
          f"ratio {ours_env / raw:.2f}")

    torch.manual_seed(0)
    dyn = DynamicsModel(OBS_DIM, ACTION_DIM).eval()
    priors = [GaussianPolicy(torch.zeros(OBS_DIM), torch.ones(OBS_DIM)) for _ in range(2)]
    cost = lift_roll_cost(env.target_z, 0.5)
    gen = torch.Generator().manual_seed(0)
    obs = env.reset(seed=1)

    def mpc_step():
        nonlocal obs
        plan = plan_action(dyn, priors, obs, R, T, gen, cost=cost)
        obs = env.step(plan.action)

    ours_mpc = _rate(mpc_step, N_MPC)
    print(f"MPC steps/s ({R} x {T} random shooting + env step): {ours_mpc:.1f}, raw "
          f"mj_step x{env.n_substeps} {raw:.0f}, ratio {ours_mpc / raw:.4f}")

    batched = _rate(lambda: plan_action(dyn, priors, obs, R, T, gen, cost=cost), 5)
    looped = _rate(lambda: _loop_plan(dyn, priors, obs, cost, gen), N_LOOP)
    print(f"plans/s: batched {batched:.1f}, one loop per candidate {looped:.2f}, "
          f"ratio {batched / looped:.0f}x")
    env.close()


if __name__ == "__main__":
    main()
