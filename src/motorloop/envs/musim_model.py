"""MJCF loading for the µSim environment: any model with muscle actuators, plus a kinematic target.

The model is read with ``mujoco.MjSpec`` and a mocap body (site ``motorloop_target``) is added to its
world body, so a user's MJCF runs without edits. The end effector may be a site or a body (a body
gets a site of ``motorloop_hand`` at its origin); joints can be locked (deleted from the spec, so
their child bodies are welded at the joints' reference pose). Helpers find the muscles (MuJoCo's
muscle gain), their optimal fibre and tendon lengths, the hand site, random joint poses within the
limits (the sampled workspace) and a joint pose that puts the hand on a point.

Built-in models: ``arm26`` and ``elbow2`` (files beside this module) and the MyoSuite models of the
installed ``myo-sim`` package (``myoarm``: MyoArm, 38 joints and 63 muscles; ``myoelbow``: the
2-joint, 6-muscle MyoElbow), compiled from that package unchanged.
"""

from __future__ import annotations

import fnmatch
from collections.abc import Sequence
from importlib.resources import files
from pathlib import Path

import mujoco
import numpy as np

from motorloop.errors import InputError

__all__ = ["BUILTIN_MODELS", "HAND_SITE", "TARGET_NAME", "find_site", "joint_couplings",
           "limited_joints", "load_model", "model_source", "muscle_ids", "muscle_lengths",
           "sample_poses", "solve_ik"]

# name -> a file beside this module, or "myo_sim:<name>" for a model of the myo-sim package
BUILTIN_MODELS = {"arm26": "arm26.xml", "elbow2": "elbow2.xml",
                  "myoarm": "myo_sim:myoarm", "myoelbow": "myo_sim:myoelbow_2dof"}
TARGET_NAME = "motorloop_target"
HAND_SITE = "motorloop_hand"
_MYO_SIM = "myo_sim:"
_LISTED = 12  # names listed in an error message before "and N more"


def _listing(names: Sequence[str]) -> str:
    # MyoArm has 1169 sites: an error message lists the first few and counts the rest
    names = list(names)
    more = f" and {len(names) - _LISTED} more" if len(names) > _LISTED else ""
    return (", ".join(names[:_LISTED]) or "none") + more


def model_source(model: str | Path) -> str | Path:
    """Where a model comes from: the path of a built-in or user MJCF file, or ``myo_sim:<name>``
    for a model of the installed myo-sim package."""
    builtin = BUILTIN_MODELS.get(str(model))
    if builtin is not None:
        if builtin.startswith(_MYO_SIM):
            return builtin
        return Path(str(files("motorloop.envs") / "models" / builtin))
    path = Path(model)
    if not path.is_file():
        raise InputError(path, "model", f"no such MJCF file (built-in models: "
                         f"{', '.join(BUILTIN_MODELS)})")
    return path


def _read_spec(source: str | Path) -> mujoco.MjSpec:
    if isinstance(source, str) and source.startswith(_MYO_SIM):
        try:
            import myo_sim
        except ImportError:
            raise InputError(source, "model", "needs the myo-sim package (pip install "
                             "myo-sim, as pinned in requirements.txt)") from None
        return myo_sim.load_spec(source[len(_MYO_SIM):])
    return mujoco.MjSpec.from_file(str(source))


def _attach_hand(spec: mujoco.MjSpec, hand: Sequence[str]) -> None:
    """Put a site on the first of ``hand`` that names a body and not a site (none if a site
    comes first), so that the hand is always a site."""
    for name in hand:
        if spec.site(name) is not None:
            return
        body = spec.body(name)
        if body is not None:
            body.add_site(name=HAND_SITE, pos=[0, 0, 0], group=4)
            return


def _lock_joints(spec: mujoco.MjSpec, patterns: Sequence[str], source) -> None:
    """Delete the joints matched by ``patterns`` (fnmatch), keeping the muscles' length ranges.

    The length ranges are those of the model with every joint free: compiling without a joint
    would make a muscle that crosses only locked joints constant in length, and MuJoCo's
    length-range search would fail on it or rescale its force-length curve.
    """
    names = [j.name for j in spec.joints]
    for pattern in patterns:
        if not fnmatch.filter(names, pattern):
            raise InputError(source, "locked_joints", f"no joint matches {pattern!r}; the "
                             f"model's joints: {_listing(names)}")
    free = spec.compile()
    for actuator, lengthrange in zip(spec.actuators, free.actuator_lengthrange):
        actuator.lengthrange = lengthrange
    for joint in [j for j in spec.joints if any(fnmatch.fnmatchcase(j.name, p) for p in patterns)]:
        spec.delete(joint)


def load_model(model: str | Path, hand: str | Sequence[str] = (),
               locked_joints: Sequence[str] = ()) -> mujoco.MjModel:
    """Compile a model with a mocap target body (site ``motorloop_target``) added to its world.

    Parameters
    ----------
    model : str or Path
        A built-in name (:data:`BUILTIN_MODELS`) or the path of an MJCF file.
    hand : str or sequence of str
        End-effector names tried in order; the first that names a body rather than a site gets a
        site ``motorloop_hand`` at the body's origin (:func:`find_site` returns it).
    locked_joints : sequence of str
        Joint names or fnmatch patterns (``mcp*``) of joints to remove: their child bodies stay
        welded at the joint's reference angle (0 unless the MJCF sets ``ref``).

    Raises
    ------
    InputError
        A file MuJoCo cannot read or compile, or a lock pattern that matches no joint.
    """
    source = model_source(model)
    hand = (hand,) if isinstance(hand, str) else tuple(hand)
    try:
        spec = _read_spec(source)
        if locked_joints:
            _lock_joints(spec, locked_joints, source)
        _attach_hand(spec, hand)
        # A mocap body is kinematic: it moves where it is put and exerts no force on the model.
        body = spec.worldbody.add_body(name=TARGET_NAME, mocap=True)
        body.add_site(name=TARGET_NAME, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.01, 0, 0],
                      rgba=[0.9, 0.1, 0.1, 0.6], group=2)
        return spec.compile()
    except ValueError as err:  # MuJoCo reports parse and compile errors as ValueError
        if isinstance(err, InputError):
            raise
        raise InputError(source, "mjcf", str(err).strip().replace("\n", " ")) from None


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
    """Id of the hand: the first of ``names`` that is a site, or that is a body (its
    ``motorloop_hand`` site, which :func:`load_model` put there).

    Raises
    ------
    InputError
        Field ``hand``: no site or body of those names; the message lists the model's.
    """
    names = (names,) if isinstance(names, str) else tuple(names)
    for name in names:
        sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)
        if sid >= 0:
            return sid
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        hand = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, HAND_SITE)
        if bid >= 0 and hand >= 0 and model.site_bodyid[hand] == bid:
            return hand
    sites = [model.site(i).name for i in range(model.nsite)
             if model.site(i).name not in (TARGET_NAME, HAND_SITE)]
    bodies = [model.body(i).name for i in range(1, model.nbody) if model.body(i).name != TARGET_NAME]
    raise InputError(source, "hand", f"no site or body named {' or '.join(names)}; the model's "
                     f"sites: {_listing(sites)}; its bodies: {_listing(bodies)}")


def limited_joints(model: mujoco.MjModel):
    """qpos addresses and ranges of the limited hinge and slide joints (the ones IK must clip)."""
    scalar = (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE)
    j = [i for i in range(model.njnt) if model.jnt_type[i] in scalar and model.jnt_limited[i]]
    return model.jnt_qposadr[j], model.jnt_range[j]


def joint_couplings(model: mujoco.MjModel) -> list[tuple]:
    """The model's active joint equalities: (qpos address of the driven joint, of the driving
    joint or -1, polynomial coefficients, reference angle of each, dof address of the driven
    joint).

    MuJoCo's joint equality holds ``q1 - ref1 = c0 + c1 (q2 - ref2) + ... + c4 (q2 - ref2)^4``
    (``q1 - ref1 = c0`` without a second joint); MyoArm couples its shoulder-girdle joints to
    the shoulder elevation this way.
    """
    couplings = []
    for e in range(model.neq):
        if model.eq_type[e] != mujoco.mjtEq.mjEQ_JOINT or not model.eq_active0[e]:
            continue
        j1, j2 = int(model.eq_obj1id[e]), int(model.eq_obj2id[e])
        a1 = int(model.jnt_qposadr[j1])
        a2 = int(model.jnt_qposadr[j2]) if j2 >= 0 else -1
        ref2 = float(model.qpos0[a2]) if j2 >= 0 else 0.0
        couplings.append((a1, a2, model.eq_data[e, :5].copy(), float(model.qpos0[a1]), ref2,
                          int(model.jnt_dofadr[j1])))
    return couplings


def _couple(qpos: np.ndarray, couplings) -> None:
    # The driven joints follow their drivers, so that a pose satisfies the model's joint
    # equalities instead of waiting for the solver to pull it there (qpos: (..., nq)).
    for a1, a2, coef, ref1, ref2, _ in couplings:
        x = qpos[..., a2] - ref2 if a2 >= 0 else 0.0
        qpos[..., a1] = ref1 + sum(c * x ** k for k, c in enumerate(coef))


def sample_poses(model: mujoco.MjModel, qpos0: np.ndarray, n: int,
                 rng: np.random.Generator) -> np.ndarray:
    """``n`` random joint poses (n, nq): every limited hinge and slide joint uniform within its
    range, every unlimited hinge uniform on (-pi, pi], other joints (free, ball) at ``qpos0``;
    the joints that joint equalities drive follow their drivers (:func:`joint_couplings`)."""
    poses = np.tile(np.asarray(qpos0, dtype=float), (n, 1))
    adr, rng_lim = limited_joints(model)
    poses[:, adr] = rng.uniform(rng_lim[:, 0], rng_lim[:, 1], (n, adr.size))
    free_hinges = [model.jnt_qposadr[j] for j in range(model.njnt)
                   if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE and not model.jnt_limited[j]]
    poses[:, free_hinges] = rng.uniform(-np.pi, np.pi, (n, len(free_hinges)))
    _couple(poses, joint_couplings(model))
    return poses


def solve_ik(model: mujoco.MjModel, site: int, target: np.ndarray, axes: tuple,
             qpos0: np.ndarray, iterations: int = 200) -> tuple[np.ndarray, float]:
    """Joint angles that put ``site`` at ``target`` on ``axes``: damped least squares from qpos0.

    Joints that a joint equality drives are not moved by the solve: they follow their drivers
    after every step (:func:`joint_couplings`).

    Returns the pose (within the joint limits) and the remaining distance (m).
    """
    data = mujoco.MjData(model)
    data.qpos[:] = qpos0
    adr, rng = limited_joints(model)
    couplings = joint_couplings(model)
    driven = [c[-1] for c in couplings]
    _couple(data.qpos, couplings)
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
        jac[:, driven] = 0.0
        j = jac[ax]
        # Damped least squares keeps the step finite near singular poses (arm stretched out).
        dq = j.T @ np.linalg.solve(j @ j.T + 1e-4 * np.eye(len(ax)), diff)
        mujoco.mj_integratePos(model, data.qpos, dq, 1.0)
        data.qpos[adr] = np.clip(data.qpos[adr], rng[:, 0], rng[:, 1])
        _couple(data.qpos, couplings)
    return data.qpos.copy(), err
