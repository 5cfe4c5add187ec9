"""Test rollouts of a trained controller (noise 0): behaviour metrics and recorded activity.

:func:`behaviour` scores reaches against their minimum-jerk references: the endpoint error (mean
distance to the final target during the hold after the last reach, as in the authors' code,
RevuBu/Pretrained_RNN ``training/utils.py: compute_epe``) and the
correlation of the hand path and velocity with the reference over each trial.

:func:`activity` records the RNN states around movement onset on the time grid of the monkey CO
data (bin centres -495 ... +495 ms, 10 ms apart, by default) and returns them as ``rates``
(condition, time, unit), the schema of preprocessed recordings, so the CCA/DSA/jPCA code compares
model and monkey unchanged.

Both run on the controller's device and return numpy arrays (CPU).
"""

from __future__ import annotations

import numpy as np
import torch
import xarray as xr

from motorloop.models.controller import Controller
from motorloop.tasks.reaching import Conditions, Timing, make_batch


def _rollout(controller: Controller, conditions: Conditions, timing: Timing, seed: int,
             extra_steps: int = 0, batch_size: int = 512, record_hidden: bool = False):
    rng = np.random.default_rng(seed)
    batch = make_batch(conditions, timing, rng)
    if extra_steps:
        batch = make_batch(conditions, timing, np.random.default_rng(seed),
                           n_steps=batch.n_steps + extra_steps)
    outs = []
    with torch.no_grad():
        for lo in range(0, batch.n_trials, batch_size):
            sl = slice(lo, lo + batch_size)
            outs.append(controller.rollout(batch.joint0[sl], batch.task_input[sl], noise=False,
                                           record_hidden=record_hidden))
    cat = lambda name: (None if getattr(outs[0], name) is None
                        else torch.cat([getattr(o, name) for o in outs]).cpu().numpy())
    return batch, {n: cat(n) for n in ("pos", "vel", "force", "excitation", "hidden")}


def path_correlation(actual: np.ndarray, reference: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Per-trial correlation of two planar paths (B, T, 2) over the time steps in ``mask``.

    Both coordinates are centred over the window and correlated jointly,
    ``sum(a . r) / sqrt(sum |a|^2 sum |r|^2)``, which equals the Pearson correlation along the
    reach direction for a straight reach and stays defined when one coordinate does not move.
    """
    m = mask[..., None].astype(float)
    n = m.sum(1, keepdims=True).clip(min=1)
    a = (actual - (actual * m).sum(1, keepdims=True) / n) * m
    r = (reference - (reference * m).sum(1, keepdims=True) / n) * m
    den = np.sqrt((a**2).sum((1, 2)) * (r**2).sum((1, 2)))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, (a * r).sum((1, 2)) / den, np.nan)


def pooled_correlation(actual: np.ndarray, reference: np.ndarray, mask: np.ndarray) -> float:
    """The authors' measure (RevuBu/Pretrained_RNN ``training/utils.py: evalPrediction``,
    ``measure="CC"``): Pearson r per coordinate over all trials' samples pooled, averaged."""
    sel = mask.astype(bool)
    rs = [np.corrcoef(actual[..., c][sel], reference[..., c][sel])[0, 1] for c in range(2)]
    return float(np.mean(rs))


def behaviour(controller: Controller, conditions: Conditions, timing: Timing,
              seed: int = 0, paths: bool = False) -> xr.Dataset:
    """Endpoint error and tracking of every condition, noise-free.

    Parameters
    ----------
    paths : bool
        Also return the hand paths and their references over ``step`` (NaN after each trial's
        end), for figures.

    Returns
    -------
    xarray.Dataset over ``condition`` with ``endpoint_error`` (m), ``trajectory_cc`` and
    ``velocity_cc``; attrs hold their medians and the pooled (authors') correlations.
    """
    batch, out = _rollout(controller, conditions, timing, seed)
    k = np.arange(batch.n_steps)[None, :]
    final_hold = (k >= batch.move_end[:, -1:]) & (k < batch.end_step[:, None])
    dist = np.linalg.norm(out["pos"] - batch.targets[:, None, -1], axis=-1)
    endpoint = (dist * final_hold).sum(1) / final_hold.sum(1).clip(min=1)
    tcc = path_correlation(out["pos"], batch.traj, batch.valid)
    vcc = path_correlation(out["vel"], batch.vel, batch.valid)
    ds = xr.Dataset(
        {"endpoint_error": ("condition", endpoint, {"units": "m"}),
         "trajectory_cc": ("condition", tcc), "velocity_cc": ("condition", vcc),
         "distance": ("condition", np.linalg.norm(batch.targets[:, -1] - batch.start, axis=-1),
                      {"units": "m"})},
        coords={"condition": list(conditions.labels) or np.arange(len(conditions))})
    if paths:
        cut = lambda x: np.where(batch.valid[..., None], x, np.nan).astype(np.float32)
        dims = ("condition", "step", "xy")
        ds = ds.assign(hand_pos=(dims, cut(out["pos"]), {"units": "m"}),
                       hand_vel=(dims, cut(out["vel"]), {"units": "m/s"}),
                       reference_pos=(dims, cut(batch.traj), {"units": "m"}),
                       reference_vel=(dims, cut(batch.vel), {"units": "m/s"}),
                       targets=(("condition", "reach", "xy"), batch.targets, {"units": "m"}),
                       start=(("condition", "xy"), batch.start, {"units": "m"}))
        ds = ds.assign_coords(step=np.arange(batch.n_steps), xy=["x", "y"])
        ds["step"].attrs.update(units="steps", dt_s=batch.dt)
    ds.attrs.update(
        median_endpoint_error_m=float(np.median(endpoint)),
        median_trajectory_cc=float(np.nanmedian(tcc)), median_velocity_cc=float(np.nanmedian(vcc)),
        pooled_trajectory_cc=pooled_correlation(out["pos"], batch.traj, batch.valid),
        pooled_velocity_cc=pooled_correlation(out["vel"], batch.vel, batch.valid))
    return ds


def movement_onset(vel: np.ndarray, go_step: np.ndarray, threshold: float = 0.1) -> np.ndarray:
    """Index of movement onset per trial: the first step at or after GO where the hand speed
    exceeds ``threshold`` x that trial's peak speed (GO itself if the hand never moves)."""
    speed = np.linalg.norm(vel, axis=-1)
    k = np.arange(speed.shape[1])[None, :]
    after = k >= go_step[:, None]
    peak = np.where(after, speed, 0).max(1, keepdims=True)
    above = after & (speed > threshold * peak) & (peak > 0)
    return np.where(above.any(1), above.argmax(1), go_step)


def _sample(series: np.ndarray, index: np.ndarray) -> np.ndarray:
    # linear interpolation of (B, T, ...) at fractional indices (B, n), clamped to the rollout
    t_len = series.shape[1]
    idx = np.clip(index, 0, t_len - 1)
    lo = np.floor(idx).astype(int)
    hi = np.minimum(lo + 1, t_len - 1)
    w = (idx - lo)[..., None]
    rows = np.arange(series.shape[0])[:, None]
    return series[rows, lo] * (1 - w) + series[rows, hi] * w


def activity(controller: Controller, conditions: Conditions, timing: Timing, seed: int = 0,
             window_s=(-0.5, 0.5), step_s: float = 0.01, onset: str = "speed",
             onset_threshold: float = 0.1, mean_centre: bool = True) -> xr.Dataset:
    """RNN activity around movement onset in the (condition, time, unit) schema.

    Parameters
    ----------
    window_s, step_s
        Bin centres ``window_s[0] + step_s / 2 + step_s * i`` inside the window, the grid the CO
        preprocessing resamples recordings to.
    onset : {"speed", "go"}
        Align to kinematic movement onset (:func:`movement_onset`) or to the GO step.
    mean_centre : bool
        Subtract each unit's mean over conditions and times (as the recordings are); the
        means subtracted are kept as ``unit_mean``, so that ``rates + unit_mean`` is the state
        on its own bounded scale (:func:`motorloop.analysis.activity_stats.saturated_fraction`).

    Returns
    -------
    xarray.Dataset
        ``rates`` (condition, time, unit), ``hand_pos`` and ``hand_vel``
        (condition, time, ``*_channel``), ``onset_s`` (condition), ``unit_mean`` (unit; zeros
        when not ``mean_centre``).
    """
    if onset not in ("speed", "go"):
        raise ValueError(f"onset must be 'speed' or 'go', got {onset!r}")
    lo_s, hi_s = window_s
    if not (hi_s > lo_s and step_s > 0):
        raise ValueError(f"window_s must be increasing and step_s > 0, got {window_s}, {step_s}")
    times = lo_s + step_s / 2 + step_s * np.arange(round((hi_s - lo_s) / step_s))
    dt = timing.dt
    extra = int(np.ceil(hi_s / dt)) + 2
    batch, out = _rollout(controller, conditions, timing, seed, extra_steps=extra,
                          record_hidden=True)
    on = (movement_onset(out["vel"], batch.go_step, onset_threshold) if onset == "speed"
          else batch.go_step)
    onset_time = (on + 1) * dt  # rollout index k is time (k + 1) dt
    if np.any(onset_time + lo_s < dt - 1e-9):
        raise ValueError(f"the window starts {-lo_s} s before onset but some trials move "
                         f"{onset_time.min():.3f} s after the start: lengthen target_on or delay")
    frac = (onset_time[:, None] + times[None, :]) / dt - 1.0
    rates = _sample(out["hidden"], frac)
    unit_mean = rates.mean(axis=(0, 1)) if mean_centre else np.zeros(rates.shape[-1])
    rates = rates - unit_mean
    labels = list(conditions.labels) or list(np.arange(len(conditions)))
    ds = xr.Dataset(
        {"rates": (("condition", "time", "unit"), rates, {"units": "a.u."}),
         "hand_pos": (("condition", "time", "hand_pos_channel"), _sample(out["pos"], frac),
                      {"units": "m"}),
         "hand_vel": (("condition", "time", "hand_vel_channel"), _sample(out["vel"], frac),
                      {"units": "m/s"}),
         "onset_s": ("condition", onset_time, {"units": "s"}),
         "unit_mean": ("unit", unit_mean, {"units": "a.u.",
                                           "description": "per-unit mean removed from rates"})},
        coords={"condition": labels, "time": times,
                "unit": np.arange(controller.rnn.n_units),
                "hand_pos_channel": ["x", "y"], "hand_vel_channel": ["x", "y"]})
    ds["time"].attrs.update(units="s", align_event="move_onset_time" if onset == "speed"
                            else "go_cue_time")
    ds["unit_type"] = ("unit", np.where(np.arange(controller.rnn.n_units) < controller.rnn.n_exc,
                                        "E", "I"))
    ds.attrs.update(source="model", align_event=ds["time"].attrs["align_event"])
    return ds
