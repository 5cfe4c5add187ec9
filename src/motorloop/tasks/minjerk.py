"""Minimum-jerk reaching trajectories (Flash & Hogan 1985)."""

from __future__ import annotations

import numpy as np


def min_jerk(start, end, t, duration: float, onset: float = 0.0):
    """Position and velocity of a minimum-jerk reach.

    ``H(tau) = H1 + (H2 - H1)(10 tau^3 - 15 tau^4 + 6 tau^5)`` with ``tau = (t - onset) / duration``
    clipped to [0, 1], so the hand rests at ``start`` before the onset and at ``end`` after it.

    Parameters
    ----------
    start, end : array_like, shape (..., d)
        Start and end positions; leading dims broadcast against each other.
    t : array_like, shape (n,)
        Times (s).
    duration : float
        Movement duration (s), > 0.
    onset : float or array_like, shape (...)
        Movement onset time (s); broadcasts with the leading dims of ``start``.

    Returns
    -------
    pos, vel : ndarray, shape (..., n, d)
        Position and its time derivative.
    """
    if duration <= 0:
        raise ValueError(f"duration must be > 0, got {duration}")
    start = np.asarray(start, dtype=float)
    end = np.asarray(end, dtype=float)
    t = np.asarray(t, dtype=float)
    onset = np.asarray(onset, dtype=float)[..., None]
    tau = np.clip((t - onset) / duration, 0.0, 1.0)[..., None]
    inside = ((tau > 0) & (tau < 1)).astype(float)
    shape = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    dshape = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / duration * inside
    delta = (end - start)[..., None, :]
    pos = start[..., None, :] + delta * shape
    vel = delta * dshape
    return pos, vel


def min_jerk_per_trial(start, end, t, duration, onset):
    """Minimum-jerk reaches with a duration and an onset per trial.

    The same polynomial as :func:`min_jerk`; ``duration`` and ``onset`` are arrays over trials
    (task batches mix reach lengths and speeds, so each trial has its own duration).

    Parameters
    ----------
    start, end : array_like, shape (n_trials, d)
    t : array_like, shape (n,)
        Times (s).
    duration, onset : array_like, shape (n_trials,)
        Movement durations (s, all > 0) and onsets (s).

    Returns
    -------
    pos, vel : ndarray, shape (n_trials, n, d)
    """
    start = np.asarray(start, dtype=float)
    end = np.asarray(end, dtype=float)
    t = np.asarray(t, dtype=float)
    duration = np.asarray(duration, dtype=float)
    onset = np.asarray(onset, dtype=float)
    if start.ndim != 2 or end.shape != start.shape:
        raise ValueError(f"start and end must both be (n_trials, d), got {start.shape}, {end.shape}")
    if duration.shape != (start.shape[0],) or onset.shape != (start.shape[0],):
        raise ValueError(f"duration and onset must be ({start.shape[0]},), got "
                         f"{duration.shape}, {onset.shape}")
    if not np.all(duration > 0):
        raise ValueError("every duration must be > 0")
    tau = np.clip((t[None, :] - onset[:, None]) / duration[:, None], 0.0, 1.0)[..., None]
    inside = ((tau > 0) & (tau < 1)).astype(float)
    shape = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    dshape = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / duration[:, None, None] * inside
    delta = (end - start)[:, None, :]
    return start[:, None, :] + delta * shape, delta * dshape
