"""P3 §2.6 lift: an elongated block with a movable centre of mass in FetchPickAndPlace.

The block of FetchPickAndPlace (a 5 cm cube) is stretched along the world x axis, and its inertial
frame gets an explicit offset along that axis, so the centre of mass can be moved at run time
through ``model.body_ipos`` without recompiling. The fingers close along y, so a grasp that is not
above the centre of mass lets gravity turn the block about the grasp axis: that rotation is the
*roll* (the tilt of the long axis out of the horizontal plane), the analogue of the roll of the
subjects' inverted-T object. Robot, gripper, actions and the 25-entry Fetch observation are those of
Gymnasium-Robotics 1.4.2 unchanged; the observation gets the signed roll appended.

Why the Gymnasium-Robotics route works on the project's mujoco 3.11.0: the model is compiled from
the package's own ``pick_and_place.xml`` through ``mujoco.MjSpec`` (includes, meshes and textures
resolve as in the package), and only the block is edited before compiling.
"""

from __future__ import annotations

import contextlib
import io
from dataclasses import dataclass

import mujoco
import numpy as np

from motorloop.validation import check_finite, check_integer, check_real

__all__ = [
    "ACTION_DIM",
    "OBS_DIM",
    "OBS_NAMES",
    "ROLL_INDEX",
    "BlockSpec",
    "LiftEnv",
]

# Gymnasium-Robotics 1.4.2 observation order (fetch_env.py), then our roll.
OBS_NAMES = (
    "grip_x", "grip_y", "grip_z",
    "object_x", "object_y", "object_z",
    "rel_x", "rel_y", "rel_z",
    "finger_r", "finger_l",
    "rot_x", "rot_y", "rot_z",
    "object_velp_x", "object_velp_y", "object_velp_z",
    "object_velr_x", "object_velr_y", "object_velr_z",
    "grip_velp_x", "grip_velp_y", "grip_velp_z",
    "finger_vel_r", "finger_vel_l",
    "roll",
)
OBS_DIM = len(OBS_NAMES)
ROLL_INDEX = OBS_NAMES.index("roll")
ACTION_DIM = 4  # dx, dy, dz of the gripper (x 5 cm) and finger displacement, each in [-1, 1]

_TABLE_TOP_Z = 0.4  # top surface of the table in pick_and_place.xml (centre 0.2, half-height 0.2)


def _fetch_base():
    # The package prints a notice about unrelated Adroit environments on import; keep logs clean.
    with contextlib.redirect_stderr(io.StringIO()):
        from gymnasium_robotics.envs.fetch.pick_and_place import MujocoFetchPickAndPlaceEnv
    return MujocoFetchPickAndPlaceEnv


@dataclass(frozen=True)
class BlockSpec:
    """Geometry and mass of the elongated block.

    Attributes
    ----------
    half_size : tuple of float
        Half-extents (x, y, z) in m; x is the long axis along which the centre of mass moves,
        y the axis the fingers close along (the Fetch fingers open to about 10 cm).
    mass : float
        Mass in kg (FetchPickAndPlace: 2).
    torsional_friction : float
        Torsional friction coefficient (m) of the block's contacts (FetchPickAndPlace: 0.005);
        it sets how fast a block held away from its centre of mass turns in the grasp.
    """

    half_size: tuple[float, float, float] = (0.12, 0.025, 0.025)
    mass: float = 2.0
    torsional_friction: float = 0.005

    def __post_init__(self):
        hs = tuple(float(v) for v in self.half_size)
        if len(hs) != 3 or not all(np.isfinite(v) and v > 0 for v in hs):
            raise ValueError("block half_size: expected three positive lengths, got "
                             f"{self.half_size}")
        if not hs[0] > max(hs[1], hs[2]):
            raise ValueError(f"block half_size: x (the long axis) must be the largest, got {hs}")
        if hs[1] > 0.045:
            raise ValueError(f"block half_size: y = {hs[1]} m does not fit between the fingers "
                             "(at most 0.045)")
        if not (np.isfinite(self.mass) and self.mass > 0):
            raise ValueError(f"block mass: expected a positive number of kg, got {self.mass}")
        if not (np.isfinite(self.torsional_friction) and self.torsional_friction >= 0):
            raise ValueError("block torsional_friction: expected a non-negative number, got "
                             f"{self.torsional_friction}")
        object.__setattr__(self, "half_size", hs)


def _make_env_class():
    base = _fetch_base()

    class _ElongatedPickAndPlace(base):
        """FetchPickAndPlace with the block replaced; object placement and goal for a lift."""

        def __init__(self, block: BlockSpec, obj_range: float, start_offset, lift_height: float):
            self._block = block
            self._obj_range = obj_range
            self._start_offset = np.asarray(start_offset, dtype=float)
            self._lift_height = lift_height
            super().__init__(reward_type="dense")

        def _initialize_simulation(self):
            spec = mujoco.MjSpec.from_file(self.fullpath)
            body, geom = spec.body("object0"), spec.geom("object0")
            hx, hy, hz = self._block.half_size
            m = self._block.mass
            geom.size = [hx, hy, hz]
            # The fingers' pads carry a torsional friction of 0.05 m (robot.xml), and a contact
            # takes the larger value of its two geoms: about the grasp axis the block could then
            # resist ~35 N m, and no centre-of-mass shift would roll it. Priority makes the
            # block's own friction (FetchPickAndPlace: 1, 0.005, 1e-4) govern its contacts, with
            # torsional friction on (condim 4), so a grasp 8 cm from the centre of mass rolls the
            # block by ~8 deg and a grasp above it by < 1 deg.
            geom.priority = 1
            geom.condim = 4
            geom.friction = [geom.friction[0], self._block.torsional_friction, geom.friction[2]]
            body.explicitinertial = True
            body.mass = m
            # A non-zero offset at compile time makes MuJoCo treat the inertial frame as displaced
            # (body_sameframe != 0/1, body_simple = 0); with the offset zero the compiler flags the
            # frames as identical and later writes to body_ipos are ignored by the physics.
            body.ipos = [1e-3, 0.0, 0.0]
            # Uniform box inertia about the centre of mass; moving the centre of mass keeps it
            # (a shifted weight inside a light shell).
            body.inertia = [m / 3 * (hy**2 + hz**2), m / 3 * (hx**2 + hz**2),
                            m / 3 * (hx**2 + hy**2)]
            self.model = spec.compile()
            self.data = mujoco.MjData(self.model)
            self._model_names = self._utils.MujocoModelNames(self.model)
            self.model.vis.global_.offwidth = self.width
            self.model.vis.global_.offheight = self.height
            self._env_setup(initial_qpos=self.initial_qpos)
            self.initial_time = self.data.time
            self.initial_qpos = np.copy(self.data.qpos)
            self.initial_qvel = np.copy(self.data.qvel)

        def _reset_sim(self):
            # As MujocoFetchEnv._reset_sim, but the block lies flat with its long axis along x,
            # within obj_range of (gripper start + start_offset) and without the 10 cm minimum
            # distance, so a trial is a short reach-grasp-lift.
            mujoco.mj_resetData(self.model, self.data)
            self.data.time = self.initial_time
            self.data.qpos[:] = self.initial_qpos
            self.data.qvel[:] = self.initial_qvel
            xy = self.initial_gripper_xpos[:2] + self._start_offset + self.np_random.uniform(
                -self._obj_range, self._obj_range, size=2)
            qpos = np.array([xy[0], xy[1], _TABLE_TOP_Z + self._block.half_size[2],
                             1.0, 0.0, 0.0, 0.0])
            self._utils.set_joint_qpos(self.model, self.data, "object0:joint", qpos)
            mujoco.mj_forward(self.model, self.data)
            return True

        def _sample_goal(self):
            goal = self._utils.get_site_xpos(self.model, self.data, "object0").copy()
            goal[2] += self._lift_height
            return goal

    return _ElongatedPickAndPlace


class LiftEnv:
    """Reach, grasp and lift an elongated block whose centre of mass can be moved between trials.

    Parameters
    ----------
    block : BlockSpec, optional
        Block geometry and mass.
    com_offset : float
        Centre of mass along the block's long axis, in m from its geometric centre.
    obj_range : float
        Half-width (m) of the square in which the block centre is placed, around the gripper's
        start position shifted by `start_offset`.
    start_offset : sequence of float
        (x, y) in m of that square's centre relative to the gripper's start. With the gripper
        starting above the midpoint of two grasp points, neither grasp is reached sooner.
    lift_height : float
        Height (m) above the resting position that the task asks for (the goal).
    success_height : float
        A trial lifts the block when its centre ends at least this high (m) above rest
        (P3 subjects: 5 cm).

    Attributes
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
        The simulation (one env step = ``n_substeps`` calls of ``mujoco.mj_step``).
    n_substeps : int
        Physics steps per env step (Fetch: 20 x 2 ms, 25 Hz control).
    """

    def __init__(self, block: BlockSpec | None = None, com_offset: float = 0.0,
                 obj_range: float = 0.05, start_offset=(0.0, 0.0), lift_height: float = 0.1,
                 success_height: float = 0.05):
        self.block = block if block is not None else BlockSpec()
        obj_range = check_real(obj_range, "obj_range", 0.0)
        if obj_range > 0.15:
            raise ValueError("obj_range: at most 0.15 m keeps the block on the table, got "
                             f"{obj_range}")
        self.lift_height = check_real(lift_height, "lift_height", 0.0)
        self.success_height = check_real(success_height, "success_height", 0.0)
        start = np.asarray(start_offset, dtype=float)
        if (start.shape != (2,) or not np.all(np.isfinite(start))
                or np.abs(start).max() + obj_range > 0.15):
            raise ValueError(f"start_offset: expected finite (x, y) with |x|, |y| + obj_range <= "
                             f"0.15 m, got {start_offset}")
        self._env = _make_env_class()(self.block, obj_range, start, self.lift_height)
        self.model, self.data = self._env.model, self._env.data
        self.n_substeps = int(self._env.n_substeps)
        self._body = self.model.body("object0").id
        self._site = self.model.site("object0").id
        self._rest_z = _TABLE_TOP_Z + self.block.half_size[2]
        self.set_com(com_offset)
        self._obs = None

    # -- centre of mass -------------------------------------------------------------------------
    @property
    def com_offset(self) -> float:
        """Centre of mass along the long axis (m from the geometric centre), read from the model."""
        return float(self.model.body_ipos[self._body, 0])

    def set_com(self, offset: float) -> None:
        """Move the centre of mass along the long axis (takes effect at once, also mid-trial).

        Parameters
        ----------
        offset : float
            Metres from the geometric centre; must lie strictly inside the block.
        """
        offset = check_real(offset, "com_offset")
        half = self.block.half_size[0]
        if abs(offset) >= half:
            raise ValueError(f"com_offset: {offset} m lies outside the block (|offset| must be "
                             f"< the half-length {half} m)")
        self.model.body_ipos[self._body] = [offset, 0.0, 0.0]

    # -- state ----------------------------------------------------------------------------------
    @property
    def roll(self) -> float:
        """Signed roll in rad: tilt of the block's long axis, positive when its +x end rises."""
        xmat = self.data.site_xmat[self._site]
        return float(np.arcsin(np.clip(xmat[6], -1.0, 1.0)))  # R[2, 0]: z component of the x axis

    @property
    def height(self) -> float:
        """Height (m) of the block centre above its resting position."""
        return float(self.data.site_xpos[self._site, 2] - self._rest_z)

    @property
    def target_z(self) -> float:
        """World height (m) of the block centre that the lift asks for (rest + ``lift_height``)."""
        return self._rest_z + self.lift_height

    @property
    def lifted(self) -> bool:
        """Whether the block is at least ``success_height`` above rest."""
        return self.height >= self.success_height

    def _observe(self, fetch_obs) -> np.ndarray:
        self._obs = np.append(fetch_obs["observation"], self.roll).astype(np.float64)
        return self._obs.copy()

    def reset(self, seed: int) -> np.ndarray:
        """Start a trial: arm at its start pose, block flat on the table at a seeded position.

        Parameters
        ----------
        seed : int
            Seeds the block position (the only random draw of the environment).

        Returns
        -------
        numpy.ndarray, shape (OBS_DIM,)
            The observation (see `OBS_NAMES`).
        """
        fetch_obs, _ = self._env.reset(seed=check_integer(seed, "seed", 0))
        return self._observe(fetch_obs)

    def step(self, action) -> np.ndarray:
        """Apply one action for ``n_substeps`` physics steps.

        Parameters
        ----------
        action : array-like, shape (4,)
            Gripper displacement (dx, dy, dz) and finger command; finite; clipped to [-1, 1] as
            in Gymnasium-Robotics.

        Returns
        -------
        numpy.ndarray, shape (OBS_DIM,)
        """
        if self._obs is None:
            raise ValueError("step called before reset")
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (ACTION_DIM,):
            raise ValueError(f"action: expected shape ({ACTION_DIM},), got {a.shape}")
        check_finite(a, "action")
        fetch_obs, *_ = self._env.step(np.clip(a, -1.0, 1.0))
        return self._observe(fetch_obs)

    def close(self) -> None:
        """Release the simulation."""
        self._env.close()
