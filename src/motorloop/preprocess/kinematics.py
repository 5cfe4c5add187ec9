"""Lift kinematics of P3 (Mitchell et al. 2021, §2.4): filtering, lift onset and the roll state.

The object's height and roll are tracked at 150 Hz and low-passed with a zero-phase 4th-order
Butterworth filter at 5 Hz. Lift onset is the first sample where the height reaches 1 mm and stays
there for at least 20 samples; the state of a trial is the largest |roll| within 250 ms of lift
onset, and a trial is an error when that state exceeds 5 deg. Every threshold is a parameter whose
default is the paper's value.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import xarray as xr
from scipy import signal

from motorloop.validation import check_finite, check_positive_real

__all__ = [
    "LiftCriteria",
    "LiftState",
    "butter_lowpass_sos",
    "lift_onset",
    "lift_state",
    "lift_states",
    "lowpass",
    "peak_roll",
]


class LiftState(NamedTuple):
    """One trial: onset and peak-roll samples (None without a lift), state in deg, error flag."""

    onset: int | None
    peak_sample: int | None
    state_deg: float
    error: bool


@dataclasses.dataclass(frozen=True)
class LiftCriteria:
    """Settings of the per-trial pipeline; defaults are the paper's (§2.4).

    Attributes
    ----------
    fs : float
        Sampling rate in Hz (150).
    cutoff_hz, order : float, int
        Zero-phase Butterworth low-pass (5 Hz, 4th order), see `lowpass`.
    threshold_mm, min_samples : float, int
        Lift criterion (1 mm for at least 20 samples), see `lift_onset`.
    window_s : float
        Window after onset for the state (0.25 s), see `peak_roll`.
    error_deg : float
        A trial is an error when its state exceeds this, strictly (5 deg).
    """

    fs: float = 150.0
    cutoff_hz: float = 5.0
    order: int = 4
    threshold_mm: float = 1.0
    min_samples: int = 20
    window_s: float = 0.25
    error_deg: float = 5.0


def _trace(x, name: str) -> np.ndarray:
    arr = np.asarray(x, dtype=float)
    if arr.ndim != 1:
        raise ValueError(f"{name}: expected a 1-D trace (time,), got shape {arr.shape}")
    check_finite(arr, name)
    return arr


def butter_lowpass_sos(fs: float = 150.0, cutoff_hz: float = 5.0, order: int = 4) -> np.ndarray:
    """Second-order sections of a Butterworth low-pass filter.

    Parameters
    ----------
    fs : float
        Sampling rate in Hz.
    cutoff_hz : float
        Cut-off (-3 dB of the single pass) in Hz; must lie below the Nyquist frequency.
    order : int
        Filter order of the single pass (the zero-phase filter applies it twice).

    Returns
    -------
    numpy.ndarray
        Array of shape (n_sections, 6), as `scipy.signal.butter(..., output="sos")` returns it.
    """
    fs = check_positive_real(fs, "fs")
    cutoff_hz = check_positive_real(cutoff_hz, "cutoff_hz")
    if cutoff_hz >= fs / 2:
        raise ValueError(f"cutoff_hz={cutoff_hz} must be below the Nyquist frequency {fs / 2}")
    if int(order) != order or order < 1:
        raise ValueError(f"order must be a positive integer, got {order}")
    # a copy: callers get their own array of the cached design
    return _butter_sos(int(order), float(cutoff_hz), float(fs)).copy()


@functools.lru_cache(maxsize=16)
def _butter_sos(order: int, cutoff_hz: float, fs: float) -> np.ndarray:
    # designed once per setting: lowpass runs per trace, thousands of times per run, and the
    # design cost more than the filtering (the same sections every time)
    return signal.butter(order, cutoff_hz, btype="low", fs=fs, output="sos")


def filter_padlen(sos: np.ndarray) -> int:
    """The padding ``sosfiltfilt`` uses by default; a trace must be longer than this."""
    zeros_b = int((sos[:, 2] == 0).sum())
    zeros_a = int((sos[:, 5] == 0).sum())
    return 3 * (2 * len(sos) + 1 - min(zeros_b, zeros_a))


def lowpass(
    trace,
    fs: float = 150.0,
    cutoff_hz: float = 5.0,
    order: int = 4,
    name: str = "trace",
) -> np.ndarray:
    """Zero-phase Butterworth low-pass of one trace (`scipy.signal.sosfiltfilt`).

    Parameters
    ----------
    trace : array-like, shape (time,)
        Samples at `fs` Hz (numpy array or 1-D `xarray.DataArray`).
    fs, cutoff_hz, order : float, float, int
        Sampling rate, cut-off and order; defaults are the paper's 150 Hz, 5 Hz, 4th order.
    name : str
        Name of the trace used in error messages (e.g. ``"run2/trial14/height_mm"``).

    Returns
    -------
    numpy.ndarray
        The filtered trace, same length.

    Raises
    ------
    ValueError
        When the trace is not 1-D, is not finite, or is not longer than the filter's padding.
    """
    x = _trace(trace, name)
    sos = butter_lowpass_sos(fs, cutoff_hz, order)
    padlen = filter_padlen(sos)
    if x.size <= padlen:
        raise ValueError(
            f"{name}: {x.size} samples is too short for the order-{order} {cutoff_hz} Hz "
            f"zero-phase filter, which needs more than {padlen}"
        )
    return signal.sosfiltfilt(sos, x)


def lift_onset(
    height_mm,
    threshold_mm: float = 1.0,
    min_samples: int = 20,
    name: str = "height_mm",
) -> int | None:
    """First sample where the height reaches `threshold_mm` and stays there for `min_samples`.

    Parameters
    ----------
    height_mm : array-like, shape (time,)
        Object height above the table in mm (already filtered, if filtering is wanted).
    threshold_mm : float
        Height that counts as lifted (``>=``).
    min_samples : int
        Length of the run of lifted samples, onset included, that makes a lift.
    name : str
        Name of the trace used in error messages.

    Returns
    -------
    int or None
        Index of the onset sample, or None when the object is never lifted for long enough
        (the caller reports and counts such trials).
    """
    h = _trace(height_mm, name)
    if int(min_samples) != min_samples or min_samples < 1:
        raise ValueError(f"min_samples must be a positive integer, got {min_samples}")
    min_samples = int(min_samples)
    if h.size < min_samples:
        raise ValueError(f"{name}: {h.size} samples, fewer than min_samples={min_samples}")
    above = np.concatenate(([0], (h >= threshold_mm).astype(np.int8), [0]))
    edges = np.diff(above)
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1)
    long_runs = starts[(ends - starts) >= min_samples]
    return int(long_runs[0]) if long_runs.size else None


def _window_samples(fs: float, window_s: float) -> int:
    # Samples after onset whose time lag is <= window_s; the epsilon keeps 0.25 s * 150 Hz exact.
    return int(np.floor(window_s * fs + 1e-9))


def peak_roll(
    roll_deg,
    onset: int,
    fs: float = 150.0,
    window_s: float = 0.25,
    name: str = "roll_deg",
) -> tuple[int, float]:
    """Largest |roll| from the onset sample to the last sample within `window_s` after it.

    Parameters
    ----------
    roll_deg : array-like, shape (time,)
        Object roll in degrees.
    onset : int
        Lift onset sample (from `lift_onset`).
    fs : float
        Sampling rate in Hz.
    window_s : float
        Window length after onset in s; both ends are included (at 150 Hz, 250 ms spans the onset
        sample and the 37 samples after it).
    name : str
        Name of the trace used in error messages.

    Returns
    -------
    tuple of (int, float)
        Sample of the peak (the first, on ties) and the state, max |roll| in degrees.
    """
    r = _trace(roll_deg, name)
    fs = check_positive_real(fs, "fs")
    window_s = check_positive_real(window_s, "window_s")
    if int(onset) != onset or not 0 <= onset < r.size:
        raise ValueError(f"{name}: onset {onset} is not a sample index of a {r.size}-sample trace")
    last = int(onset) + _window_samples(fs, window_s)
    if last >= r.size:
        raise ValueError(
            f"{name}: trace ends {r.size - 1 - int(onset)} samples after lift onset; the "
            f"{window_s * 1000:g} ms window needs {last - int(onset)}"
        )
    window = np.abs(r[int(onset) : last + 1])
    peak = int(np.argmax(window))
    return int(onset) + peak, float(window[peak])


def lift_state(
    height_mm,
    roll_deg,
    criteria: LiftCriteria | None = None,
    name: str = "trial",
) -> LiftState:
    """Filter one trial's height and roll, find lift onset and the roll state.

    Parameters
    ----------
    height_mm, roll_deg : array-like, shape (time,)
        Raw traces of one trial at ``criteria.fs`` Hz, same length.
    criteria : LiftCriteria, optional
        Filter, lift and error settings (default: the paper's).
    name : str
        Trial name used in error messages.

    Returns
    -------
    LiftState
        ``onset`` and ``peak_sample`` (None without a lift), ``state_deg`` (NaN without a lift)
        and ``error`` (False without a lift).
    """
    c = LiftCriteria() if criteria is None else criteria
    h = _trace(height_mm, f"{name}/height_mm")
    r = _trace(roll_deg, f"{name}/roll_deg")
    if h.shape != r.shape:
        raise ValueError(f"{name}: height_mm has {h.size} samples but roll_deg has {r.size}")
    h = lowpass(h, c.fs, c.cutoff_hz, c.order, name=f"{name}/height_mm")
    r = lowpass(r, c.fs, c.cutoff_hz, c.order, name=f"{name}/roll_deg")
    onset = lift_onset(h, c.threshold_mm, c.min_samples, name=f"{name}/height_mm")
    if onset is None:
        return LiftState(None, None, float("nan"), False)
    peak, state = peak_roll(r, onset, c.fs, c.window_s, name=f"{name}/roll_deg")
    return LiftState(onset, peak, state, bool(state > c.error_deg))


def lift_states(
    heights: Sequence,
    rolls: Sequence,
    trial: Sequence | None = None,
    criteria: LiftCriteria | None = None,
) -> xr.Dataset:
    """`lift_state` for many trials of possibly different lengths.

    Parameters
    ----------
    heights, rolls : sequence of array-like, each shape (time,)
        Raw traces per trial, in the same order.
    trial : sequence, optional
        Trial labels for the ``trial`` coordinate and error messages (default 0..n-1).
    criteria : LiftCriteria, optional
        As in `lift_state`; stored in the attrs.

    Returns
    -------
    xarray.Dataset
        Dims ``(trial,)``: ``onset_sample`` and ``peak_sample`` (int, -1 without a lift),
        ``onset_time`` (s from the trace start, NaN without a lift), ``lifted`` (bool),
        ``state_deg`` (NaN without a lift), ``error`` (bool). ``attrs["n_no_lift"]`` counts the
        trials without a lift.
    """
    c = LiftCriteria() if criteria is None else criteria
    if len(heights) != len(rolls):
        raise ValueError(f"heights has {len(heights)} trials but rolls has {len(rolls)}")
    if len(heights) == 0:
        raise ValueError("heights: no trials")
    labels = list(range(len(heights))) if trial is None else list(trial)
    if len(labels) != len(heights):
        raise ValueError(f"trial has {len(labels)} labels for {len(heights)} trials")
    results = [
        lift_state(h, r, c, name=f"trial {label}")
        for h, r, label in zip(heights, rolls, labels, strict=True)
    ]
    lifted = np.array([res.onset is not None for res in results])
    onset = np.array([-1 if res.onset is None else res.onset for res in results], dtype=np.int64)
    peak = np.array(
        [-1 if res.onset is None else res.peak_sample for res in results], dtype=np.int64
    )
    return xr.Dataset(
        {
            "onset_sample": ("trial", onset),
            "peak_sample": ("trial", peak),
            "onset_time": ("trial", np.where(lifted, onset / c.fs, np.nan), {"units": "s"}),
            "lifted": ("trial", lifted),
            "state_deg": ("trial", np.array([res.state_deg for res in results]), {"units": "deg"}),
            "error": ("trial", np.array([res.error for res in results])),
        },
        coords={"trial": labels},
        attrs={"n_no_lift": int((~lifted).sum()), **dataclasses.asdict(c)},
    )
