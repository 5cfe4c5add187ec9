"""Reaching tasks: grids, inverse kinematics, pairs, timing, catch trials, references."""

import numpy as np
import pytest

from motorloop.tasks.reaching import (
    WORKSPACE,
    Timing,
    cartesian_grid,
    center_out_conditions,
    double_reach_conditions,
    forward_kinematics,
    grid_conditions,
    in_workspace,
    inverse_kinematics,
    joint_grid,
    make_batch,
    ordered_pairs,
    random_conditions,
    random_points,
    rtt_conditions,
)


@pytest.mark.parametrize("dtheta, count", [(15, 25), (20, 15), (25, 8)])
def test_joint_grid_counts_match_the_paper(dtheta, count):
    q, xy = joint_grid(dtheta)
    assert len(q) == count
    assert in_workspace(xy).all()


@pytest.mark.parametrize("dtheta, count", [(15, 26), (20, 15), (25, 9)])
def test_joint_grid_over_the_papers_written_ranges(dtheta, count):
    q, _ = joint_grid(dtheta, shoulder_range_deg=(0, 140), elbow_range_deg=(0, 160))
    assert len(q) == count


def test_inverse_kinematics_inverts_forward_kinematics():
    rng = np.random.default_rng(0)
    q = np.column_stack([rng.uniform(0.1, 2.2, 50), rng.uniform(0.1, 2.6, 50)])
    back, ok = inverse_kinematics(forward_kinematics(q))
    assert ok.all()
    assert np.allclose(back, q, atol=1e-9)


def test_unreachable_points_are_flagged():
    _, ok = inverse_kinematics(np.array([[0.0, 0.7], [0.0, 0.001], [0.05, 0.35]]))
    assert ok.tolist() == [False, False, True]


def test_task_with_no_reachable_targets_is_a_value_error():
    with pytest.raises(ValueError, match="reachable"):
        cartesian_grid(0.05, workspace=(0.8, 1.0, 0.8, 1.0))
    with pytest.raises(ValueError, match="reachable"):
        random_points(10, np.random.default_rng(0), workspace=(0.8, 1.0, 0.8, 1.0))
    with pytest.raises(ValueError, match="workspace"):
        joint_grid(15, workspace=(0.8, 1.0, 0.8, 1.0))
    with pytest.raises(ValueError, match="outside"):
        center_out_conditions(radii=(0.5,))


def test_ordered_pairs_are_inside_the_distance_range():
    _, xy = joint_grid(15)
    i, j = ordered_pairs(xy, (0.05, 0.35))
    d = np.linalg.norm(xy[i] - xy[j], axis=1)
    assert (i != j).all() and (d > 0.05).all() and (d < 0.35).all()
    n_all = len(xy) * (len(xy) - 1)
    assert 0 < len(i) < n_all
    assert len(grid_conditions(15, speeds=(0.25, 0.4, 0.5))) == 3 * len(i)


def test_cartesian_grid_points_are_reachable_and_in_the_workspace():
    q, xy = cartesian_grid(0.05)
    assert np.allclose(forward_kinematics(q), xy)
    assert in_workspace(xy).all()


def test_min_jerk_targets_start_and_end_at_the_right_points():
    conds = grid_conditions(25)
    b = make_batch(conds, Timing(), np.random.default_rng(0))
    rows = np.arange(b.n_trials)
    go, end_move = b.go_step, b.move_end[:, 0]
    assert np.allclose(b.traj[rows, go - 1], b.start)              # at rest until GO
    assert np.allclose(b.traj[rows, end_move - 1], b.targets[:, 0])  # on target when it ends
    assert np.allclose(b.traj[rows, b.end_step - 1], b.targets[:, 0])
    assert np.allclose(b.vel[rows, go - 1], 0) and np.allclose(b.vel[rows, end_move - 1], 0, atol=1e-9)
    peak = np.abs(b.vel).max(axis=(1, 2))
    assert (peak > 0).all()


def test_reach_duration_is_distance_over_speed():
    conds = grid_conditions(25, speeds=(0.25,))
    dist = np.linalg.norm(conds.targets[:, 0] - conds.start, axis=1)
    assert np.allclose(conds.durations[:, 0], np.round(dist / 0.25 / 0.01) * 0.01)


def test_go_cue_and_delay_timing():
    conds = grid_conditions(25)
    b = make_batch(conds, Timing(target_on_s=(0.1, 0.3), delay_s=(0.3, 0.6)),
                   np.random.default_rng(1))
    assert ((b.target_on_step >= 10) & (b.target_on_step <= 30)).all()
    delay = b.go_step - b.target_on_step
    assert ((delay >= 30) & (delay <= 60)).all()
    normal = ~b.catch
    rows = np.arange(b.n_trials)[normal]
    hold = b.task_input[..., 3]
    assert (hold[rows, b.go_step[normal] - 1] == 1).all() and (hold[rows, b.go_step[normal]] == 0).all()
    vigor = b.task_input[..., 2]
    assert (vigor[rows, b.go_step[normal] - 1] == 0).all()
    assert np.allclose(vigor[rows, b.go_step[normal]], conds.vigor[b.condition[normal]])
    shown = b.task_input[..., :2]
    assert np.allclose(shown[rows, b.target_on_step[normal] - 1], b.start[normal])
    assert np.allclose(shown[rows, b.target_on_step[normal]], b.shown[normal, 0])


def test_catch_trials_have_no_go_and_the_target_is_the_start():
    conds = grid_conditions(25)
    b = make_batch(conds, Timing(), np.random.default_rng(2), catch_fraction=0.1)
    assert b.catch.sum() == round(0.1 * b.n_trials)
    c = b.catch
    assert (b.task_input[c][..., 3] == 1).all() and (b.task_input[c][..., 2] == 0).all()
    assert np.allclose(b.targets[c, 0], b.start[c])
    assert np.allclose(b.traj[c], b.start[c][:, None]) and np.allclose(b.vel[c], 0)
    assert np.allclose(b.goal[c], b.start[c][:, None])


def test_center_out_has_8_targets_45_degrees_apart_at_the_radius():
    conds = center_out_conditions(radii=(0.12,))
    assert len(conds) == 8
    d = conds.targets[:, 0] - conds.start
    assert np.allclose(np.linalg.norm(d, axis=1), 0.12)
    angles = np.rad2deg(np.arctan2(d[:, 1], d[:, 0])) % 360
    assert np.allclose(np.sort(angles), np.arange(0, 360, 45))
    multi = center_out_conditions(((56.6, 107.35), (47.3, 111.0), (38.0, 113.3), (30.0, 114.0)),
                                  radii=(0.08, 0.10, 0.12))
    assert len(multi) == 4 * 3 * 8


def test_rtt_consecutive_targets_are_5_to_15_cm_apart():
    conds = rtt_conditions(40, np.random.default_rng(0))
    way = np.concatenate([conds.start[:, None], conds.targets], axis=1)
    d = np.linalg.norm(np.diff(way, axis=1), axis=-1)
    assert conds.targets.shape == (40, 3, 2)
    assert ((d > 0.05) & (d < 0.15)).all()
    assert in_workspace(conds.targets).all()


def test_rtt_shows_the_next_target_when_the_previous_reach_ends():
    conds = rtt_conditions(5, np.random.default_rng(1))
    b = make_batch(conds, Timing(target_on_s=(0.1, 0.1), delay_s=(0.0, 0.0)),
                   np.random.default_rng(0))
    for r in range(5):
        for k in range(3):
            s = b.move_start[r, k]
            assert np.allclose(b.task_input[r, s, :2], conds.targets[r, k])
            assert np.allclose(b.traj[r, b.move_end[r, k] - 1], conds.targets[r, k])


def test_double_reach_shows_both_targets_and_needs_6_inputs():
    conds = double_reach_conditions()
    assert len(conds) == 30 and conds.n_task_inputs == 6
    b = make_batch(conds, Timing(target_on_s=(0.1, 0.1), delay_s=(0.6, 0.6), gap_s=0.05),
                   np.random.default_rng(0))
    t = b.target_on_step[0]
    assert np.allclose(b.task_input[:, t, :4], conds.targets.reshape(30, 4))
    first_end = b.move_end[:, 0]
    assert np.allclose(b.traj[np.arange(30), first_end - 1], conds.targets[:, 0])
    assert (b.move_start[:, 1] - b.move_end[:, 0] == 5).all()


def test_random_conditions_are_reachable_and_in_range():
    conds = random_conditions(200, np.random.default_rng(3))
    d = np.linalg.norm(conds.targets[:, 0] - conds.start, axis=1)
    assert len(conds) == 200 and ((d > 0.05) & (d < 0.35)).all()
    assert in_workspace(conds.start).all() and in_workspace(conds.targets[:, 0]).all()
    assert np.allclose(forward_kinematics(conds.joint0), conds.start)


def test_default_workspace_is_the_papers():
    assert WORKSPACE == (-0.3, 0.3, 0.2, 0.5)
