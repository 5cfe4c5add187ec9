"""P2 µSim environment: a MuJoCo musculoskeletal model whose hand tracks recorded kinematics.

Any MJCF with muscle actuators works unchanged (P2 §3.5): :mod:`.musim_model` adds a mocap body (the
kinematic *target*) to the model, and the target follows a recorded hand path, scaled and centred in
the model's workspace (:mod:`.musim_targets`), one sample per control step. The action is the
excitation of every muscle actuator; the observation concatenates channels switched on by name
(§3.6, :mod:`.musim_obs`); the reward decays exponentially with the hand-target distance (§3.7,
w_d = 5) or takes the reference code's per-axis form; the whole observation can be delayed by a
whole number of control steps (Δt = 60 ms in the paper's delay experiment).

Timing convention (the reference code's): the observation after step t shows the target that step
t + 1 is scored on, so a scored action always saw its target; a step's reward compares the hand after
the step with that target.

Built-in models: ``arm26`` (``models/``), MotorNet's RigidTendonArm26 geometry and muscle set (the P1
arm), ``elbow2``, one joint and two muscles (the generality test), and MyoSuite's ``myoarm`` and
``myoelbow`` from the installed myo-sim package (:mod:`.musim_model`). The hand is a site or a body;
the task plane (``axes``) is any pair (or single, or triple) of world axes; the paths' centre can be
found from the workspace of random joint poses (``centre: auto``), which also tells how far an
unreachable path start is from the nearest point the hand reaches. Physics is stepped as
``mj_step2 .. mj_step1``, so the observation reads the new state's positions and velocities without
an extra ``mj_forward``: the cost of raw ``mj_step`` and exact.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import ClassVar

import gymnasium as gym
import mujoco
import numpy as np

from motorloop.envs.musim_model import (
    BUILTIN_MODELS,
    TARGET_NAME,
    find_site,
    limited_joints,
    load_model,
    model_source,
    muscle_ids,
    muscle_lengths,
    sample_poses,
    solve_ik,
)
from motorloop.envs.musim_obs import (
    CHANNELS,
    DEFAULT_CHANNELS,
    MuscleSet,
    Observer,
    selected_channels,
)
from motorloop.envs.musim_targets import TargetPaths, prepare_targets, workspace_centre
from motorloop.errors import InputError, dataclass_kwargs

__all__ = [
    "BUILTIN_MODELS",
    "CHANNELS",
    "DEFAULT_CHANNELS",
    "REWARDS",
    "MuSimConfig",
    "MuSimEnv",
    "TargetPaths",
    "delay_steps",
    "load_model",
    "prepare_targets",
    "reward_function",
]

REWARDS = ("exponential", "musim")
IK_TOLERANCE_M = 1e-3
# sampled poses whose hands are nearest to an unreached path start, tried as IK starts
IK_RESTARTS = 5


def delay_steps(delay_ms: float, control_dt_ms: float) -> int:
    """Sensory delay in control steps, Δ = round(delay_ms / control_dt_ms)."""
    if delay_ms < 0:
        raise ValueError(f"delay_ms must be >= 0, got {delay_ms}")
    return round(delay_ms / control_dt_ms)


def reward_function(kind: str = "exponential", w_d: float = 5.0, base: float = 1000.0,
                    scale: float = 1.0):
    """The reward as a function of the hand - target difference on the tracked axes (m).

    ``exponential`` (P2 §3.7): ``scale * exp(-w_d * |d|)`` with the Euclidean distance |d|; 1 at the
    target for scale 1. ``musim`` (the reference code, ``reward_function_specs.py``): ``scale *
    sum_axes base ** -|d_axis|``, the form that trained on cycling (base 1000; the code also
    multiplies by 5).
    """
    if kind not in REWARDS:
        raise ValueError(f"reward must be one of {REWARDS}, got {kind!r}")
    if not w_d > 0 or not base > 1 or not scale > 0:
        raise ValueError(f"need w_d > 0, reward_base > 1, reward_scale > 0; got {w_d}, {base}, "
                         f"{scale}")
    if kind == "exponential":
        return lambda diff: scale * math.exp(-w_d * math.hypot(*diff))
    log_base = math.log(base)
    return lambda diff: scale * sum(math.exp(-log_base * abs(x)) for x in diff)


@dataclass(frozen=True)
class MuSimConfig:
    """Parameters of :class:`MuSimEnv` (one ``musim.env`` config block; see its docstring)."""

    model: str = "arm26"
    hand: str | tuple = ("hand", "fingertip")
    locked_joints: tuple = ()
    timestep_ms: float | None = None
    frame_skip: int = 5
    channels: tuple | Mapping = DEFAULT_CHANNELS
    delay_ms: float = 0.0
    reward: str = "exponential"
    w_d: float = 5.0
    reward_base: float = 1000.0
    reward_scale: float = 1.0
    kinematics_units: str = "mm"
    kinematics_dt_ms: float | None = None
    scale: float = 1.0
    centre: tuple | str | None = None
    axes: tuple = (0, 1)
    workspace_samples: int = 16384
    workspace_seed: int = 0
    n_fixed_steps: int = 0
    max_episode_steps: int | None = None
    terminate_distance: float | None = None
    termination_penalty: float = 0.0
    reset_pose: str = "on_path"
    init_qpos_noise: float = 0.0

    @classmethod
    def from_mapping(cls, block: Mapping | None, source="config", prefix="musim.env"):
        """Build from a config block; an unknown key is an :class:`InputError` naming it."""
        return cls(**dataclass_kwargs(block, cls, source, prefix))

    def replace(self, **changes) -> MuSimConfig:
        return MuSimConfig.from_mapping({**asdict(self), **changes})


def _check_config(cfg: MuSimConfig) -> None:
    if int(cfg.frame_skip) != cfg.frame_skip or cfg.frame_skip < 1:
        raise ValueError(f"frame_skip must be a whole number >= 1, got {cfg.frame_skip}")
    if cfg.timestep_ms is not None and not cfg.timestep_ms > 0:
        raise ValueError(f"timestep_ms must be > 0, got {cfg.timestep_ms}")
    if cfg.reset_pose not in ("on_path", "home"):
        raise ValueError(f"reset_pose must be 'on_path' or 'home', got {cfg.reset_pose!r}")
    if cfg.n_fixed_steps < 0 or cfg.init_qpos_noise < 0:
        raise ValueError("n_fixed_steps and init_qpos_noise must be >= 0")
    if cfg.max_episode_steps is not None and cfg.max_episode_steps < 1:
        raise ValueError(f"max_episode_steps must be >= 1, got {cfg.max_episode_steps}")
    if cfg.terminate_distance is not None and not cfg.terminate_distance > 0:
        raise ValueError(f"terminate_distance must be > 0, got {cfg.terminate_distance}")
    if isinstance(cfg.centre, str) and cfg.centre != "auto":
        raise ValueError(f"centre must be 'auto', null or coordinates, got {cfg.centre!r}")
    if int(cfg.workspace_samples) != cfg.workspace_samples or cfg.workspace_samples < 16:
        raise ValueError(f"workspace_samples must be a whole number >= 16, got "
                         f"{cfg.workspace_samples}")
    if isinstance(cfg.locked_joints, str):
        raise ValueError(f"locked_joints must be a list of joint names or patterns, got "
                         f"{cfg.locked_joints!r}")


class MuSimEnv(gym.Env):
    """µSim tracking environment on any MJCF with muscle actuators (Gymnasium API).

    Parameters
    ----------
    kinematics : array (condition, time, axis), array (time, axis) or list of (time, axis) arrays
        Recorded hand positions, one path per condition (e.g. ``hand_pos`` of a sessions artifact).
    config : MuSimConfig, mapping or None
        The ``musim.env`` block; keyword ``overrides`` replace single entries. Entries:

        model : built-in name (:data:`BUILTIN_MODELS`) or path of an MJCF file.
        hand : name, or names tried in order, of the end effector: a site, or a body (its
            origin).
        locked_joints : joint names or fnmatch patterns of joints removed from the model (their
            bodies welded at the reference pose; the muscles keep their length ranges).
        timestep_ms : physics timestep; None keeps the model's (arm26: 2 ms).
        frame_skip : physics steps per control step (control dt = timestep * frame_skip).
        channels : observation channels, a list of names or a ``{name: bool}`` mapping
            (:data:`CHANNELS`); the observation concatenates them in :data:`CHANNELS` order.
        delay_ms : sensory delay; the observation is the one from round(delay_ms / control dt)
            steps earlier (the whole observation, as in the reference code).
        reward, w_d, reward_base, reward_scale : see :func:`reward_function`.
        kinematics_units, kinematics_dt_ms, scale, centre, axes : see :func:`prepare_targets`;
            ``kinematics_dt_ms`` None means one sample per control step; ``centre`` takes 3
            coordinates or one per tracked axis (the others: the home hand's); None: the hand
            position at the model's first keyframe (else at qpos0); ``auto``: the centre of the
            hand's sampled workspace in the task plane (:func:`workspace_centre`).
        workspace_samples, workspace_seed : number of random joint poses (within the joint
            limits, :func:`sample_poses`) and their seed, for ``centre: auto``, for IK restarts and
            for the reach in the error about a path that starts out of reach.
        n_fixed_steps : steps the target holds the path's first point before moving.
        max_episode_steps : cap on the episode length (None: the path length + n_fixed_steps).
        terminate_distance : end the episode when the hand is farther than this (m) from the
            target (None: never); ``termination_penalty`` is added to that step's reward.
        reset_pose : ``on_path`` (default; hand on the path's first point by inverse kinematics)
            or ``home`` (first keyframe, else qpos0).
        init_qpos_noise : sd (rad or m) of Gaussian noise on the limited hinge/slide joints at reset.
    task_values : array (condition,) or (condition, k), optional
        The task scalar(s) of each condition; required by the ``task`` channel.
    kinematics_source, kinematics_field : str
        Names used in error messages about the kinematics (file, variable).

    Notes
    -----
    ``reset(options={"condition": c})`` picks a condition; otherwise it is drawn from the seeded
    generator. ``info`` carries ``condition``, ``distance`` (m), ``target`` and ``state`` (the
    observation without the delay). ``delay_steps`` is the delay in control steps, at most
    ``max_delay_steps`` (the configured one); :meth:`set_delay_steps` changes it.
    """

    metadata: ClassVar[dict] = {"render_modes": []}

    def __init__(self, kinematics, config: MuSimConfig | Mapping | None = None, *,
                 task_values=None, kinematics_source="kinematics",
                 kinematics_field="hand_pos", **overrides):
        super().__init__()
        cfg = config if isinstance(config, MuSimConfig) else MuSimConfig.from_mapping(config)
        cfg = cfg.replace(**overrides) if overrides else cfg
        _check_config(cfg)
        self.config = cfg
        self.source = model_source(cfg.model)
        self.model = load_model(cfg.model, cfg.hand, cfg.locked_joints)
        if cfg.timestep_ms is not None:
            self.model.opt.timestep = cfg.timestep_ms / 1000.0
        self.data = mujoco.MjData(self.model)
        self.frame_skip = int(cfg.frame_skip)
        self.control_dt = self.model.opt.timestep * self.frame_skip
        self._split_step = self.model.opt.integrator != mujoco.mjtIntegrator.mjINT_RK4
        self._setup_muscles()
        self.hand_site = find_site(self.model, cfg.hand, self.source)
        self._target_mocap = self.model.body(TARGET_NAME).mocapid[0]
        self._home = self._home_qpos()
        self._sampled = None
        self.targets = self._prepare_targets(kinematics, kinematics_source, kinematics_field)
        self._task = self._task_table(task_values)
        self._reward = reward_function(cfg.reward, cfg.w_d, cfg.reward_base, cfg.reward_scale)
        self._episodes = self._episode_tables()
        self._start_qpos = self._start_poses(kinematics_source, kinematics_field)
        # the configured delay sizes the observation ring; set_delay_steps may shorten it
        self.max_delay_steps = delay_steps(cfg.delay_ms, self.control_dt * 1000.0)
        self.delay_steps = self.max_delay_steps
        self._setup_observation()
        self._condition, self._t, self._steps = 0, 0, 0
        self._set_target(0)

    # --- construction -------------------------------------------------------------------------

    def _setup_muscles(self) -> None:
        m = self.model
        ids = muscle_ids(m, self.source)
        l0, lt = muscle_lengths(m, ids)
        self.muscles = MuscleSet(ids, m.actuator_actadr[ids] + m.actuator_actnum[ids] - 1, l0, lt)
        self.muscle_names = tuple(m.actuator(i).name for i in ids)
        limited = m.actuator_ctrllimited[ids].astype(bool)
        # An excitation is in [0, 1] unless the model limits it otherwise.
        lo = np.where(limited, m.actuator_ctrlrange[ids, 0], 0.0)
        hi = np.where(limited, m.actuator_ctrlrange[ids, 1], 1.0)
        self.action_space = gym.spaces.Box(lo.astype(np.float32), hi.astype(np.float32))
        self._ctrl_lo, self._ctrl_hi = lo, hi
        # MuJoCo clamps limited controls itself; clip here only for unlimited ones.
        self._clip = not limited.all()
        first = int(ids[0])
        consecutive = np.array_equal(ids, np.arange(first, first + ids.size))
        # A view into MjData.ctrl, made once (attribute access builds a new array each time).
        self._ctrl = self.data.ctrl[first: first + ids.size] if consecutive else None

    def _home_qpos(self) -> np.ndarray:
        if self.model.nkey > 0:
            return self.model.key_qpos[0].copy()
        return self.model.qpos0.copy()

    def _hand_at(self, qpos: np.ndarray) -> np.ndarray:
        data = mujoco.MjData(self.model)
        data.qpos[:] = qpos
        mujoco.mj_kinematics(self.model, data)
        return data.site_xpos[self.hand_site].copy()

    def workspace(self) -> tuple[np.ndarray, np.ndarray]:
        """Random joint poses within the limits and the hand position of each: (n, nq), (n, 3).

        ``workspace_samples`` poses from ``workspace_seed`` (:func:`sample_poses`), drawn on first
        use and kept.
        """
        if self._sampled is None:
            cfg = self.config
            poses = sample_poses(self.model, self._home, int(cfg.workspace_samples),
                                 np.random.default_rng(cfg.workspace_seed))
            data = mujoco.MjData(self.model)
            hands = np.empty((poses.shape[0], 3))
            for k, qpos in enumerate(poses):
                data.qpos[:] = qpos
                mujoco.mj_kinematics(self.model, data)
                hands[k] = data.site_xpos[self.hand_site]
            self._sampled = (poses, hands)
        return self._sampled

    def _prepare_targets(self, kinematics, source, field) -> TargetPaths:
        cfg = self.config
        centre = self._hand_at(self._home)
        if isinstance(cfg.centre, str):  # "auto" (_check_config)
            centre = workspace_centre(self.workspace()[1], cfg.axes)
        elif cfg.centre is not None:
            given = np.asarray(cfg.centre, dtype=float)
            if given.ndim != 1 or given.size not in (len(cfg.axes), 3):
                raise ValueError(f"centre needs {len(cfg.axes)} or 3 coordinates, got "
                                 f"{given.tolist()}")
            # Two coordinates place the tracked axes; the others stay at the home hand's.
            centre[list(cfg.axes) if given.size != 3 else slice(None)] = given
        sample_dt = None if cfg.kinematics_dt_ms is None else cfg.kinematics_dt_ms / 1000.0
        return prepare_targets(kinematics, control_dt_s=self.control_dt, centre=centre,
                               units=cfg.kinematics_units, scale=cfg.scale, axes=cfg.axes,
                               sample_dt_s=sample_dt, source=source, field=field)

    def _task_table(self, task_values) -> np.ndarray | None:
        if task_values is None:
            return None
        table = np.asarray(task_values, dtype=float)
        table = table[:, None] if table.ndim == 1 else table
        if table.ndim != 2 or table.shape[0] != self.targets.n_conditions:
            raise ValueError(f"task_values needs one row per condition "
                             f"({self.targets.n_conditions}), got shape {np.shape(task_values)}")
        if not np.isfinite(table).all():
            raise ValueError("task_values contains NaN/inf")
        return table

    def _episode_tables(self) -> list[tuple[np.ndarray, np.ndarray]]:
        # The target holds the first point (at rest) for n_fixed_steps, then follows the path.
        n = self.config.n_fixed_steps
        tables = []
        for pos, vel in zip(self.targets.positions, self.targets.velocities):
            tables.append((np.concatenate([np.repeat(pos[:1], n, axis=0), pos]),
                           np.concatenate([np.zeros((n, 3)), vel])))
        return tables

    def _start_poses(self, source, field) -> list[np.ndarray]:
        if self.config.reset_pose == "home":
            return [self._home] * self.targets.n_conditions
        poses = []
        for c, pos in enumerate(self.targets.positions):
            qpos, err = solve_ik(self.model, self.hand_site, pos[0], self.targets.axes, self._home)
            if err > IK_TOLERANCE_M:
                qpos, err = self._reach(c, pos[0], qpos, err, source, field)
            poses.append(qpos)
        return poses

    def _reach(self, condition: int, start: np.ndarray, qpos: np.ndarray, err: float, source,
               field) -> tuple[np.ndarray, float]:
        """IK again from the sampled poses whose hands are nearest to ``start``; if none gets
        there, an InputError with the nearest distance the hand was found to reach.

        The solve from the home pose can stall at a joint limit or a singular pose far from a
        point that other poses reach; the sampled workspace both restarts it and says how far
        the point truly is.
        """
        axes = list(self.targets.axes)
        poses, hands = self.workspace()
        gaps = np.linalg.norm(hands[:, axes] - start[axes], axis=1)
        for k in np.argsort(gaps, kind="stable")[:IK_RESTARTS]:
            q, e = solve_ik(self.model, self.hand_site, start, self.targets.axes, poses[k])
            if e < err:
                qpos, err = q, e
        if err <= IK_TOLERANCE_M:
            return qpos, err
        nearest = min(err, float(gaps.min()))
        raise InputError(source, field, f"condition {condition}: the path starts at "
                         f"{np.round(start, 4).tolist()} m, {nearest * 1000:.1f} mm from the "
                         f"nearest hand position of {gaps.size} random joint poses "
                         f"(musim.env.workspace_samples); change musim.env.scale or "
                         f"musim.env.centre (auto: the middle of the workspace)")

    def _missing_channel(self, name: str) -> str | None:
        """Why the model or the inputs cannot supply a channel, or None."""
        m, ids = self.model, self.muscles.ids
        if name == "muscle_activation" and (m.actuator_actnum[ids] == 0).any():
            names = [self.muscle_names[i] for i in np.flatnonzero(m.actuator_actnum[ids] == 0)]
            return f"muscles without activation dynamics (dyntype none): {', '.join(names)}"
        if name in ("joint_angle", "joint_velocity") and m.nq == 0:
            return "the model has no joints"
        if name == "task" and self._task is None:
            return "no task_values were given"
        return None

    def _setup_observation(self) -> None:
        names = selected_channels(self.config.channels)
        for name in names:
            why = self._missing_channel(name)
            if why:
                raise InputError(self.source, f"channels.{name}", f"cannot observe: {why}")
        width = 0 if self._task is None else self._task.shape[1]
        self._observer = Observer(self.model, self.data, self.muscles, self.hand_site,
                                  self.targets.axes, names, width)
        self.channels, self.obs_slices = names, self._observer.slices
        size = self._observer.size
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (size,), np.float32)
        # Ring buffer of the last delay + 1 observations: the delayed one is read, not recomputed.
        self._ring = np.zeros((self.max_delay_steps + 1, size), np.float32)
        self._hand = self.data.site_xpos[self.hand_site]  # a view MuJoCo updates in place
        self._mocap = self.data.mocap_pos[self._target_mocap]

    # --- episode ------------------------------------------------------------------------------

    @property
    def n_conditions(self) -> int:
        return self.targets.n_conditions

    def episode_steps(self, condition: int) -> int:
        """Number of steps of an episode on ``condition``."""
        n = self._episodes[condition][0].shape[0]
        cap = self.config.max_episode_steps
        return n if cap is None else min(n, cap)

    def _set_target(self, index: int) -> None:
        pos, vel = self._episodes[self._condition]
        index = min(index, pos.shape[0] - 1)
        self._target_pos = pos[index]
        self._observer.target[:] = pos[index]
        self._observer.target_vel[:] = vel[index]
        self._mocap[:] = pos[index]

    def set_delay_steps(self, steps: int) -> None:
        """Delay the observation by ``steps`` control steps from the next step on, at most the
        configured delay (a training curriculum ramps the delay up to it)."""
        if not (isinstance(steps, (int, np.integer)) and 0 <= steps <= self.max_delay_steps):
            raise ValueError(f"delay steps must be an int in [0, {self.max_delay_steps}] (the "
                             f"configured delay_ms), got {steps!r}")
        self.delay_steps = int(steps)

    def _observe(self) -> np.ndarray:
        """Record this step's observation; return the one from ``delay_steps`` steps earlier."""
        n = self._ring.shape[0]
        self._observer.fill(self._ring[self._t % n])
        return self._ring[(self._t - self.delay_steps) % n].copy()

    def _info(self, distance: float) -> dict:
        # "state": this step's observation without the sensory delay (the delay experiment
        # asks how well the RNN represents it)
        return {"condition": self._condition, "distance": distance,
                "target": self._target_pos.copy(),
                "state": self._ring[self._t % self._ring.shape[0]].copy()}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode: the arm at rest at its start pose, the target on the path's start."""
        super().reset(seed=seed)
        options = options or {}
        c = options.get("condition")
        c = int(self.np_random.integers(self.n_conditions)) if c is None else int(c)
        if not 0 <= c < self.n_conditions:
            raise ValueError(f"condition must be in [0, {self.n_conditions}), got {c}")
        self._condition, self._t, self._steps = c, 0, self.episode_steps(c)
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = self._start_qpos[c]
        if self.config.init_qpos_noise > 0:
            adr, rng = limited_joints(self.model)
            noisy = self.data.qpos[adr] + self.config.init_qpos_noise * \
                self.np_random.standard_normal(adr.size)
            self.data.qpos[adr] = np.clip(noisy, rng[:, 0], rng[:, 1])
        if self._task is not None:
            self._observer.task[:] = self._task[c]
        self._set_target(0)
        mujoco.mj_forward(self.model, self.data)
        self._observe()
        self._ring[:] = self._ring[0]  # before any step, a delayed channel reports the start
        ax = list(self.targets.axes)
        distance = float(np.linalg.norm(self._hand[ax] - self._target_pos[ax]))
        return self._ring[0].copy(), self._info(distance)

    def _physics(self, action) -> None:
        if self._ctrl is not None and not self._clip:
            self._ctrl[:] = action
        else:
            self.data.ctrl[self.muscles.ids] = np.clip(action, self._ctrl_lo, self._ctrl_hi)
        m, d = self.model, self.data
        if self._split_step:
            # mj_step1 of the previous call (or mj_forward at reset) already computed this state's
            # positions and velocities; mj_step2 finishes the step, and the closing mj_step1 leaves
            # the new state's kinematics for the observation and the reward.
            mujoco.mj_step2(m, d)
            if self.frame_skip > 1:
                mujoco.mj_step(m, d, nstep=self.frame_skip - 1)
            mujoco.mj_step1(m, d)
        else:  # RK4 cannot be split
            mujoco.mj_step(m, d, nstep=self.frame_skip)
            mujoco.mj_forward(m, d)

    def step(self, action):
        """Apply muscle excitations for one control step; return obs, reward, terminated, truncated,
        info."""
        scored = self._target_pos
        self._t += 1
        self._set_target(self._t)  # before mj_step1, so the mocap body is drawn where it is
        self._physics(action)
        hand = self._hand
        diff = [float(hand[a] - scored[a]) for a in self.targets.axes]
        reward = self._reward(diff)
        distance = math.hypot(*diff)
        cfg = self.config
        terminated = cfg.terminate_distance is not None and distance > cfg.terminate_distance
        if terminated:
            reward += cfg.termination_penalty
        truncated = self._t >= self._steps
        return self._observe(), reward, terminated, truncated, self._info(distance)
