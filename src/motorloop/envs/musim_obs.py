"""Observation channels of the µSim environment (P2 §3.6), switchable by name.

Every channel is a linear function of raw model quantities (muscle length -> (length - LT) / L0,
hand - target, ...), so the observation is built as one affine map ``obs = M @ stage + b`` of a
*staging* vector that holds the raw quantities the selected channels need. Per step that is a few
slice copies and one small matrix product instead of a Python function per channel, which keeps
the environment close to raw ``mj_step`` speed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

__all__ = ["CHANNELS", "DEFAULT_CHANNELS", "Observer", "selected_channels"]

CHANNELS = (
    "muscle_activation",       # activation state of each muscle (0-1)
    "muscle_length",           # fibre length / optimal length L0 (MuJoCo's normalised length)
    "muscle_velocity",         # fibre velocity in L0 / s
    "joint_angle",             # qpos
    "joint_velocity",          # qvel
    "hand_position",           # hand site on the tracked axes (m)
    "hand_velocity",           # hand site on the tracked axes (m/s)
    "target_position",         # target on the tracked axes (m)
    "target_velocity",         # target on the tracked axes (m/s)
    "hand_target_difference",  # hand - target on the tracked axes (m)
    "task",                    # the condition's task scalar(s), e.g. the cycling speed
)
# Everything SPEC P2 lists that needs nothing beyond the model and the kinematics.
DEFAULT_CHANNELS = CHANNELS[:-1]

# channel -> the raw staged quantities it reads; two sources mean the first minus the second
_SOURCES = {
    "muscle_activation": ("act",),
    "muscle_length": ("length",),
    "muscle_velocity": ("velocity",),
    "joint_angle": ("qpos",),
    "joint_velocity": ("qvel",),
    "hand_position": ("hand",),
    "hand_velocity": ("hand_vel",),
    "target_position": ("target",),
    "target_velocity": ("target_vel",),
    "hand_target_difference": ("hand", "target"),
    "task": ("task",),
}


def selected_channels(channels: Sequence[str] | Mapping[str, bool]) -> tuple[str, ...]:
    """Channel names in :data:`CHANNELS` order, from a list of names or a ``{name: on}`` mapping."""
    names = [k for k, on in channels.items() if on] if isinstance(channels, Mapping) \
        else list(channels)
    unknown = [n for n in names if n not in CHANNELS]
    if unknown:
        raise ValueError(f"unknown observation channel(s) {unknown}; known: {', '.join(CHANNELS)}")
    if not names:
        raise ValueError("no observation channel selected")
    return tuple(n for n in CHANNELS if n in names)


@dataclass(frozen=True)
class MuscleSet:
    """The muscle actuators an observer reads: ids, activation addresses, L0 and LT (m)."""

    ids: np.ndarray
    act_adr: np.ndarray
    l0: np.ndarray
    lt: np.ndarray


_SPATIAL = ("hand", "hand_vel", "target", "target_vel")


def _gather(full: np.ndarray, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """``(full[a:b], None)`` when idx is a run of consecutive indices (a view), else ``(full, idx)``."""
    if idx.size and np.array_equal(idx, np.arange(idx[0], idx[0] + idx.size)):
        return full[idx[0]: idx[0] + idx.size], None
    return full, idx


class Observer:
    """Fills observation rows from an ``MjData`` whose positions and velocities are up to date.

    Parameters
    ----------
    model, data : the compiled model and its data.
    muscles : MuscleSet
    hand_site : int
    axes : tuple of int
        Tracked world axes (hand, target and difference channels keep only these).
    channels : tuple of str
        Selected channels, in :data:`CHANNELS` order.
    task_width : int
        Number of task scalars per condition.

    Attributes
    ----------
    slices : dict
        channel -> slice of the observation vector.
    target, target_vel, task : ndarray
        Staging segments the environment writes when the target moves or the condition changes
        (scratch arrays when no selected channel reads them).
    """

    def __init__(self, model, data, muscles: MuscleSet, hand_site: int, axes: tuple,
                 channels: tuple, task_width: int):
        self.model, self.data, self.hand_site = model, data, hand_site
        sizes = {"act": muscles.ids.size, "length": muscles.ids.size,
                 "velocity": muscles.ids.size, "qpos": model.nq, "qvel": model.nv, "hand": 3,
                 "hand_vel": 3, "target": 3, "target_vel": 3, "task": task_width}
        used = [n for n in sizes if any(n in _SOURCES[c] for c in channels)]
        self._offsets = dict(zip(used, np.cumsum([0] + [sizes[n] for n in used])[:-1].tolist()))
        self.stage = np.zeros(sum(sizes[n] for n in used))
        seg = {n: self.stage[o: o + sizes[n]] for n, o in self._offsets.items()}
        self.target = seg.get("target", np.zeros(3))
        self.target_vel = seg.get("target_vel", np.zeros(3))
        self.task = seg.get("task", np.zeros(task_width))
        self._hand_vel = seg.get("hand_vel")
        self._vel6 = np.zeros(6)
        self._copies = self._copy_plan(seg, muscles)
        self.slices, self._matrix, self._offset = self._affine_map(channels, sizes, muscles, axes)
        self._tmp = np.zeros(self.size)

    @property
    def size(self) -> int:
        return self._matrix.shape[0]

    def _copy_plan(self, seg: dict, muscles: MuscleSet) -> list:
        """(staging segment, source, index or None) per model quantity the channels read."""
        # Views into MjData are made once: attribute access builds a new numpy object each time.
        d = self.data
        sources = {"act": _gather(d.act, muscles.act_adr),
                   "length": _gather(d.actuator_length, muscles.ids),
                   "velocity": _gather(d.actuator_velocity, muscles.ids),
                   "qpos": (d.qpos, None), "qvel": (d.qvel, None),
                   "hand": (d.site_xpos[self.hand_site], None)}
        return [(seg[n], src, idx) for n, (src, idx) in sources.items() if n in seg]

    def _affine_map(self, channels, sizes, muscles: MuscleSet, axes):
        """Slices per channel, and M, b of ``obs = M @ stage + b``."""
        terms = []  # (channel, one [(source, column, gain), ...] list per row, row offsets)
        for c in channels:
            srcs = _SOURCES[c]
            cols = list(axes) if srcs[0] in _SPATIAL else list(range(sizes[srcs[0]]))
            gain = 1.0 / muscles.l0 if c in ("muscle_length", "muscle_velocity") \
                else np.ones(len(cols))
            offset = -muscles.lt / muscles.l0 if c == "muscle_length" else np.zeros(len(cols))
            rows = [[(srcs[0], col, gain[k])] + [(other, col, -1.0) for other in srcs[1:]]
                    for k, col in enumerate(cols)]
            terms.append((c, rows, offset))
        n_obs = sum(len(rows) for _, rows, _ in terms)
        matrix, offsets = np.zeros((n_obs, self.stage.size)), np.zeros(n_obs)
        slices, r = {}, 0
        for c, rows, offset in terms:
            slices[c] = slice(r, r + len(rows))
            offsets[slices[c]] = offset
            for row in rows:
                for src, col, g in row:
                    matrix[r, self._offsets[src] + col] = g
                r += 1
        return slices, matrix, offsets

    def fill(self, row: np.ndarray) -> None:
        """Write the current observation into ``row`` (float32, length :attr:`size`)."""
        for dst, src, idx in self._copies:
            if idx is None:
                dst[:] = src
            else:
                np.take(src, idx, out=dst)
        if self._hand_vel is not None:
            mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_SITE,
                                     self.hand_site, self._vel6, 0)  # [angular, linear], world
            self._hand_vel[:] = self._vel6[3:]
        np.dot(self._matrix, self.stage, out=self._tmp)
        self._tmp += self._offset
        row[:] = self._tmp
