"""The elongated-block lift on Gymnasium-Robotics FetchPickAndPlace (P3 §2.6)."""

import mujoco
import numpy as np
import pytest

from motorloop.envs.lift import OBS_DIM, ROLL_INDEX, BlockSpec, LiftEnv
from motorloop.train.prior_policy import scripted_action


@pytest.fixture(scope="module")
def env():
    e = LiftEnv()
    yield e
    e.close()


def _scripted_lift(env, com, grasp, seed=3, steps=30):
    env.set_com(com)
    obs = env.reset(seed=seed)
    rolls = []
    for _ in range(steps):
        obs = env.step(scripted_action(obs, grasp, env.block.half_size, env.target_z))
        rolls.append(env.roll)
    return np.array(rolls), obs


def test_set_com_moves_the_inertial_offset_and_the_simulated_centre_of_mass(env):
    env.set_com(0.07)
    env.reset(seed=0)
    body = env.model.body("object0").id
    mujoco.mj_forward(env.model, env.data)
    assert env.model.body_ipos[body].tolist() == [0.07, 0.0, 0.0]
    # The block lies flat along x, so the world centre of mass is 7 cm along x from its origin.
    np.testing.assert_allclose(env.data.xipos[body] - env.data.xpos[body], [0.07, 0, 0],
                               atol=1e-6)
    env.set_com(0.0)


def test_com_shift_changes_the_roll_under_the_same_centred_lift(env):
    centred, _ = _scripted_lift(env, com=0.0, grasp=0.0)
    shifted, obs = _scripted_lift(env, com=0.08, grasp=0.0)
    env.set_com(0.0)
    assert env.lifted
    assert np.degrees(np.abs(centred).max()) < 1.5
    assert np.degrees(np.abs(shifted).max()) > 5.0
    # The heavy +x end goes down: negative roll; the observation carries the same number.
    assert shifted[-1] < 0
    assert obs[ROLL_INDEX] == pytest.approx(shifted[-1])


def test_grasping_above_the_shifted_centre_of_mass_keeps_the_roll_small(env):
    rolls, _ = _scripted_lift(env, com=0.08, grasp=0.08)
    env.set_com(0.0)
    assert np.degrees(np.abs(rolls).max()) < 1.5


def test_fixed_seed_rollout_is_reproducible(env):
    actions = np.random.default_rng(5).uniform(-1, 1, size=(15, 4))

    def rollout():
        obs = [env.reset(seed=11)]
        obs += [env.step(a) for a in actions]
        return np.array(obs)

    first, second = rollout(), rollout()
    assert first.shape == (16, OBS_DIM)
    np.testing.assert_array_equal(first, second)
    other = env.reset(seed=12)
    assert not np.array_equal(other, first[0])


@pytest.mark.parametrize("offset", [0.12, -0.2, float("nan"), "0.05"])
def test_impossible_com_offset_raises_value_error(env, offset):
    with pytest.raises(ValueError, match="com_offset"):
        env.set_com(offset)


def test_nan_action_raises_value_error(env):
    env.reset(seed=0)
    with pytest.raises(ValueError, match="NaN"):
        env.step([0.0, float("nan"), 0.0, 0.0])
    with pytest.raises(ValueError, match="shape"):
        env.step([0.0, 0.0, 0.0])


def test_block_that_does_not_fit_the_gripper_raises_value_error():
    with pytest.raises(ValueError, match="fingers"):
        BlockSpec(half_size=(0.12, 0.06, 0.025))
    with pytest.raises(ValueError, match="long axis"):
        BlockSpec(half_size=(0.02, 0.025, 0.025))
