"""Stacked elliptical trajectories of cycling at several speeds (Saxena et al. 2022; P2 Fig. 2m).

During cycling the motor-cortex state of each speed traces an ellipse; the ellipses of different
speeds lie in nearly the same plane and are stacked along a separate *speed dimension*, which
keeps the trajectories apart (low tangling). This module finds that picture with a simple linear
method:

1. **Cycle average.** Each speed's activity after movement onset is cut into its complete
   cycles, and every unit is averaged per phase bin over the cycles: one closed loop per speed,
   the same number of samples for every speed.
2. **Speed axis.** The loops' centres (mean over phase) are regressed on speed, unit by unit
   (least squares, ``centre = a + b * speed``); the speed axis is ``b / |b|``, the direction in
   which the centres move as speed grows.
3. **Rotation plane.** The loops are centred on their own centres, the speed axis is projected
   out and the top 2 principal components of what is left span the plane of the ellipses.

The projection onto (plane x, plane y, speed axis) shows the ellipses stacked by speed. Scores:
``speed_r2`` (how linearly the centres line up with speed), ``plane_variance`` (the share of the
within-cycle variance the plane holds: 1 for flat ellipses) and per speed the ellipse's
``centre`` on the speed axis and ``radius`` in the plane.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from motorloop.validation import (
    as_neural_data,
    check_at_least,
    check_integer,
    check_real,
    uniform_time_step,
)
from motorloop.analysis.pca import fit_pca

ELLIPSE_AXES = ("plane_x", "plane_y", "speed")


def cycle_average(
    data: xr.DataArray | np.ndarray, speed_hz, onset: float = 0.0, n_bins: int = 20
) -> xr.Dataset:
    """Average each condition's activity over its complete cycles, per phase bin.

    A sample at time ``t`` is at cycle phase ``speed * (t - onset)`` (in cycles). Samples before
    ``onset`` and those of an unfinished last cycle are left out; the rest are grouped by the
    fractional part of their phase into ``n_bins`` equal bins and averaged.

    Parameters
    ----------
    data : xarray.DataArray or numpy.ndarray
        Activity (condition, time, unit) on an evenly spaced time grid; ``n`` samples at or
        after ``onset`` cover ``n * dt`` of time.
    speed_hz : array-like
        Cycling frequency of each condition (> 0), in cycles per unit of the time coordinate.
    onset : float
        Movement onset on the time axis (phase 0).
    n_bins : int
        Phase bins per cycle (>= 3); every bin needs at least one sample.

    Returns
    -------
    xarray.Dataset
        ``cycle_mean`` (condition, phase, unit) and ``n_cycles`` (condition); the ``phase``
        coordinate holds the bin centres in cycles (0 to 1).
    """
    activity = as_neural_data(data, "data")
    n_bins = check_integer(n_bins, "n_bins", 3)
    onset = check_real(onset, "onset")
    speeds = _speeds(speed_hz, activity.sizes["condition"])
    dt = uniform_time_step(activity, "data")
    times = activity["time"].values - onset
    after = times >= -1e-9 * dt
    check_at_least(int(after.sum()), 1, "time points at or after onset", "data")
    means, counts = [], []
    for c, speed in enumerate(speeds):
        phase = speed * times[after]
        n_cycles = int(np.floor(speed * after.sum() * dt + 1e-9))
        if n_cycles < 1:
            raise ValueError(f"data: condition {c} ({speed:g} Hz) covers less than one cycle "
                             f"after onset ({after.sum() * dt:g} time units)")
        keep = phase < n_cycles
        bins = np.minimum((np.mod(phase[keep], 1.0) * n_bins).astype(int), n_bins - 1)
        per_bin = np.bincount(bins, minlength=n_bins)
        if (per_bin == 0).any():
            raise ValueError(f"data: condition {c} ({speed:g} Hz) has phase bins without "
                             f"samples; use fewer than {n_bins} bins per cycle")
        values = activity.values[c][after][keep]
        sums = np.zeros((n_bins, values.shape[1]))
        np.add.at(sums, bins, values)
        means.append(sums / per_bin[:, None])
        counts.append(n_cycles)
    return xr.Dataset(
        {"cycle_mean": (("condition", "phase", "unit"), np.stack(means)),
         "n_cycles": ("condition", np.asarray(counts))},
        coords={"condition": activity["condition"].values, "unit": activity["unit"].values,
                "phase": (np.arange(n_bins) + 0.5) / n_bins})


def stacked_ellipses(
    data: xr.DataArray | np.ndarray, speed_hz, onset: float = 0.0, n_bins: int = 20
) -> xr.Dataset:
    """Rotation plane and speed axis of cycling activity at several speeds (module docstring).

    Parameters
    ----------
    data, speed_hz, onset, n_bins
        As :func:`cycle_average`; at least 2 distinct speeds and 3 units.

    Returns
    -------
    xarray.Dataset
        ``projection`` (condition, phase, ellipse_axis): the cycle averages, centred on their
        grand mean, on ``plane_x``, ``plane_y`` and ``speed``; ``speed_axis`` (unit) and
        ``plane_basis`` (plane_axis, unit), orthonormal; ``centre`` (condition): each
        ellipse's centre on the speed axis; ``radius`` (condition): RMS distance of its loop
        from its centre within the plane; ``speed_r2``: share of the variance of the centres
        explained by their linear regression on speed; ``plane_variance``: share of the
        within-cycle variance (all units) inside the plane; ``n_cycles`` (condition).
    """
    averaged = cycle_average(data, speed_hz, onset, n_bins)
    loops = averaged["cycle_mean"].values
    speeds = _speeds(speed_hz, loops.shape[0])
    check_at_least(np.unique(speeds).size, 2, "distinct speeds", "speed_hz")
    check_at_least(loops.shape[2], 3, "units (a plane and a speed axis)", "data")
    centres = loops.mean(axis=1)
    speed_axis, speed_r2 = _speed_axis(centres, speeds)
    within = loops - centres[:, None, :]
    flat = within.reshape(-1, within.shape[2])
    outside = flat - np.outer(flat @ speed_axis, speed_axis)
    plane = fit_pca(outside, 2).components
    grand = loops - centres.mean(axis=0)
    projection = np.concatenate([grand @ plane.T, (grand @ speed_axis)[..., None]], axis=2)
    in_plane = within @ plane.T
    return xr.Dataset(
        {
            "projection": (("condition", "phase", "ellipse_axis"), projection),
            "speed_axis": ("unit", speed_axis),
            "plane_basis": (("plane_axis", "unit"), plane),
            "centre": ("condition", projection[:, :, 2].mean(axis=1)),
            "radius": ("condition", np.sqrt(np.mean(np.sum(in_plane**2, axis=2), axis=1))),
            "speed_r2": speed_r2,
            "plane_variance": float(np.sum(in_plane**2) / np.sum(flat**2)),
            "n_cycles": averaged["n_cycles"],
            "speed_hz": ("condition", speeds),
        },
        coords={"condition": averaged["condition"].values, "phase": averaged["phase"].values,
                "unit": averaged["unit"].values, "ellipse_axis": list(ELLIPSE_AXES),
                "plane_axis": ["x", "y"]},
    )


def _speed_axis(centres: np.ndarray, speeds: np.ndarray) -> tuple[np.ndarray, float]:
    """Unit direction of the least-squares slope of the centres on speed, and its R²."""
    design = np.column_stack([np.ones_like(speeds), speeds])
    coefficients, *_ = np.linalg.lstsq(design, centres, rcond=None)
    slope = coefficients[1]
    norm = np.linalg.norm(slope)
    if norm == 0:
        raise ValueError("data: the cycle centres do not change with speed (no speed axis)")
    residual = centres - design @ coefficients
    spread = centres - centres.mean(axis=0)
    return slope / norm, float(1.0 - np.sum(residual**2) / np.sum(spread**2))


def _speeds(speed_hz, n_conditions: int) -> np.ndarray:
    speeds = np.asarray(speed_hz, dtype=np.float64)
    if speeds.shape != (n_conditions,):
        raise ValueError(f"speed_hz: expected one speed per condition ({n_conditions}), got "
                         f"shape {speeds.shape}")
    if not np.all(np.isfinite(speeds)) or not np.all(speeds > 0):
        raise ValueError(f"speed_hz: expected finite speeds > 0, got {speeds.tolist()}")
    return speeds
