"""µSim env: control steps per second of MuSimEnv.step vs raw MuJoCo stepping of the same model.

The reference is ``mujoco.mj_step(model, data, nstep=frame_skip)`` on the env's own compiled model
(with the target body), i.e. the physics of one control step and nothing else. Ours adds the action
write, the target update, the observation (all default channels), the 60 ms delay buffer and the
reward, and a reset at the end of each episode (the reference resets its data to the same start
pose as often). Rates are the best of a few interleaved rounds, as the machine is shared. The quality bar
of issue 7 is a ratio of at least 0.5.

    python bench/bench_musim_env.py
"""

import time

import mujoco
import numpy as np

from motorloop.envs.musim import MuSimEnv

N_STEPS, ROUNDS = 4000, 5


def _circles(dt=0.01):
    t = np.arange(0.0, 2.0 + 1e-9, dt)
    return np.stack([40.0 * np.stack([np.cos(2 * np.pi * f * t), np.sin(2 * np.pi * f * t)], -1)
                     for f in (0.5, 1.0, 1.5, 2.0)])


def _kinematics(model):
    if model == "arm26":
        return _circles(), {}
    theta = np.linspace(0.8, 1.6, 201)
    arc = 0.3 * np.stack([np.cos(theta), np.sin(theta)], -1)
    return arc, {"kinematics_units": "m", "centre": (arc.min(0) + arc.max(0)) / 2}


def _env_rate(env, actions):
    env.reset(seed=0, options={"condition": 0})
    start = time.perf_counter()
    for a in actions:
        if env.step(a)[3]:
            env.reset(options={"condition": 0})
    return len(actions) / (time.perf_counter() - start)


def _raw_rate(model, data, actions, nstep, episode_steps, qpos0):
    # Reset like the env does (same start pose, same episode length), so that both loops spend the
    # same share of time against joint limits, where the constraint solver costs more.
    start = time.perf_counter()
    for t, a in enumerate(actions):
        if t % episode_steps == 0:
            mujoco.mj_resetData(model, data)
            data.qpos[:] = qpos0
        data.ctrl[:] = a
        mujoco.mj_step(model, data, nstep=nstep)
    return len(actions) / (time.perf_counter() - start)


def compare(model="arm26"):
    kinematics, extra = _kinematics(model)
    env = MuSimEnv(kinematics, model=model, delay_ms=60.0, **extra)
    actions = np.random.default_rng(0).uniform(0, 1, (N_STEPS,) + env.action_space.shape)
    actions = actions.astype(np.float32)
    data = mujoco.MjData(env.model)
    env.reset(seed=0, options={"condition": 0})
    episode, qpos0 = env.episode_steps(0), env.data.qpos.copy()
    ours, raw = 0.0, 0.0
    for _ in range(ROUNDS):
        ours = max(ours, _env_rate(env, actions))
        raw = max(raw, _raw_rate(env.model, data, actions, env.frame_skip, episode, qpos0))
    print(f"{model} control steps/s ({env.frame_skip} physics steps each, "
          f"{env.observation_space.shape[0]} obs, delay {env.delay_steps}): ours {ours:.0f}, "
          f"reference raw mj_step x{env.frame_skip} {raw:.0f}, ratio {ours / raw:.2f}")


def main():
    compare("arm26")
    compare("elbow2")


if __name__ == "__main__":
    main()
