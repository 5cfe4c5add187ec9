"""Arm environment: MotorNet's arm26 physics, P1 feedback, delays and noise."""

import numpy as np
import pytest
import torch
from motornet.effector import RigidTendonArm26
from motornet.environment import Environment
from motornet.muscle import RigidTendonHillMuscle

from motorloop.envs.arm import N_FEEDBACK, ArmEnv, ArmGeometry, arm_geometry

Q0 = torch.tensor([[0.6, 1.5], [0.3, 1.9]])
ACTION = torch.tensor([[0.2, 0.05, 0.1, 0.3, 0.05, 0.1], [0.0, 0.4, 0.2, 0.1, 0.3, 0.0]])


def test_geometry_is_motornets_arm26():
    geo = arm_geometry()
    assert (geo.l1, geo.l2) == pytest.approx((0.309, 0.333))
    assert geo.shoulder_limits == pytest.approx((0.0, np.deg2rad(135)))
    assert geo.elbow_limits == pytest.approx((0.0, np.deg2rad(155)))
    default = ArmGeometry()
    assert (default.l1, default.l2) == pytest.approx((geo.l1, geo.l2))
    assert default.shoulder_limits + default.elbow_limits == pytest.approx(
        geo.shoulder_limits + geo.elbow_limits)


def test_feedback_equals_motornets_own_observation_reordered():
    ours = ArmEnv()
    ref = Environment(RigidTendonArm26(RigidTendonHillMuscle()), max_ep_duration=1.0)
    fb, _ = ours.reset(options={"joint_state": Q0})
    obs, _ = ref.reset(options={"joint_state": Q0, "deterministic": True})
    assert fb.shape == (2, N_FEEDBACK)
    # MotorNet's observation: goal (2), fingertip (2), lengths/l0 (6), velocities/vmax (6)
    assert torch.allclose(fb, torch.cat([obs[:, 4:], obs[:, 2:4]], dim=1))
    for _ in range(5):
        fb, *_ = ours.step(ACTION)
        obs, *_ = ref.step(ACTION, deterministic=True)
    assert torch.allclose(fb, torch.cat([obs[:, 4:], obs[:, 2:4]], dim=1), atol=1e-6)


def test_vision_delay_returns_the_fingertip_two_steps_back():
    env = ArmEnv(vision_delay=0.02)
    env.reset(options={"joint_state": Q0})
    tips = [env.states["fingertip"].clone()]
    for _ in range(4):
        fb, *_ = env.step(ACTION)
        tips.append(env.states["fingertip"].clone())
    assert torch.allclose(fb[:, 12:], tips[-3])
    assert torch.allclose(fb[:, :12], env._current_feedback()[:, :12])


def test_delay_that_is_not_a_multiple_of_dt_is_a_value_error():
    with pytest.raises(ValueError, match="multiple of dt"):
        ArmEnv(vision_delay=0.015)


def test_reset_without_joint_state_is_a_value_error():
    with pytest.raises(ValueError, match="joint_state"):
        ArmEnv().reset(options={})
