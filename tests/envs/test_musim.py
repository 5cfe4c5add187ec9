"""The µSim environment: reward, delay, resets, targets, generality and bad inputs."""

import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from motorloop.envs.musim import MuSimEnv, delay_steps, prepare_targets, reward_function
from motorloop.errors import InputError

DT = 0.01  # arm26: 2 ms physics x frame_skip 5


def circles(speeds_hz=(0.5, 1.0), radius_mm=40.0, duration_s=1.0):
    """Hand paths on a circle, one per speed, sampled at the control step (mm)."""
    t = np.arange(0.0, duration_s + 1e-9, DT)
    return np.stack([radius_mm * np.stack([np.cos(2 * np.pi * f * t), np.sin(2 * np.pi * f * t)],
                                          -1) for f in speeds_hz])


@pytest.fixture(scope="module")
def env():
    e = MuSimEnv(circles())
    yield e
    e.close()


def _rollout(env, actions, seed=0, condition=0):
    obs = [env.reset(seed=seed, options={"condition": condition})[0]]
    for a in actions:
        obs.append(env.step(a)[0])
    return np.array(obs)


def _write(tmp_path, xml, name="model.xml"):
    path = tmp_path / name
    path.write_text(xml)
    return path


ONE_JOINT = """<mujoco><compiler autolimits="true"/><worldbody><body>
  <joint name="j" type="hinge" axis="0 0 1" range="-1 1"/>
  <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.01" contype="0" conaffinity="0"/>
  <site name="hand" pos="0.3 0 0"/></body></worldbody>
  <tendon><fixed name="t"><joint joint="j" coef="-0.02"/></fixed></tendon>
  <actuator>{}</actuator></mujoco>"""


# --- reward ---------------------------------------------------------------------------------

def test_exponential_reward_is_one_at_the_target_and_decays_at_rate_w_d():
    reward = reward_function("exponential", w_d=5.0)
    assert reward([0.0, 0.0]) == 1.0
    assert reward([0.03, 0.04]) == pytest.approx(math.exp(-5.0 * 0.05))
    # exponential in the distance: each further 10 cm multiplies the reward by exp(-0.5)
    assert reward([0.2, 0.0]) / reward([0.1, 0.0]) == pytest.approx(math.exp(-0.5))


def test_musim_reward_sums_one_power_of_the_base_per_axis():
    reward = reward_function("musim", base=1000.0, scale=5.0)
    assert reward([0.0, 0.0]) == pytest.approx(10.0)
    assert reward([0.01, -0.02]) == pytest.approx(5.0 * (1000 ** -0.01 + 1000 ** -0.02))


def test_step_reward_is_the_configured_function_of_the_scored_distance(env):
    env.reset(seed=0, options={"condition": 1})
    for _ in range(5):
        _, reward, _, _, info = env.step(np.full(6, 0.2, np.float32))
        assert reward == pytest.approx(math.exp(-5.0 * info["distance"]))


def test_bad_reward_parameters_are_value_errors():
    with pytest.raises(ValueError, match="reward must be one of"):
        reward_function("gaussian")
    with pytest.raises(ValueError, match="w_d > 0"):
        reward_function("exponential", w_d=0.0)


# --- delay ----------------------------------------------------------------------------------

def test_delay_steps_round_milliseconds_to_control_steps():
    assert delay_steps(60.0, 10.0) == 6
    assert delay_steps(64.0, 10.0) == 6
    assert delay_steps(0.0, 10.0) == 0
    with pytest.raises(ValueError, match="delay_ms"):
        delay_steps(-1.0, 10.0)


def test_delayed_observation_is_exactly_the_one_delta_steps_earlier():
    actions = np.random.default_rng(0).uniform(0, 1, (20, 6)).astype(np.float32)
    now = _rollout(MuSimEnv(circles()), actions)
    delayed_env = MuSimEnv(circles(), delay_ms=60.0)
    assert delayed_env.delay_steps == 6
    delayed = _rollout(delayed_env, actions)
    for t in range(len(actions) + 1):
        np.testing.assert_array_equal(delayed[t], now[max(0, t - 6)])


def test_a_shortened_delay_reads_that_many_steps_back_and_stays_within_the_configured_one():
    actions = np.random.default_rng(2).uniform(0, 1, (15, 6)).astype(np.float32)
    now = _rollout(MuSimEnv(circles()), actions)
    env = MuSimEnv(circles(), delay_ms=60.0)
    env.set_delay_steps(2)
    shortened = _rollout(env, actions)
    for t in range(len(actions) + 1):
        np.testing.assert_array_equal(shortened[t], now[max(0, t - 2)])
    env.set_delay_steps(6)
    np.testing.assert_array_equal(np.stack(_rollout(env, actions)),
                                  np.stack(_rollout(MuSimEnv(circles(), delay_ms=60.0), actions)))
    for bad in (7, -1, 2.0):
        with pytest.raises(ValueError, match=r"delay steps must be an int in \[0, 6\]"):
            env.set_delay_steps(bad)


def test_info_state_is_the_undelayed_observation():
    actions = np.random.default_rng(1).uniform(0, 1, (12, 6)).astype(np.float32)
    now = _rollout(MuSimEnv(circles()), actions)
    env = MuSimEnv(circles(), delay_ms=60.0)
    _, info = env.reset(seed=0, options={"condition": 0})
    states = [info["state"]]
    for a in actions:
        states.append(env.step(a)[-1]["state"])
    np.testing.assert_array_equal(np.stack(states), np.stack(now))


# --- resets and episodes ----------------------------------------------------------------------

def test_reset_with_the_same_seed_is_reproducible():
    env = MuSimEnv(circles(speeds_hz=(0.5, 1.0, 1.5, 2.0)), init_qpos_noise=0.05)
    first, info1 = env.reset(seed=3)
    again, info2 = env.reset(seed=3)
    other, _ = env.reset(seed=4)
    np.testing.assert_array_equal(first, again)
    assert info1["condition"] == info2["condition"]
    assert not np.array_equal(first, other)


def test_on_path_reset_puts_the_hand_on_each_path_start(env):
    for c in range(env.n_conditions):
        _, info = env.reset(seed=0, options={"condition": c})
        assert info["distance"] < 1e-6
        assert env.data.qvel.tolist() == [0.0, 0.0]


def test_home_reset_starts_at_the_keyframe():
    env = MuSimEnv(circles(), reset_pose="home")
    env.reset(seed=0)
    np.testing.assert_allclose(env.data.qpos, env.model.key_qpos[0])


def test_episode_is_truncated_after_the_path_and_the_fixed_steps():
    env = MuSimEnv(circles(duration_s=0.2), n_fixed_steps=3)
    env.reset(seed=0, options={"condition": 0})
    assert env.episode_steps(0) == 3 + 21
    flags = [env.step(np.zeros(6, np.float32))[3] for _ in range(24)]
    assert flags == [False] * 23 + [True]


def test_hand_far_from_the_target_terminates_with_the_penalty():
    env = MuSimEnv(circles(speeds_hz=(2.0,)), terminate_distance=0.01, termination_penalty=-5.0)
    env.reset(seed=0)
    for _ in range(50):  # a relaxed arm falls behind a target moving at 0.5 m/s
        _, reward, terminated, _, info = env.step(np.zeros(6, np.float32))
        if terminated:
            break
    assert terminated and info["distance"] > 0.01
    assert reward == pytest.approx(math.exp(-5.0 * info["distance"]) - 5.0)


def test_actions_beyond_the_control_range_act_like_its_bounds():
    high = _rollout(MuSimEnv(circles()), np.full((5, 6), 4.0, np.float32))
    bound = _rollout(MuSimEnv(circles()), np.ones((5, 6), np.float32))
    np.testing.assert_array_equal(high, bound)


# --- observation ----------------------------------------------------------------------------

def test_observation_after_a_step_describes_the_new_state(env):
    env.reset(seed=0, options={"condition": 0})
    for _ in range(7):
        obs = env.step(np.full(6, 0.5, np.float32))[0]
    assert env.data.time == pytest.approx(7 * DT)
    s = env.obs_slices
    data = mujoco.MjData(env.model)
    data.qpos[:] = obs[s["joint_angle"]]
    mujoco.mj_kinematics(env.model, data)
    np.testing.assert_allclose(obs[s["hand_position"]], data.site_xpos[env.hand_site][:2],
                               atol=1e-5)
    np.testing.assert_allclose(obs[s["muscle_activation"]], env.data.act, atol=1e-6)
    np.testing.assert_allclose(obs[s["hand_target_difference"]],
                               obs[s["hand_position"]] - obs[s["target_position"]], atol=1e-6)


def test_hand_velocity_is_the_jacobian_times_joint_velocity(env):
    env.reset(seed=0, options={"condition": 0})
    for _ in range(5):
        obs = env.step(np.array([1, 0, 0, 1, 0, 0], np.float32))[0]
    jac = np.zeros((3, env.model.nv))
    mujoco.mj_jacSite(env.model, env.data, jac, None, env.hand_site)
    np.testing.assert_allclose(obs[env.obs_slices["hand_velocity"]], (jac @ env.data.qvel)[:2],
                               atol=1e-5)


def test_channels_switch_on_by_name_in_canonical_order():
    env = MuSimEnv(circles(), channels={"hand_position": True, "muscle_length": True,
                                        "joint_angle": False})
    assert env.channels == ("muscle_length", "hand_position")
    assert env.observation_space.shape == (8,)
    assert env.obs_slices == {"muscle_length": slice(0, 6), "hand_position": slice(6, 8)}


def test_task_channel_carries_the_condition_value():
    env = MuSimEnv(circles(), channels=["hand_position", "task"], task_values=[0.25, 0.75])
    obs, _ = env.reset(seed=0, options={"condition": 1})
    assert obs[env.obs_slices["task"]].tolist() == [0.75]


def test_frame_skip_sets_the_control_step():
    env = MuSimEnv(circles(), timestep_ms=1.0, frame_skip=10)
    assert env.control_dt == pytest.approx(0.01)
    env.reset(seed=0)
    env.step(np.zeros(6, np.float32))
    assert env.data.time == pytest.approx(0.01)


@pytest.mark.filterwarnings("ignore:.*Box observation space m:UserWarning")
def test_gymnasium_checker_accepts_the_env():
    check_env(MuSimEnv(circles()), skip_render_check=True)


def test_env_runs_inside_a_gymnasium_vector_env():
    vec = gym.vector.SyncVectorEnv([lambda: MuSimEnv(circles())] * 2)
    obs, _ = vec.reset(seed=0)
    obs, reward, *_ = vec.step(np.zeros((2, 6), np.float32))
    assert obs.shape == (2, 32) and reward.shape == (2,)


# --- targets --------------------------------------------------------------------------------

def test_targets_are_converted_scaled_and_centred_on_the_recorded_midpoint():
    square = np.array([[0, 0], [100, 0], [100, 50], [0, 50]], float)  # mm, midpoint (50, 25)
    paths = prepare_targets(square, control_dt_s=DT, centre=[0.1, 0.4, 0.02], units="mm",
                            scale=2.0)
    expected = np.array([[0.0, 0.35], [0.2, 0.35], [0.2, 0.45], [0.0, 0.45]])
    np.testing.assert_allclose(paths.positions[0][:, :2], expected, atol=1e-12)
    assert paths.positions[0][:, 2].tolist() == [0.02] * 4
    np.testing.assert_allclose(paths.velocities[0], np.gradient(paths.positions[0], DT, axis=0))


def test_targets_are_resampled_to_the_control_step():
    line = np.stack([np.arange(0.0, 101.0), np.zeros(101)], -1)  # 1 mm per 1 ms sample
    paths = prepare_targets(line, control_dt_s=DT, centre=[0, 0, 0], sample_dt_s=0.001)
    assert paths.positions[0].shape == (11, 3)
    np.testing.assert_allclose(np.diff(paths.positions[0][:, 0]), 0.01)


def test_unreachable_path_start_is_an_input_error():
    with pytest.raises(InputError, match="mm from the nearest hand position of"):
        MuSimEnv(circles(), centre=[0.0, 2.0])


# --- generality -----------------------------------------------------------------------------

def test_second_model_with_other_joint_and_muscle_counts_runs_unchanged():
    theta = np.linspace(0.8, 1.6, 40)
    arc = 0.3 * np.stack([np.cos(theta), np.sin(theta)], -1)  # on the fingertip's circle, m
    env = MuSimEnv(arc, model="elbow2", kinematics_units="m",
                   centre=(arc.min(0) + arc.max(0)) / 2)
    assert env.muscle_names == ("flexor", "extensor")
    assert env.action_space.shape == (2,)
    assert env.obs_slices["joint_angle"] == slice(6, 7)
    assert env.observation_space.shape == (2 * 3 + 2 + 5 * 2,)
    _, info = env.reset(seed=0)
    assert info["distance"] < 1e-6  # inverse kinematics on one joint
    truncated, steps = False, 0
    while not truncated:
        obs, reward, _, truncated, _ = env.step(np.array([0.4, 0.1], np.float32))
        steps += 1
    assert steps == 40 and np.isfinite(obs).all() and 0 < reward <= 1


def test_user_mjcf_with_a_custom_hand_site_name(tmp_path):
    path = _write(tmp_path, ONE_JOINT.replace('name="hand"', 'name="tip"').format(
        '<muscle tendon="t" force="50"/>'))
    env = MuSimEnv(np.array([[0.3, 0.0], [0.29, 0.05]]), model=str(path), hand="tip",
                   kinematics_units="m", centre=[0.295, 0.025])
    assert env.muscle_names == ("",)
    env.reset(seed=0)
    assert np.isfinite(env.step(np.ones(1, np.float32))[0]).all()


# --- bad input ------------------------------------------------------------------------------

def test_mjcf_without_muscle_actuators_is_an_input_error(tmp_path):
    path = _write(tmp_path, ONE_JOINT.format('<motor joint="j" gear="1"/>'))
    with pytest.raises(InputError, match="no muscle actuators") as err:
        MuSimEnv(circles(), model=str(path))
    assert err.value.source == str(path) and err.value.field == "actuator"


def test_kinematics_with_nan_is_an_input_error_naming_the_source():
    kin = circles()
    kin[1, 17, 0] = np.nan
    with pytest.raises(InputError, match="condition 1: 1 NaN/inf values, first at sample 17") \
            as err:
        MuSimEnv(kin, kinematics_source="results/neural/sessions/D_cycling.nc",
                 kinematics_field="hand_pos")
    assert err.value.source == "results/neural/sessions/D_cycling.nc"
    assert err.value.field == "hand_pos"


def test_channel_the_model_lacks_is_an_input_error_naming_it(tmp_path):
    # a muscle without activation dynamics (dyntype none) has no activation to observe
    path = _write(tmp_path, ONE_JOINT.format(
        '<general tendon="t" gaintype="muscle" biastype="muscle" dyntype="none" '
        'lengthrange="0.01 0.05" gainprm="0.75 1.05 50 200 0.5 1.6 1.5 1.3 1.2" '
        'biasprm="0.75 1.05 50 200 0.5 1.6 1.5 1.3 1.2" ctrlrange="0 1"/>'))
    kin, centre = np.array([[0.3, 0.0], [0.29, 0.05]]), [0.295, 0.025]
    with pytest.raises(InputError, match="cannot observe: muscles without activation") as err:
        MuSimEnv(kin, model=str(path), kinematics_units="m", centre=centre)
    assert err.value.field == "channels.muscle_activation"
    env = MuSimEnv(kin, model=str(path), kinematics_units="m", centre=centre,
                   channels=["muscle_length", "hand_position"])
    assert env.observation_space.shape == (3,)


def test_task_channel_without_task_values_is_an_input_error():
    with pytest.raises(InputError, match="no task_values") as err:
        MuSimEnv(circles(), channels=["hand_position", "task"])
    assert err.value.field == "channels.task"


def test_unknown_channel_is_a_value_error_naming_it():
    with pytest.raises(ValueError, match=r"unknown observation channel\(s\) \['emg'\]"):
        MuSimEnv(circles(), channels=["hand_position", "emg"])


def test_missing_hand_site_is_an_input_error_listing_the_sites():
    with pytest.raises(InputError, match="no site or body named wrist; the model.s sites: "):
        MuSimEnv(circles(), hand="wrist")


def test_unknown_config_key_is_an_input_error():
    with pytest.raises(InputError, match="musim.env.wd: unknown key"):
        MuSimEnv(circles(), {"wd": 5.0})


def test_muscles_without_a_control_range_take_excitations_in_zero_one(tmp_path):
    path = _write(tmp_path, ONE_JOINT.format(
        '<general tendon="t" dyntype="muscle" gaintype="muscle" biastype="muscle" '
        'lengthrange="0.01 0.05" gainprm="0.75 1.05 50 200 0.5 1.6 1.5 1.3 1.2" '
        'biasprm="0.75 1.05 50 200 0.5 1.6 1.5 1.3 1.2"/>'))
    env = MuSimEnv(np.array([[0.3, 0.0], [0.29, 0.05]]), model=str(path),
                   kinematics_units="m", centre=[0.295, 0.025])
    assert env.action_space.low.tolist() == [0.0] and env.action_space.high.tolist() == [1.0]
    env.reset(seed=0)
    env.step(np.array([7.0], np.float32))
    assert env.data.ctrl.tolist() == [1.0]
