"""Our arm26 MJCF against MotorNet 0.3.0's RigidTendonArm26: skeleton, muscle geometry, force scale."""

import mujoco
import numpy as np
import pytest
import torch
from motornet.effector import RigidTendonArm26
from motornet.muscle import RigidTendonHillMuscle

from motorloop.envs.musim_model import load_model, muscle_ids, muscle_lengths

# Joint angles spread over the arm's range (rad): shoulder 0-135 deg, elbow 0-155 deg.
POSES = np.array([[0.1, 0.1], [0.4, 1.1], [0.785, 1.571], [1.2, 0.3], [2.0, 2.2], [2.3, 2.6]])


@pytest.fixture(scope="module")
def arm():
    model = load_model("arm26")
    return model, mujoco.MjData(model)


@pytest.fixture(scope="module")
def motornet_states():
    effector = RigidTendonArm26(muscle=RigidTendonHillMuscle(), timestep=0.01)
    effector.reset(options={"batch_size": len(POSES),
                            "joint_state": torch.tensor(POSES, dtype=torch.float32)})
    return effector, effector.states


def _at(model, data, qpos):
    data.qpos[:] = qpos
    data.qvel[:] = 0
    mujoco.mj_forward(model, data)


def _moment_arms(model, data, qpos, h=1e-6):
    """d(tendon length)/d(joint angle), (joint, muscle), by central differences."""
    arms = np.zeros((model.nv, model.ntendon))
    for j in range(model.nv):
        lengths = []
        for step in (h, -h):
            q = np.array(qpos, dtype=float)
            q[j] += step
            _at(model, data, q)
            lengths.append(data.ten_length.copy())
        arms[j] = (lengths[0] - lengths[1]) / (2 * h)
    return arms


def test_hand_position_is_motornet_forward_kinematics(arm, motornet_states):
    model, data = arm
    _, states = motornet_states
    hand = model.site("hand").id
    for k, q in enumerate(POSES):
        _at(model, data, q)
        l1, l2 = 0.309, 0.333
        expected = [l1 * np.cos(q[0]) + l2 * np.cos(q.sum()), l1 * np.sin(q[0]) + l2 * np.sin(q.sum())]
        np.testing.assert_allclose(data.site_xpos[hand][:2], expected, atol=1e-9)
        np.testing.assert_allclose(data.site_xpos[hand][:2], states["fingertip"][k].numpy(),
                                   atol=1e-6)
        assert data.site_xpos[hand][2] == 0.0


def test_link_masses_inertias_and_limits_are_motornet_arm26(arm, motornet_states):
    model, _ = arm
    effector, _ = motornet_states
    skel = effector.skeleton
    upper, fore = model.body("upper_arm").id, model.body("forearm").id
    np.testing.assert_allclose(model.body_mass[[upper, fore]], [skel.m1, skel.m2])
    np.testing.assert_allclose(model.body_ipos[[upper, fore], 0], [skel.L1g, skel.L2g])
    np.testing.assert_allclose(model.body_inertia[[upper, fore], 2], [skel.I1, skel.I2])
    np.testing.assert_allclose(model.jnt_range, np.stack([effector.pos_lower_bound.numpy(),
                                                          effector.pos_upper_bound.numpy()], 1),
                               atol=1e-6)


def test_moment_arms_match_motornet_within_a_millimetre(arm, motornet_states):
    model, data = arm
    effector, states = motornet_states
    names = [model.actuator(i).name for i in range(model.nu)]
    assert names == effector.muscle_name
    for k, q in enumerate(POSES):
        ours = _moment_arms(model, data, q)
        theirs = states["geometry"][k, 2:, :].numpy()  # (joint, muscle)
        np.testing.assert_allclose(ours, theirs, atol=1e-3)


def test_moment_arm_signs_make_flexors_flexors(arm):
    # MotorNet's convention (MuJoCo's too): a muscle that shortens as the angle grows flexes.
    model, data = arm
    arms = _moment_arms(model, data, [0.785, 1.571])
    shoulder, elbow = arms
    names = [model.actuator(i).name for i in range(model.nu)]
    sign = dict(zip(names, zip(np.sign(shoulder.round(6)), np.sign(elbow.round(6)))))
    assert sign == {"pectoralis": (-1, 0), "deltoid": (1, 0), "brachioradialis": (0, -1),
                    "tricepslat": (0, 1), "biceps": (-1, -1), "tricepslong": (1, 1)}


def test_normalised_fibre_lengths_match_motornet(arm, motornet_states):
    model, data = arm
    effector, states = motornet_states
    ids = muscle_ids(model, "arm26")
    l0, lt = muscle_lengths(model, ids)
    np.testing.assert_allclose(l0, effector.muscle.l0_ce.numpy().ravel(), rtol=1e-6)
    theirs = (states["muscle"][:, 1, :] / effector.muscle.l0_ce[0]).numpy()
    for k, q in enumerate(POSES):
        _at(model, data, q)
        # the residual is the moment-arm fit integrated over the joint range (< 0.4 mm of path)
        np.testing.assert_allclose((data.actuator_length - lt) / l0, theirs[k], atol=5e-3)


def test_isometric_force_at_full_activation_is_f0_times_motornet_force_length(arm,
                                                                            motornet_states):
    model, data = arm
    effector, _ = motornet_states
    ids = muscle_ids(model, "arm26")
    l0, lt = muscle_lengths(model, ids)
    f0 = effector.muscle.max_iso_force.numpy().ravel()
    for q in POSES[1:4]:
        _at(model, data, q)
        data.act[:] = 1.0
        mujoco.mj_forward(model, data)
        length = (data.actuator_length - lt) / l0
        flce = np.clip(1 - ((length - 1) / 0.66) ** 2, 0.01, None)  # MotorNet, passive force 0
        np.testing.assert_allclose(-data.actuator_force, f0 * flce, atol=0.03 * f0.max())


@pytest.mark.parametrize("name, joint, direction", [
    ("pectoralis", 0, 1), ("brachioradialis", 1, 1),   # flexors increase the angle
    ("deltoid", 0, -1), ("tricepslat", 1, -1),         # extensors decrease it
])
def test_full_excitation_of_a_one_joint_muscle_turns_its_joint_its_way(arm, name, joint,
                                                                       direction):
    model, data = arm
    mujoco.mj_resetDataKeyframe(model, data, 0)
    start = data.qpos[joint]
    data.ctrl[model.actuator(name).id] = 1.0
    mujoco.mj_step(model, data, nstep=25)  # 50 ms
    assert direction * (data.qpos[joint] - start) > 0.01
