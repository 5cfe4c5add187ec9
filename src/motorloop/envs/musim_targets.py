"""Target paths of the µSim environment: recorded hand kinematics placed in the model's workspace.

Recorded positions (m, cm or mm, any sampling interval) become one target position a control step,
scaled and centred at a workspace point; NaN or a wrong shape is an error naming the source. The
workspace point can be found from the hand positions of sampled joint poses
(:func:`workspace_centre`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from motorloop.errors import InputError

__all__ = ["UNITS_TO_M", "TargetPaths", "prepare_targets", "workspace_centre"]

UNITS_TO_M = {"m": 1.0, "cm": 1e-2, "mm": 1e-3}


@dataclass(frozen=True)
class TargetPaths:
    """Target positions and velocities per condition, in model coordinates, one row a control step.

    Attributes
    ----------
    positions, velocities : list of ndarray, each (time, 3)
        Untracked axes hold the centre's coordinate (positions) and 0 (velocities).
    axes : tuple of int
        World axes (0 = x, 1 = y, 2 = z) that the recorded columns map onto, in order.
    """

    positions: list
    velocities: list
    axes: tuple

    @property
    def n_conditions(self) -> int:
        return len(self.positions)


def _as_conditions(kinematics) -> list[np.ndarray]:
    # (condition, time, axis) array, one (time, axis) array, or a list of them of any lengths
    if isinstance(kinematics, np.ndarray) or hasattr(kinematics, "dims"):
        arr = np.asarray(kinematics, dtype=float)
        if arr.ndim == 2:
            return [arr]
        if arr.ndim == 3:
            return list(arr)
        raise ValueError(f"kinematics must be (condition, time, axis) or (time, axis), got shape "
                         f"{arr.shape}")
    return [np.asarray(c, dtype=float) for c in kinematics]


def _check_finite(paths: list[np.ndarray], axes: tuple, source, field: str) -> None:
    for c, p in enumerate(paths):
        if p.ndim != 2 or p.shape[1] != len(axes) or p.shape[0] < 2:
            raise InputError(source, field, f"condition {c}: expected (time >= 2, {len(axes)} "
                             f"axes) for axes {list(axes)}, got shape {p.shape}")
        bad = ~np.isfinite(p)
        if bad.any():
            t, a = np.argwhere(bad)[0]
            raise InputError(source, field, f"condition {c}: {np.count_nonzero(bad)} NaN/inf "
                             f"values, first at sample {t}, axis {a}")


def _resample(p: np.ndarray, sample_dt: float, control_dt: float) -> np.ndarray:
    t_src = np.arange(p.shape[0]) * sample_dt
    t_new = np.arange(0.0, t_src[-1] + 1e-9, control_dt)
    return np.stack([np.interp(t_new, t_src, col) for col in p.T], axis=1)


def prepare_targets(kinematics, *, control_dt_s: float, centre: Sequence[float],
                    units: str = "mm", scale: float = 1.0, axes: Sequence[int] = (0, 1),
                    sample_dt_s: float | None = None, source="kinematics",
                    field: str = "hand_pos") -> TargetPaths:
    """Recorded hand paths -> target paths in the model, one sample per control step.

    Each path is converted to m, resampled from ``sample_dt_s`` to ``control_dt_s`` (linear
    interpolation; None: already one sample per control step), and placed at
    ``centre + scale * (p - mid)``, where ``mid`` is the midpoint of the bounding box of all
    conditions together, so the conditions keep their relative positions (8 reach directions share
    their start; 8 cycling speeds share their circle). Velocities are the time derivative.

    Parameters
    ----------
    kinematics : array (condition, time, axis), array (time, axis), or list of (time, axis) arrays
    control_dt_s : float
    centre : 3 floats
        Model coordinates (m) of the workspace point the recorded midpoint maps to; its untracked
        coordinates fix the target's position on those axes.
    units : {"m", "cm", "mm"}
    scale : float
        Size factor after unit conversion (1: the recorded size).
    axes : sequence of int
        World axis of each recorded column.
    sample_dt_s : float or None
    source, field : str
        Where the kinematics came from, for error messages (file, variable).

    Raises
    ------
    InputError
        NaN/inf values or a wrong shape, naming the source, field and condition.
    """
    axes = tuple(int(a) for a in axes)
    if not axes or len(set(axes)) != len(axes) or not set(axes) <= {0, 1, 2}:
        raise ValueError(f"axes must be distinct world axes among 0, 1, 2, got {list(axes)}")
    if units not in UNITS_TO_M:
        raise ValueError(f"units must be one of {list(UNITS_TO_M)}, got {units!r}")
    if not scale > 0 or not control_dt_s > 0 or (sample_dt_s is not None and not sample_dt_s > 0):
        raise ValueError(f"need scale, control_dt_s, sample_dt_s > 0; got {scale}, "
                         f"{control_dt_s}, {sample_dt_s}")
    centre = np.asarray(centre, dtype=float)
    if centre.shape != (3,):
        raise ValueError(f"centre must have 3 coordinates (x, y, z), got {centre.tolist()}")
    paths = _as_conditions(kinematics)
    if not paths:
        raise InputError(source, field, "no conditions")
    _check_finite(paths, axes, source, field)
    paths = [p * UNITS_TO_M[units] for p in paths]
    if sample_dt_s is not None and not math.isclose(sample_dt_s, control_dt_s):
        paths = [_resample(p, sample_dt_s, control_dt_s) for p in paths]
    stacked = np.concatenate(paths)
    mid = 0.5 * (stacked.min(axis=0) + stacked.max(axis=0))
    positions, velocities = [], []
    for p in paths:
        pos = np.tile(centre, (p.shape[0], 1))
        pos[:, axes] = centre[list(axes)] + scale * (p - mid)
        positions.append(pos)
        velocities.append(np.gradient(pos, control_dt_s, axis=0))
    return TargetPaths(positions, velocities, axes)


def workspace_centre(points: np.ndarray, axes: Sequence[int]) -> np.ndarray:
    """The centre of the hand's reachable workspace in the task plane, from sampled hand positions.

    The plane passes through the median of the samples on the untracked axes; the samples within
    the plane's slab (the quarter of them nearest to it, or all of them for a planar arm) are
    binned on a grid over their extent (about 4 samples a cell on average, 8 to 64 cells an
    axis), gaps of one cell are closed, and each reached cell gets its room: its distance to the
    nearest unreached cell, the radius of the largest disc of reached cells around it. The centre
    is the middle of the cell with the most room, of those within one cell of the most, that lies
    nearest to the samples' median: a path centred there has room in every direction, and the
    tie-break keeps the choice stable where the workspace is a ring around the shoulder (where
    the samples' mean itself would be unreachable).

    Parameters
    ----------
    points : array (n, 3)
        Hand positions (m) of random joint poses.
    axes : sequence of int
        The tracked world axes.

    Returns
    -------
    ndarray (3,)
        The centre (m); its untracked coordinates are the plane's.
    """
    points = np.asarray(points, dtype=float)
    axes = list(axes)
    other = [a for a in range(3) if a not in axes]
    centre = np.median(points, axis=0)
    if other:
        # A slab, not the projection of every sample: IK scores the tracked axes only, but a
        # pose far off the plane projects onto places the arm cannot work in (MyoArm's hand
        # abducted to the side lands on its own shoulder), and the slab's cells are reached
        # near the plane, so a path there has room in the plane itself.
        off = np.linalg.norm(points[:, other] - centre[other], axis=1)
        points = points[off <= np.quantile(off, 0.25)]
    flat = points[:, axes]
    cells = int(np.clip((points.shape[0] / 4) ** (1 / len(axes)), 8, 64))
    lo, hi = flat.min(axis=0), flat.max(axis=0)
    size = np.maximum(hi - lo, 1e-9) / cells
    index = np.minimum(((flat - lo) / size).astype(int), cells - 1)
    reached = np.zeros((cells,) * len(axes), bool)
    reached[tuple(index.T)] = True
    # padded, so that the closing keeps the edge cells and the edge counts as unreached
    reached = ndimage.binary_closing(np.pad(reached, 2), iterations=1)
    room = ndimage.distance_transform_edt(reached, sampling=size)[(slice(2, -2),) * len(axes)]
    mids = lo + (np.stack(np.indices(room.shape), axis=-1) + 0.5) * size
    best = room >= room.max() - np.linalg.norm(size)
    gap = np.linalg.norm(mids[best] - centre[axes], axis=-1)
    centre[axes] = mids[best][int(np.argmin(gap))]
    return centre
