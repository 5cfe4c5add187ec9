"""Reaching tasks of P1 §2.2: where the hand starts, where it must go, when, and along which path.

A task is built in two steps:

1. *Conditions* (:class:`Conditions`): per condition the initial joint angles, the start, the
   sequence of targets, the duration of each reach and the "motor vigor" input. Builders:
   :func:`grid_conditions` (joint-space grid, all ordered pairs x speeds), :func:`cartesian_grid_conditions`,
   :func:`random_conditions`, :func:`center_out_conditions`, :func:`rtt_conditions`,
   :func:`double_reach_conditions`.
2. *A batch* (:func:`make_batch`): trial timing (target onset, delay, GO, reach segments, hold),
   catch trials, the task-net inputs, the minimum-jerk position and velocity references and the
   loss windows, as arrays over (trial, time).

Time convention: rollout index ``k`` is the state after ``k + 1`` Euler steps, at time
``(k + 1) dt``; the task input at index ``k`` is what the network sees before that step. A reach
whose GO is at index ``g`` and that lasts ``n`` steps is supervised on indices ``[g, g + n)``; its
reference arrives at the target at index ``g + n - 1``.

Task-net input channels (Table 1): the shown target(s) (x, y; the start position before target
onset) then the two GO channels, motor vigor (the reach speed in m/s after GO, 0 before) and hold
(1 before GO, 0 after). Catch trials show the target but never the GO: their reference stays at
the start and so do their ``targets``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from motorloop.envs.arm import ArmGeometry
from motorloop.tasks.minjerk import min_jerk_per_trial

WORKSPACE = (-0.3, 0.3, 0.2, 0.5)  # x_min, x_max, y_min, y_max (m), shoulder at the origin
DEFAULT_GEOMETRY = ArmGeometry()  # MotorNet arm26 (checked against the effector in the tests)


# ---------------------------------------------------------------------------------------------
# kinematics


def forward_kinematics(joints, geometry: ArmGeometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """Fingertip position (..., 2) from shoulder and elbow angles (..., 2) in rad."""
    q = np.asarray(joints, dtype=float)
    q1, q12 = q[..., 0], q[..., 0] + q[..., 1]
    return np.stack([geometry.l1 * np.cos(q1) + geometry.l2 * np.cos(q12),
                     geometry.l1 * np.sin(q1) + geometry.l2 * np.sin(q12)], axis=-1)


def inverse_kinematics(xy, geometry: ArmGeometry = DEFAULT_GEOMETRY):
    """Joint angles for fingertip positions, elbow flexed (q2 >= 0) as in arm26.

    Returns
    -------
    joints : ndarray (..., 2)
        Angles in rad (NaN where the point is out of reach).
    reachable : ndarray of bool (...)
        The point is within the arm's length and the angles lie inside the joint limits.
    """
    p = np.asarray(xy, dtype=float)
    x, y = p[..., 0], p[..., 1]
    l1, l2 = geometry.l1, geometry.l2
    c2 = (x**2 + y**2 - l1**2 - l2**2) / (2 * l1 * l2)
    in_reach = np.abs(c2) <= 1.0
    q2 = np.arccos(np.clip(c2, -1.0, 1.0))
    q1 = np.arctan2(y, x) - np.arctan2(l2 * np.sin(q2), l1 + l2 * np.cos(q2))
    q1 = np.where(q1 < -np.pi / 2, q1 + 2 * np.pi, q1)  # angles of the upper half plane
    tol = 1e-9
    (s_lo, s_hi), (e_lo, e_hi) = geometry.shoulder_limits, geometry.elbow_limits
    reachable = (in_reach & (q1 >= s_lo - tol) & (q1 <= s_hi + tol)
                 & (q2 >= e_lo - tol) & (q2 <= e_hi + tol))
    joints = np.stack([q1, q2], axis=-1)
    joints[~in_reach] = np.nan
    return joints, reachable


def in_workspace(xy, workspace=WORKSPACE) -> np.ndarray:
    """Whether points (..., 2) lie inside the box x in [x_min, x_max], y in [y_min, y_max]."""
    p = np.asarray(xy, dtype=float)
    x_min, x_max, y_min, y_max = workspace
    return (p[..., 0] >= x_min) & (p[..., 0] <= x_max) & (p[..., 1] >= y_min) & (p[..., 1] <= y_max)


# ---------------------------------------------------------------------------------------------
# point sets


def joint_grid(dtheta_deg: float, shoulder_range_deg=(10.0, 120.0), elbow_range_deg=(20.0, 140.0),
               workspace=WORKSPACE, geometry: ArmGeometry = DEFAULT_GEOMETRY):
    """Joint-space grid points inside the workspace (P1 §2.2.2).

    Angles ``lo + i * dtheta`` up to ``hi`` (inclusive) for each joint; a point is kept when its
    fingertip lies in the workspace box. With the default ranges (those of the authors' code,
    RevuBu/Pretrained_RNN ``tasks/grid_reach.py: BasicTask.genJointset``)
    dtheta = 15, 20, 25 deg gives 25, 15 and 8 points; the ranges written in the paper
    (0-140 and 0-160 deg) give 26, 15 and 9.

    Returns
    -------
    joints : ndarray (n, 2), rad
    xy : ndarray (n, 2), m

    Raises
    ------
    ValueError
        If ``dtheta_deg`` is not positive or no point falls inside the workspace.
    """
    if not dtheta_deg > 0:
        raise ValueError(f"dtheta_deg must be > 0, got {dtheta_deg}")
    s = np.arange(shoulder_range_deg[0], shoulder_range_deg[1] + 1e-9, dtheta_deg)
    e = np.arange(elbow_range_deg[0], elbow_range_deg[1] + 1e-9, dtheta_deg)
    # elbow varies slowest, as in the authors' meshgrid (BasicTask.genJointset), so the point
    # order matches theirs
    q = np.deg2rad(np.stack(np.meshgrid(s, e), axis=-1).reshape(-1, 2))
    xy = forward_kinematics(q, geometry)
    keep = in_workspace(xy, workspace)
    if not keep.any():
        raise ValueError(f"joint grid with dtheta={dtheta_deg} deg has no point inside the "
                         f"workspace {workspace}")
    return q[keep], xy[keep]


def cartesian_grid(spacing_m: float, workspace=WORKSPACE, geometry: ArmGeometry = DEFAULT_GEOMETRY):
    """Cartesian grid points of the workspace that the arm can reach (inverse kinematics).

    Raises
    ------
    ValueError
        If ``spacing_m`` is not positive or no grid point is reachable.
    """
    if not spacing_m > 0:
        raise ValueError(f"spacing_m must be > 0, got {spacing_m}")
    x_min, x_max, y_min, y_max = workspace
    x = np.arange(x_min, x_max + 1e-9, spacing_m)
    y = np.arange(y_min, y_max + 1e-9, spacing_m)
    xy = np.stack(np.meshgrid(x, y), axis=-1).reshape(-1, 2)
    q, ok = inverse_kinematics(xy, geometry)
    if not ok.any():
        raise ValueError(f"no point of the {spacing_m} m Cartesian grid of {workspace} is "
                         "reachable by the arm")
    return q[ok], xy[ok]


def random_points(n: int, rng: np.random.Generator, workspace=WORKSPACE,
                  geometry: ArmGeometry = DEFAULT_GEOMETRY, max_tries: int = 100):
    """``n`` points drawn uniformly in the workspace box, unreachable draws rejected.

    Raises
    ------
    ValueError
        If no reachable point turns up in ``max_tries`` rounds of ``n`` draws.
    """
    if not (isinstance(n, (int, np.integer)) and n >= 1):
        raise ValueError(f"n must be an int >= 1, got {n!r}")
    x_min, x_max, y_min, y_max = workspace
    q_all, xy_all = [], []
    have = 0
    for _ in range(max_tries):
        xy = np.column_stack([rng.uniform(x_min, x_max, n), rng.uniform(y_min, y_max, n)])
        q, ok = inverse_kinematics(xy, geometry)
        q_all.append(q[ok])
        xy_all.append(xy[ok])
        have += int(ok.sum())
        if have >= n:
            return np.concatenate(q_all)[:n], np.concatenate(xy_all)[:n]
    raise ValueError(f"only {have} of {n} random points in {workspace} were reachable after "
                     f"{max_tries} rounds: is the workspace inside the arm's reach?")


def ordered_pairs(xy, distance_range=(0.05, 0.35)):
    """Index pairs (i, j), i != j, whose distance lies strictly inside ``distance_range`` (m).

    Raises
    ------
    ValueError
        If no pair qualifies.
    """
    p = np.asarray(xy, dtype=float)
    d = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=-1)
    i, j = np.nonzero((d > distance_range[0]) & (d < distance_range[1]))
    if i.size == 0:
        raise ValueError(f"no pair of the {len(p)} points is {distance_range[0]}-"
                         f"{distance_range[1]} m apart")
    return i, j


# ---------------------------------------------------------------------------------------------
# conditions


@dataclass(frozen=True)
class Conditions:
    """What each condition asks for, before any trial timing.

    Attributes
    ----------
    kind : {"single", "rtt", "double"}
        How targets are shown: one target; the current one of a sequence; two at once.
    joint0 : ndarray (C, 2)
        Initial shoulder and elbow angles (rad).
    start : ndarray (C, 2)
        Initial fingertip position (m).
    targets : ndarray (C, K, 2)
        The targets reached in order (K = 1 single reach, 3 RTT, 2 double reach).
    durations : ndarray (C, K)
        Duration of each reach (s).
    vigor : ndarray (C,)
        The motor-vigor input after GO (mean speed, m/s).
    labels : list of str
        A name per condition (the ``condition`` coordinate of evaluation artifacts).
    """

    kind: str
    joint0: np.ndarray
    start: np.ndarray
    targets: np.ndarray
    durations: np.ndarray
    vigor: np.ndarray
    labels: list = field(default_factory=list)

    def __post_init__(self):
        if self.kind not in ("single", "rtt", "double"):
            raise ValueError(f"kind must be single, rtt or double, got {self.kind!r}")
        c = self.joint0.shape[0]
        if c == 0:
            raise ValueError("a task needs at least one reachable condition, got none")
        if (self.start.shape != (c, 2) or self.targets.ndim != 3 or self.targets.shape[0] != c
                or self.durations.shape != self.targets.shape[:2] or self.vigor.shape != (c,)):
            raise ValueError("conditions arrays disagree in shape: joint0 "
                             f"{self.joint0.shape}, start {self.start.shape}, targets "
                             f"{self.targets.shape}, durations {self.durations.shape}, vigor "
                             f"{self.vigor.shape}")
        if not np.all(self.durations > 0):
            raise ValueError("every reach duration must be > 0 s")

    def __len__(self):
        return self.joint0.shape[0]

    @property
    def n_task_inputs(self) -> int:
        """Task-net input size: shown targets (2 or 4) + vigor + hold."""
        return (4 if self.kind == "double" else 2) + 2


def _reach_durations(distance, speed, dt):
    # a whole number of steps, at least one, so that the reference ends on the grid of steps
    return np.maximum(np.round(distance / speed / dt), 1) * dt


def _pairs_x_speeds(joints, xy, i, j, speeds, dt, prefix):
    speeds = np.asarray(speeds, dtype=float)
    if speeds.size == 0 or not np.all(speeds > 0):
        raise ValueError(f"speeds must be a non-empty list of positive m/s, got {speeds}")
    n = i.size
    si = np.tile(i, speeds.size)
    ti = np.tile(j, speeds.size)
    v = np.repeat(speeds, n)
    dist = np.linalg.norm(xy[ti] - xy[si], axis=-1)
    labels = [f"{prefix}{a}-{b}@{s:g}" for a, b, s in zip(si, ti, v)]
    return Conditions("single", joints[si], xy[si], xy[ti][:, None, :],
                      _reach_durations(dist, v, dt)[:, None], dist / _reach_durations(dist, v, dt),
                      labels)


def grid_conditions(dtheta_deg: float, speeds=(0.25, 0.4, 0.5), distance_range=(0.05, 0.35),
                    shoulder_range_deg=(10.0, 120.0), elbow_range_deg=(20.0, 140.0),
                    workspace=WORKSPACE, geometry: ArmGeometry = DEFAULT_GEOMETRY, dt: float = 0.01):
    """All ordered pairs of joint-grid points ``distance_range`` apart, at every speed.

    The SR training task of P1 (Table 2: the batch is all of these trials). A reach lasts
    distance / speed, rounded to whole steps.
    """
    q, xy = joint_grid(dtheta_deg, shoulder_range_deg, elbow_range_deg, workspace, geometry)
    i, j = ordered_pairs(xy, distance_range)
    return _pairs_x_speeds(q, xy, i, j, speeds, dt, "g")


def cartesian_grid_conditions(spacing_m: float, speeds=(0.25, 0.4, 0.5),
                              distance_range=(0.05, 0.35), workspace=WORKSPACE,
                              geometry: ArmGeometry = DEFAULT_GEOMETRY, dt: float = 0.01):
    """All ordered pairs of a Cartesian grid ``distance_range`` apart (generalisation test)."""
    q, xy = cartesian_grid(spacing_m, workspace, geometry)
    i, j = ordered_pairs(xy, distance_range)
    return _pairs_x_speeds(q, xy, i, j, speeds, dt, "c")


def random_conditions(n: int, rng: np.random.Generator, speeds=(0.25, 0.4, 0.5),
                      distance_range=(0.05, 0.35), workspace=WORKSPACE,
                      geometry: ArmGeometry = DEFAULT_GEOMETRY, dt: float = 0.01,
                      max_tries: int = 1000):
    """``n`` random start/target pairs ``distance_range`` apart; speeds cycle over ``speeds``.

    Raises
    ------
    ValueError
        If not enough qualifying pairs turn up in ``max_tries`` rounds.
    """
    if not (isinstance(n, (int, np.integer)) and n >= 1):
        raise ValueError(f"n must be an int >= 1, got {n!r}")
    speeds = np.asarray(speeds, dtype=float)
    if speeds.size == 0 or not np.all(speeds > 0):
        raise ValueError(f"speeds must be a non-empty list of positive m/s, got {speeds}")
    qs, starts, goals = [], [], []
    have = 0
    for _ in range(max_tries):
        q0, p0 = random_points(n, rng, workspace, geometry)
        _, p1 = random_points(n, rng, workspace, geometry)
        d = np.linalg.norm(p1 - p0, axis=-1)
        ok = (d > distance_range[0]) & (d < distance_range[1])
        qs.append(q0[ok]), starts.append(p0[ok]), goals.append(p1[ok])
        have += int(ok.sum())
        if have >= n:
            break
    else:
        raise ValueError(f"found only {have} of {n} random pairs {distance_range} m apart")
    q0, p0, p1 = (np.concatenate(a)[:n] for a in (qs, starts, goals))
    v = speeds[np.arange(n) % speeds.size]
    dist = np.linalg.norm(p1 - p0, axis=-1)
    dur = _reach_durations(dist, v, dt)
    return Conditions("single", q0, p0, p1[:, None, :], dur[:, None], dist / dur,
                      [f"r{k}@{s:g}" for k, s in enumerate(v)])


def _ring(centre_joint_deg, radius, n_directions, workspace, geometry):
    q0 = np.deg2rad(np.asarray(centre_joint_deg, dtype=float))
    centre = forward_kinematics(q0, geometry)
    angles = 2 * np.pi * np.arange(n_directions) / n_directions
    ring = centre + radius * np.column_stack([np.cos(angles), np.sin(angles)])
    _, ok = inverse_kinematics(ring, geometry)
    bad = ~(ok & in_workspace(ring, workspace))
    if bad.any():
        raise ValueError(f"centre {tuple(centre_joint_deg)} deg, radius {radius} m: "
                         f"{int(bad.sum())} of {n_directions} targets lie outside the workspace "
                         "or the arm's reach")
    return q0, centre, ring


def _rings(centres_joint_deg, radii, intervals_deg, reach_duration_s, workspace, geometry):
    """Yield (centre joints, centre, targets on the ring, radius) per configuration, checked."""
    if not reach_duration_s > 0:
        raise ValueError(f"reach_duration_s must be > 0, got {reach_duration_s}")
    for centre_deg in centres_joint_deg:
        for radius in radii:
            for interval in intervals_deg:
                n_dir = round(360.0 / interval)
                if n_dir < 2 or abs(n_dir * interval - 360.0) > 1e-6:
                    raise ValueError(f"angle interval {interval} deg must divide 360 into >= 2")
                yield (*_ring(centre_deg, radius, n_dir, workspace, geometry), radius)


def center_out_conditions(centres_joint_deg=((38.0, 113.3),), radii=(0.12,), n_directions=8,
                          reach_duration_s: float = 0.4, workspace=WORKSPACE,
                          geometry: ArmGeometry = DEFAULT_GEOMETRY):
    """Centre-out reaches: ``n_directions`` targets (45 deg apart for 8) on circles of ``radii``.

    CO Single is one centre and one radius; CO Multi 4 centres x 3 radii (P1 §2.2.3). The defaults
    (centre at shoulder 38 deg, elbow 113.3 deg; 0.12 m; 0.4 s reaches) are the authors' code's
    (RevuBu/Pretrained_RNN ``tasks/grid_reach.py: CenterOutTask.genReach``).
    A ``ValueError`` names the first target outside the workspace or the arm's reach.
    """
    rows = []
    rings = _rings(centres_joint_deg, radii, (360.0 / n_directions,), reach_duration_s,
                   workspace, geometry)
    for c, (q0, centre, ring, radius) in enumerate(rings):
        c_index = c // max(len(radii), 1)
        for k, target in enumerate(ring):
            rows.append((q0, centre, target, radius, f"co{c_index}_r{radius:g}_d{k}"))
    if not rows:
        raise ValueError("center-out needs at least one centre and one radius")
    q0, centre, target, radius, labels = zip(*rows)
    radius = np.asarray(radius)
    return Conditions("single", np.array(q0), np.array(centre), np.array(target)[:, None, :],
                      np.full((len(rows), 1), reach_duration_s), radius / reach_duration_s,
                      list(labels))


def rtt_conditions(n: int, rng: np.random.Generator, n_targets: int = 3,
                   distance_range=(0.05, 0.15), speed: float = 0.4, workspace=WORKSPACE,
                   geometry: ArmGeometry = DEFAULT_GEOMETRY, dt: float = 0.01, max_tries: int = 1000):
    """Random target touch: ``n`` sequences of ``n_targets`` reaches, each ``distance_range``
    from the previous position, inside the workspace and reachable.

    Raises
    ------
    ValueError
        If no valid next target turns up in ``max_tries`` draws.
    """
    if not (isinstance(n_targets, int) and n_targets >= 1):
        raise ValueError(f"n_targets must be an int >= 1, got {n_targets!r}")
    if not speed > 0:
        raise ValueError(f"speed must be > 0 m/s, got {speed}")
    q0, p0 = random_points(n, rng, workspace, geometry)
    targets = np.empty((n, n_targets, 2))
    previous = p0.copy()
    for k in range(n_targets):
        todo = np.arange(n)
        for _ in range(max_tries):
            _, cand = random_points(todo.size, rng, workspace, geometry)
            d = np.linalg.norm(cand - previous[todo], axis=-1)
            ok = (d > distance_range[0]) & (d < distance_range[1])
            targets[todo[ok], k] = cand[ok]
            todo = todo[~ok]
            if todo.size == 0:
                break
        else:
            raise ValueError(f"no target {distance_range} m from {todo.size} positions in "
                             f"{max_tries} draws")
        previous = targets[:, k]
    waypoints = np.concatenate([p0[:, None], targets], axis=1)
    dist = np.linalg.norm(np.diff(waypoints, axis=1), axis=-1)
    dur = _reach_durations(dist, speed, dt)
    return Conditions("rtt", q0, p0, targets, dur, np.full(n, float(speed)),
                      [f"rtt{k}" for k in range(n)])


def double_reach_conditions(centres_joint_deg=((38.0, 113.3),), radii=(0.12,),
                            angle_intervals_deg=(60.0,), reach_duration_s: float = 0.3,
                            workspace=WORKSPACE, geometry: ArmGeometry = DEFAULT_GEOMETRY):
    """Double reach: centre -> first target -> second target, both on a ring around the centre.

    For each configuration (centre, radius, angular interval) the ring holds ``360 / interval``
    targets and every ordered pair of distinct targets is a condition (6 targets: 30 pairs, the
    DR batch of Table 2). DR Multi takes several configurations (P1: 16). A ``ValueError`` names
    the first target outside the workspace or the arm's reach.
    """
    rows = []
    rings = _rings(centres_joint_deg, radii, angle_intervals_deg, reach_duration_s, workspace,
                   geometry)
    for n_config, (q0, centre, ring, _) in enumerate(rings):
        for a in range(len(ring)):
            for b in range(len(ring)):
                if a != b:
                    rows.append((q0, centre, ring[[a, b]], f"dr{n_config}_{a}-{b}"))
    if not rows:
        raise ValueError("double reach needs at least one centre, radius and interval")
    q0, centre, targets, labels = zip(*rows)
    targets = np.array(targets)
    centre = np.array(centre)
    waypoints = np.concatenate([centre[:, None], targets], axis=1)
    dist = np.linalg.norm(np.diff(waypoints, axis=1), axis=-1)
    return Conditions("double", np.array(q0), centre, targets,
                      np.full(dist.shape, reach_duration_s), dist.sum(1) / (2 * reach_duration_s),
                      list(labels))


def double_reach_turn_conditions(centre_joint_deg=(38.0, 113.3), radius: float = 0.08,
                                 n_directions: int = 8, separations_deg=(90.0, -90.0),
                                 reach_duration_s: float = 0.3, workspace=WORKSPACE,
                                 geometry: ArmGeometry = DEFAULT_GEOMETRY):
    """Double reaches of the recorded DR layout: a first reach of ``radius`` in each of
    ``n_directions`` directions, then a second of the same length turned by each separation.

    Conditions run separation-major (``s * n_directions + d``), the order of the built-in DR
    sessions' ``trial_type``, so model and recording pair up condition by condition.
    """
    if not (isinstance(n_directions, int) and n_directions >= 1):
        raise ValueError(f"n_directions must be an int >= 1, got {n_directions!r}")
    if not reach_duration_s > 0:
        raise ValueError(f"reach_duration_s must be > 0, got {reach_duration_s}")
    q0 = np.deg2rad(np.asarray(centre_joint_deg, dtype=float))
    centre = forward_kinematics(q0, geometry)
    first = 2 * np.pi * np.arange(n_directions) / n_directions
    seps = np.deg2rad(np.asarray(separations_deg, dtype=float))
    a1 = np.tile(first, seps.size)
    a2 = a1 + np.repeat(seps, n_directions)
    t1 = centre + radius * np.column_stack([np.cos(a1), np.sin(a1)])
    t2 = t1 + radius * np.column_stack([np.cos(a2), np.sin(a2)])
    targets = np.stack([t1, t2], axis=1)
    flat = targets.reshape(-1, 2)
    _, ok = inverse_kinematics(flat, geometry)
    if not np.all(ok & in_workspace(flat, workspace)):
        raise ValueError(f"centre {tuple(centre_joint_deg)} deg, radius {radius} m: some double-"
                         "reach targets lie outside the workspace or the arm's reach")
    c = a1.size
    labels = [f"drt_s{int(s)}_d{int(d)}" for s in range(seps.size) for d in range(n_directions)]
    return Conditions("double", np.repeat(q0[None], c, axis=0), np.repeat(centre[None], c, axis=0),
                      targets, np.full((c, 2), float(reach_duration_s)),
                      np.full(c, 2 * radius / (2 * reach_duration_s)), labels)


def concat_conditions(parts) -> Conditions:
    """One condition set from several of the same kind and number of targets."""
    parts = list(parts)
    kinds = {p.kind for p in parts}
    if len(kinds) != 1 or len({p.targets.shape[1] for p in parts}) != 1:
        raise ValueError("can only concatenate conditions of one kind and target count")
    return Conditions(parts[0].kind, *(np.concatenate([getattr(p, f) for p in parts])
                                       for f in ("joint0", "start", "targets", "durations",
                                                 "vigor")),
                      [label for p in parts for label in p.labels])


# ---------------------------------------------------------------------------------------------
# batches


@dataclass(frozen=True)
class Timing:
    """Trial timing in seconds (P1 §2.2.4, Table 2).

    ``target_on_s`` and ``delay_s`` are (low, high) ranges drawn uniformly per trial (equal ends
    give a fixed value); GO comes at target onset + delay. ``gap_s`` separates consecutive reaches
    of a sequence; ``hold_s`` is the hold after the last reach.
    """

    dt: float = 0.01
    target_on_s: tuple = (0.1, 0.3)
    delay_s: tuple = (0.3, 0.6)
    gap_s: float = 0.0
    hold_s: float = 0.1

    def __post_init__(self):
        if not self.dt > 0:
            raise ValueError(f"dt must be > 0, got {self.dt}")
        for name in ("target_on_s", "delay_s"):
            lo, hi = getattr(self, name)
            if not 0 <= lo <= hi:
                raise ValueError(f"{name} must be 0 <= low <= high, got {(lo, hi)}")
        if self.gap_s < 0 or self.hold_s < 0:
            raise ValueError("gap_s and hold_s must be >= 0")


@dataclass(frozen=True)
class ReachBatch:
    """A batch of trials as arrays over (trial, time); see the module docstring for the time axis.

    ``targets`` (B, K, 2) are where the hand must go (the start for catch trials), ``shown`` what
    the task net is shown. Masks (B, T) mark the loss windows: ``hold`` before GO, ``move`` the
    reach segments, ``post`` after each reach until the next one starts, ``valid`` the trial.
    ``goal`` (B, T, 2) is the target of the current reach (the start before GO).
    """

    joint0: np.ndarray
    start: np.ndarray
    targets: np.ndarray
    shown: np.ndarray
    task_input: np.ndarray
    traj: np.ndarray
    vel: np.ndarray
    goal: np.ndarray
    target_on_step: np.ndarray
    go_step: np.ndarray
    move_start: np.ndarray
    move_end: np.ndarray
    end_step: np.ndarray
    catch: np.ndarray
    valid: np.ndarray
    hold: np.ndarray
    move: np.ndarray
    post: np.ndarray
    condition: np.ndarray
    dt: float

    @property
    def n_trials(self) -> int:
        return self.joint0.shape[0]

    @property
    def n_steps(self) -> int:
        return self.task_input.shape[1]

    @property
    def time(self) -> np.ndarray:
        """Time (s) of each rollout index: ``(k + 1) dt``."""
        return self.dt * (np.arange(self.n_steps) + 1)


def _steps(seconds, dt):
    return np.round(np.asarray(seconds, dtype=float) / dt).astype(int)


def make_batch(conditions: Conditions, timing: Timing, rng: np.random.Generator, index=None,
               catch_fraction: float = 0.0, n_steps: int | None = None) -> ReachBatch:
    """Trials for the conditions ``index`` (all, in order, by default).

    Parameters
    ----------
    conditions : Conditions
    timing : Timing
    rng : numpy Generator
        Draws the target onsets, delays and which trials are catch trials.
    index : array_like of int, optional
        Conditions of the trials (repeats allowed).
    catch_fraction : float
        Fraction of trials without GO (rounded to a whole number of trials; P1: 0.1 for SR and CO).
    n_steps : int, optional
        Pad every trial to this length (default: the longest trial).

    Raises
    ------
    ValueError
        On an empty index, a fraction outside [0, 1] or an ``n_steps`` shorter than a trial.
    """
    if not 0 <= catch_fraction <= 1:
        raise ValueError(f"catch_fraction must be in [0, 1], got {catch_fraction}")
    idx = np.arange(len(conditions)) if index is None else np.asarray(index, dtype=int)
    if idx.ndim != 1 or idx.size == 0:
        raise ValueError("index must be a non-empty 1-d array of condition numbers")
    dt = timing.dt
    b = idx.size
    start = conditions.start[idx]
    shown = conditions.targets[idx]
    k_reach = shown.shape[1]
    steps = _steps(conditions.durations[idx], dt)                      # (B, K)
    target_on = _steps(rng.uniform(*timing.target_on_s, b), dt)
    go = target_on + _steps(rng.uniform(*timing.delay_s, b), dt)
    gap, hold_after = int(_steps(timing.gap_s, dt)), int(_steps(timing.hold_s, dt))
    move_start = np.empty((b, k_reach), dtype=int)
    move_start[:, 0] = go
    for k in range(1, k_reach):
        move_start[:, k] = move_start[:, k - 1] + steps[:, k - 1] + gap
    move_end = move_start + steps
    end = move_end[:, -1] + hold_after
    t_len = int(end.max()) if n_steps is None else int(n_steps)
    if t_len < end.max():
        raise ValueError(f"n_steps={n_steps} is shorter than the longest trial ({end.max()})")

    catch = np.zeros(b, dtype=bool)
    n_catch = round(catch_fraction * b)
    if n_catch:
        catch[rng.choice(b, n_catch, replace=False)] = True
    targets = np.where(catch[:, None, None], start[:, None, :], shown)

    k_idx = np.arange(t_len)[None, :]
    # reference: a sum of min-jerk displacements, each 0 before its onset and complete after it
    waypoints = np.concatenate([start[:, None, :], targets], axis=1)
    time = dt * (np.arange(t_len) + 1)
    traj = np.repeat(start[:, None, :], t_len, axis=1).astype(float)
    vel = np.zeros((b, t_len, 2))
    for k in range(k_reach):
        pos_k, vel_k = min_jerk_per_trial(waypoints[:, k], waypoints[:, k + 1], time,
                                          steps[:, k] * dt, move_start[:, k] * dt)
        traj += pos_k - waypoints[:, k, None, :]
        vel += vel_k
    valid = k_idx < end[:, None]
    hold = k_idx < go[:, None]
    move = np.zeros((b, t_len), dtype=bool)
    post = np.zeros((b, t_len), dtype=bool)
    goal = np.repeat(start[:, None, :], t_len, axis=1)
    for k in range(k_reach):
        move |= (k_idx >= move_start[:, k, None]) & (k_idx < move_end[:, k, None])
        until = move_start[:, k + 1, None] if k + 1 < k_reach else end[:, None]
        post |= (k_idx >= move_end[:, k, None]) & (k_idx < until)
        goal = np.where((k_idx >= move_start[:, k, None])[..., None], targets[:, k, None, :], goal)

    task_input = _task_inputs(conditions.kind, start, shown, conditions.vigor[idx], target_on, go,
                              move_start, catch, t_len)
    return ReachBatch(
        joint0=conditions.joint0[idx].astype(np.float32), start=start, targets=targets,
        shown=shown, task_input=task_input, traj=traj, vel=vel, goal=goal,
        target_on_step=target_on, go_step=go, move_start=move_start, move_end=move_end,
        end_step=end, catch=catch, valid=valid, hold=hold, move=move, post=post,
        condition=idx, dt=dt)


def _task_inputs(kind, start, shown, vigor, target_on, go, move_start, catch, t_len):
    b = start.shape[0]
    k_idx = np.arange(t_len)[None, :]
    visible = (k_idx >= target_on[:, None])[..., None]
    if kind == "double":
        first = np.where(visible, shown[:, None, 0], start[:, None])
        second = np.where(visible, shown[:, None, 1], start[:, None])
        shown_xy = np.concatenate([first, second], axis=-1)
    elif kind == "rtt":
        # the current target of the sequence: the next one appears as the previous is reached
        current = np.repeat(shown[:, None, 0], t_len, axis=1)
        for k in range(1, shown.shape[1]):
            current = np.where((k_idx >= move_start[:, k, None])[..., None], shown[:, None, k],
                               current)
        shown_xy = np.where(visible, current, start[:, None])
    else:
        shown_xy = np.where(visible, shown[:, None, 0], start[:, None])
    after_go = (k_idx >= go[:, None]) & ~catch[:, None]
    vig = np.where(after_go, vigor[:, None], 0.0)[..., None]
    hold = (~after_go).astype(float)[..., None]
    out = np.concatenate([shown_xy, vig, hold], axis=-1).astype(np.float32)
    assert out.shape == (b, t_len, shown_xy.shape[-1] + 2)
    return out
