"""µSim on bodies given through config: a hand body, the task plane, the sampled workspace and its
centre, locked joints, an out-of-reach start, a constructed 7-hinge arm and MyoSuite's MyoArm."""

import re

import mujoco
import numpy as np
import pytest
import yaml

from motorloop.envs.musim import MuSimEnv
from motorloop.envs.musim_model import joint_couplings, load_model, solve_ik
from motorloop.envs.musim_targets import workspace_centre
from motorloop.errors import InputError
from tests.conftest import ROOT
from tests.envs.arm7_mjcf import arm7_xml

ARM26_REACH_M = 0.309 + 0.333  # upper arm + forearm


def circle(radius_mm=40.0, n=101):
    """One cycle on a circle, one sample per control step (mm)."""
    t = np.linspace(0.0, 2 * np.pi, n)
    return radius_mm * np.stack([np.cos(t), np.sin(t)], -1)


@pytest.fixture(scope="module")
def arm7(tmp_path_factory):
    path = tmp_path_factory.mktemp("arm7") / "arm7.xml"
    path.write_text(arm7_xml())
    return str(path)


# --- the workspace centre -----------------------------------------------------------------

def test_workspace_centre_of_a_planar_disc_is_its_centre():
    rng = np.random.default_rng(0)
    r, a = np.sqrt(rng.uniform(0, 1, 20000)), rng.uniform(-np.pi, np.pi, 20000)
    points = np.stack([2 + r * np.cos(a), 3 + r * np.sin(a), np.full(r.size, 0.5)], -1)
    np.testing.assert_allclose(workspace_centre(points, (0, 1)), [2, 3, 0.5], atol=0.06)


def test_workspace_centre_of_a_crescent_lies_inside_it_where_its_mean_does_not():
    # half an annulus 0.5 < r < 1: the mean of its points (r = 0.48) is unreachable
    rng = np.random.default_rng(1)
    r, a = np.sqrt(rng.uniform(0.25, 1, 20000)), rng.uniform(0, np.pi, 20000)
    points = np.stack([r * np.cos(a), r * np.sin(a), np.zeros(r.size)], -1)
    assert np.linalg.norm(points.mean(0)) < 0.5
    centre = workspace_centre(points, (0, 1))
    assert 0.65 < np.linalg.norm(centre[:2]) < 0.85 and centre[1] > 0.1


def test_workspace_centre_takes_the_plane_through_the_samples_median_off_axis():
    rng = np.random.default_rng(2)
    points = rng.uniform([-1, -1, 0], [1, 1, 4], (20000, 3))
    centre = workspace_centre(points, (0, 1))
    assert abs(centre[2] - 2.0) < 0.1 and np.abs(centre[:2]).max() < 0.25


# --- the hand, the plane, the centre ------------------------------------------------------

def test_body_named_hand_is_the_hand_with_no_site_of_that_name(arm7):
    env = MuSimEnv(circle(), model=arm7, kinematics_units="mm", centre="auto")
    assert env.model.site(env.hand_site).name == "motorloop_hand"
    env.reset(seed=0)
    np.testing.assert_allclose(env.data.site_xpos[env.hand_site], env.data.body("hand").xpos)


@pytest.mark.parametrize("axes", [(0, 1), (0, 2), (1, 2)])
def test_seven_hinge_arm_tracks_in_any_plane_around_the_auto_centre(arm7, axes):
    env = MuSimEnv(circle(), model=arm7, hand="hand", axes=axes, centre="auto", reward="musim")
    assert env.action_space.shape == (32,) and env.model.njnt == 7
    # every point of the circle around the auto centre is reachable (IK to 1 mm) ...
    for point in env.targets.positions[0][::10]:
        _, err = solve_ik(env.model, env.hand_site, point, axes, env._start_qpos[0])
        assert err < 1e-3
    # ... on the chosen plane: the untracked coordinate is constant along the path
    other = [a for a in range(3) if a not in axes]
    assert np.ptp(env.targets.positions[0][:, other]) == 0
    _, info = env.reset(seed=0)
    assert info["distance"] < 1e-3
    rng = np.random.default_rng(0)
    steps, truncated = 0, False
    while not truncated:
        obs, reward, _, truncated, info = env.step(rng.uniform(0, 1, 32).astype(np.float32))
        steps += 1
    assert steps == env.episode_steps(0) == 101 and np.isfinite(obs).all() and np.isfinite(reward)


def test_auto_centre_is_deterministic_for_a_seed(arm7):
    a = MuSimEnv(circle(), model=arm7, axes=(0, 2), centre="auto", workspace_samples=2048)
    b = MuSimEnv(circle(), model=arm7, axes=(0, 2), centre="auto", workspace_samples=2048)
    np.testing.assert_array_equal(a.targets.positions[0], b.targets.positions[0])


def test_episode_length_cap_and_kinematics_time_step_are_settings(arm7):
    # 101 samples 20 ms apart become 201 control steps of 10 ms, capped at 50
    env = MuSimEnv(circle(), model=arm7, centre="auto", kinematics_dt_ms=20.0,
                   max_episode_steps=50)
    assert env.targets.positions[0].shape[0] == 201 and env.episode_steps(0) == 50


def test_locked_joints_are_removed_and_muscles_keep_their_length_ranges(arm7):
    free = load_model(arm7)
    locked = load_model(arm7, locked_joints=["wrist_*", "pro_sup"])
    assert [locked.joint(i).name for i in range(locked.njnt)] == [
        "sh_abd", "sh_flex", "sh_rot", "elbow"]
    assert locked.nu == free.nu == 32
    np.testing.assert_array_equal(locked.actuator_lengthrange, free.actuator_lengthrange)


def test_lock_pattern_matching_no_joint_is_an_input_error(arm7):
    with pytest.raises(InputError, match="no joint matches 'finger_\\*'") as err:
        MuSimEnv(circle(), model=arm7, centre="auto", locked_joints=["finger_*"])
    assert err.value.field == "locked_joints" and err.value.source == arm7


def test_missing_hand_lists_the_sites_and_bodies(arm7):
    with pytest.raises(InputError, match="no site or body named palm; .* its bodies: thorax, "
                                         "humerus, ulna") as err:
        MuSimEnv(circle(), model=arm7, hand="palm")
    assert err.value.field == "hand"


# --- out of reach -------------------------------------------------------------------------

def test_out_of_reach_start_reports_the_nearest_distance_the_hand_reaches():
    with pytest.raises(InputError, match="mm from the nearest hand position of 16384 random "
                                         "joint poses") as err:
        MuSimEnv(circle(), centre=[0.0, 2.0], kinematics_source="k.nc", kinematics_field="hand_pos")
    assert (err.value.source, err.value.field) == ("k.nc", "hand_pos")
    start = np.array([0.04, 2.0])  # the circle's first point, centred at (0, 2)
    truth_mm = (np.linalg.norm(start) - ARM26_REACH_M) * 1000  # the arm can point straight up
    reported = float(re.search(r"([\d.]+) mm from the nearest", str(err.value)).group(1))
    assert truth_mm - 0.1 <= reported <= truth_mm + 20


def test_start_that_the_home_solve_misses_is_found_from_the_sampled_poses():
    # the arm nearly straight (shoulder 0.097, elbow 0.045 rad): IK from the home pose stalls
    # against the elbow's 0 limit, some 0.6 m away
    q = np.array([0.097, 0.045])
    start = np.array([0.309 * np.cos(q[0]) + 0.333 * np.cos(q.sum()),
                      0.309 * np.sin(q[0]) + 0.333 * np.sin(q.sum()), 0.0])
    env = MuSimEnv(circle(), kinematics_units="mm")
    _, err = solve_ik(env.model, env.hand_site, start, (0, 1), env._home)
    assert err > 0.5
    centre = start[:2] - circle()[0] / 1000 + (circle().max(0) + circle().min(0)) / 2000
    env = MuSimEnv(circle(), centre=centre.tolist())
    _, info = env.reset(seed=0)
    np.testing.assert_allclose(env.targets.positions[0][0], start, atol=1e-9)
    assert info["distance"] < 1e-3


# --- MyoSuite's MyoArm from the installed myo-sim package ----------------------------------

def _profile_env(profile: str = "myoarm") -> dict:
    env = yaml.safe_load((ROOT / "config.yaml").read_text())["musim"]["env"]
    env.update(yaml.safe_load((ROOT / f"profiles/{profile}.yaml").read_text())["musim"]["env"])
    return {k: v for k, v in env.items() if k != "terminate_distance"}


def test_myoarm_loads_unchanged_from_the_installed_package():
    myo_sim = pytest.importorskip("myo_sim")
    theirs = myo_sim.load_spec("myoarm").compile()
    ours = load_model("myoarm")
    assert (ours.nq, ours.nu, ours.ntendon, ours.neq) == (theirs.nq, theirs.nu, theirs.ntendon,
                                                          theirs.neq) == (38, 63, 67, 11)
    assert ours.nbody == theirs.nbody + 1  # our target
    np.testing.assert_array_equal(ours.actuator_lengthrange, theirs.actuator_lengthrange)
    np.testing.assert_array_equal(ours.actuator_gainprm, theirs.actuator_gainprm)
    env = MuSimEnv(circle(), model="myoarm", hand="thirdmc_r", axes=(1, 2), centre="auto")
    assert env.action_space.shape == (63,)
    env.reset(seed=0)
    assert np.isfinite(env.step(np.full(63, 0.1, np.float32))[0]).all()


def test_myoarm_profile_builds_on_the_path_with_its_couplings_and_steps():
    pytest.importorskip("myo_sim")
    env = MuSimEnv(circle(), _profile_env(), task_values=[1.0])
    assert env.model.nq == 16 and len(env.muscle_names) == 63
    _, info = env.reset(seed=0)
    assert info["distance"] < 1e-3
    # the start pose honours MyoArm's shoulder-girdle equalities
    q = env.data.qpos
    for a1, a2, coef, ref1, ref2, _ in joint_couplings(env.model):
        x = q[a2] - ref2
        assert q[a1] - ref1 == pytest.approx(sum(c * x ** k for k, c in enumerate(coef)),
                                             abs=1e-9)
    assert env.data.efc_pos[env.data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY].size
    for _ in range(20):
        obs, reward, *_ = env.step(np.full(63, 0.05, np.float32))
    assert np.isfinite(obs).all() and np.isfinite(reward)


def test_missing_hand_on_myoarm_lists_a_few_of_its_1169_sites():
    pytest.importorskip("myo_sim")
    with pytest.raises(InputError, match=r"and 1157 more; its bodies: .* and \d+ more"):
        MuSimEnv(circle(), model="myoarm")


def test_paper_profile_runs_myoarm_with_the_myoarm_profile_body():
    # the body keys of profiles/paper.yaml are profiles/myoarm.yaml's, so the tested profile is
    # the body the paper profile trains on
    body = ("model", "hand", "locked_joints", "axes", "centre")
    paper, myoarm = (yaml.safe_load((ROOT / f"profiles/{p}.yaml").read_text())["musim"]["env"]
                     for p in ("paper", "myoarm"))
    assert {k: paper[k] for k in body} == {k: myoarm[k] for k in body}


def test_myoelbow_profile_builds_on_the_path_and_steps():
    pytest.importorskip("myo_sim")
    env = MuSimEnv(circle(), _profile_env("myoelbow"), task_values=[1.0])
    assert env.model.nq == 2 and len(env.muscle_names) == 6
    for point in env.targets.positions[0][::10]:  # the whole circle is within reach
        assert solve_ik(env.model, env.hand_site, point, (1, 2), env._start_qpos[0])[1] < 1e-3
    _, info = env.reset(seed=0)
    assert info["distance"] < 1e-3
    obs = env.step(np.full(6, 0.2, np.float32))[0]
    assert np.isfinite(obs).all()
