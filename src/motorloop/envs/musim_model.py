"""MJCF loading for the µSim environment: any model with muscle actuators, plus a kinematic target.

The model is read with ``mujoco.MjSpec`` and a mocap body (site ``motorloop_target``) is added to its
world body, so a user's MJCF runs without edits. Helpers find the muscles (MuJoCo's muscle gain), their
optimal fibre and tendon lengths, the hand site, and a joint pose that puts the hand on a point.
"""

from __future__ import annotations

from collections.abc import Sequence
from importlib.resources import files
from pathlib import Path

import mujoco
import numpy as np

from motorloop.errors import InputError

__all__ = ["BUILTIN_MODELS", "TARGET_NAME", "find_site", "limited_joints", "load_model",
           "model_path", "muscle_ids", "muscle_lengths", "solve_ik"]

BUILTIN_MODELS = {"arm26": "arm26.xml", "elbow2": "elbow2.xml"}
TARGET_NAME = "motorloop_target"


def model_path(model: str | Path) -> Path:
    """Path of a built-in model name (``arm26``, ``elbow2``) or of a user MJCF file."""
    if str(model) in BUILTIN_MODELS:
        return Path(str(files("motorloop.envs") / "models" / BUILTIN_MODELS[str(model)]))
    path = Path(model)
    if not path.is_file():
        raise InputError(path, "model", f"no such MJCF file (built-in models: "
                         f"{', '.join(BUILTIN_MODELS)})")
    return path


def load_model(path: str | Path) -> mujoco.MjModel:
    """Compile an MJCF with a mocap target body (site ``motorloop_target``) added to its world."""
    path = model_path(path)
    try:
        spec = mujoco.MjSpec.from_file(str(path))
        # A mocap body is kinematic: it moves where it is put and exerts no force on the model.
        body = spec.worldbody.add_body(name=TARGET_NAME, mocap=True)
        body.add_site(name=TARGET_NAME, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.01, 0, 0],
                      rgba=[0.9, 0.1, 0.1, 0.6], group=2)
        return spec.compile()
    except ValueError as err:  # MuJoCo reports parse and compile errors as ValueError
        raise InputError(path, "mjcf", str(err).strip().replace("\n", " ")) from None


def muscle_ids(model: mujoco.MjModel, source) -> np.ndarray:
    """Ids of the actuators with MuJoCo's muscle gain (``<muscle>`` or ``<general gaintype=muscle>``)."""
    ids = np.flatnonzero(model.actuator_gaintype == mujoco.mjtGain.mjGAIN_MUSCLE)
    if ids.size == 0:
        raise InputError(source, "actuator", f"no muscle actuators (<muscle>, or <general "
                         f"gaintype='muscle'>) among the model's {model.nu} actuators")
    return ids


def muscle_lengths(model: mujoco.MjModel, ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Optimal fibre length L0 and tendon length LT of each muscle, as MuJoCo derives them.

    MuJoCo's muscle maps its operating range ``range`` (in L0) onto the actuator's ``lengthrange``:
    L0 = (lr1 - lr0) / (r1 - r0) and LT = lr0 - r0 L0.
    """
    lr = model.actuator_lengthrange[ids]
    r = model.actuator_gainprm[ids, :2]
    l0 = (lr[:, 1] - lr[:, 0]) / (r[:, 1] - r[:, 0])
    return l0, lr[:, 0] - r[:, 0] * l0


def find_site(model: mujoco.MjModel, names: str | Sequence[str], source) -> int:
    """Id of the first site in ``names`` that the model has."""
    names = (names,) if isinstance(names, str) else tuple(names)
    for name in names:
        sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)
        if sid >= 0:
            return sid
    have = [model.site(i).name for i in range(model.nsite) if model.site(i).name != TARGET_NAME]
    raise InputError(source, "site", f"no hand site named {' or '.join(names)}; the model's sites: "
                     f"{', '.join(have) or 'none'}")


def limited_joints(model: mujoco.MjModel):
    """qpos addresses and ranges of the limited hinge and slide joints (the ones IK must clip)."""
    scalar = (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE)
    j = [i for i in range(model.njnt) if model.jnt_type[i] in scalar and model.jnt_limited[i]]
    return model.jnt_qposadr[j], model.jnt_range[j]


def solve_ik(model: mujoco.MjModel, site: int, target: np.ndarray, axes: tuple,
             qpos0: np.ndarray, iterations: int = 200) -> tuple[np.ndarray, float]:
    """Joint angles that put ``site`` at ``target`` on ``axes``: damped least squares from qpos0.

    Returns the pose (within the joint limits) and the remaining distance (m).
    """
    data = mujoco.MjData(model)
    data.qpos[:] = qpos0
    adr, rng = limited_joints(model)
    jac = np.zeros((3, model.nv))
    ax = list(axes)
    err = np.inf
    for _ in range(iterations):
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        diff = (target - data.site_xpos[site])[ax]
        err = float(np.linalg.norm(diff))
        if err < 1e-7:
            break
        mujoco.mj_jacSite(model, data, jac, None, site)
        j = jac[ax]
        # Damped least squares keeps the step finite near singular poses (arm stretched out).
        dq = j.T @ np.linalg.solve(j @ j.T + 1e-4 * np.eye(len(ax)), diff)
        mujoco.mj_integratePos(model, data.qpos, dq, 1.0)
        data.qpos[adr] = np.clip(data.qpos[adr], rng[:, 0], rng[:, 1])
    return data.qpos.copy(), err
