"""Spike preprocessing of P1 §2.3.1, one function per step.

bin -> rate (Hz) -> sqrt -> Gaussian smoothing -> drop units under ``min_rate_hz`` -> alignment
window -> trial average per condition -> cubic-spline resampling -> soft normalisation ->
mean-centring. :func:`preprocess_session` chains them for one session dataset read by
:func:`motorloop.io.nwb.read_nwb_session`.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import xarray as xr
from scipy.interpolate import CubicSpline
from scipy.ndimage import gaussian_filter1d

from motorloop.errors import InputError

log = logging.getLogger(__name__)
SMOOTH_TRUNCATE = 4.0  # kernel half-width in sigmas (scipy's default); also the window padding


def bin_spikes(spike_time, spike_unit, n_units: int, align_times, start_s: float,
               stop_s: float, bin_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Count spikes in non-overlapping bins aligned to per-trial events.

    Parameters
    ----------
    spike_time, spike_unit : array_like, shape (n_spikes,)
        Spike times (s) and the unit index (0..n_units-1) of each spike.
    align_times : array_like, shape (n_trials,)
        Alignment event of each trial (s).
    start_s, stop_s : float
        Window relative to the event; bins start at ``start_s`` and the last one may end after
        ``stop_s`` when the window is not a whole number of bins.
    bin_s : float
        Bin width (s), > 0.

    Returns
    -------
    counts : ndarray, shape (n_trials, n_bins, n_units)
        Spikes per bin, bins closed on the left: ``[edge_k, edge_k+1)``.
    centres : ndarray, shape (n_bins,)
        Bin centres relative to the event (s).
    """
    if bin_s <= 0:
        raise ValueError(f"bin_s must be > 0, got {bin_s}")
    if stop_s <= start_s:
        raise ValueError(f"window [{start_s}, {stop_s}) s is empty")
    n_bins = int(np.ceil((stop_s - start_s) / bin_s - 1e-9))
    spike_time = np.asarray(spike_time, dtype=float)
    spike_unit = np.asarray(spike_unit)
    align = np.asarray(align_times, dtype=float)
    rel_edges = start_s + bin_s * np.arange(n_bins + 1)
    edges = align[:, None] + rel_edges[None, :]
    counts = np.zeros((align.size, n_bins, n_units), dtype=np.int64)
    for unit in range(n_units):
        times = np.sort(spike_time[spike_unit == unit])
        counts[:, :, unit] = np.diff(np.searchsorted(times, edges, side="left"), axis=1)
    return counts, rel_edges[:-1] + bin_s / 2


def sqrt_transform(x: np.ndarray) -> np.ndarray:
    """Square root, the variance-stabilising transform of Poisson counts."""
    x = np.asarray(x, dtype=float)
    if np.any(x < 0):
        raise ValueError("sqrt_transform needs non-negative values")
    return np.sqrt(x)


def gaussian_smooth(x: np.ndarray, sigma_s: float, bin_s: float, axis: int = 1) -> np.ndarray:
    """Convolve with a unit-area Gaussian of standard deviation ``sigma_s`` along ``axis``."""
    if sigma_s < 0 or bin_s <= 0:
        raise ValueError(f"need sigma_s >= 0 and bin_s > 0, got {sigma_s}, {bin_s}")
    if sigma_s == 0:
        return np.asarray(x, dtype=float)
    return gaussian_filter1d(np.asarray(x, dtype=float), sigma_s / bin_s, axis=axis,
                             mode="nearest", truncate=SMOOTH_TRUNCATE)


def mean_rates_hz(spike_unit, n_units: int, duration_s: float) -> np.ndarray:
    """Mean firing rate of every unit over the whole recording (Hz)."""
    if duration_s <= 0:
        raise ValueError(f"duration_s must be > 0, got {duration_s}")
    return np.bincount(np.asarray(spike_unit), minlength=n_units)[:n_units] / duration_s


def keep_units_above(rates_hz: np.ndarray, min_rate_hz: float) -> np.ndarray:
    """Boolean mask of units whose mean rate is at least ``min_rate_hz``."""
    return np.asarray(rates_hz) >= min_rate_hz


def trial_average(x: np.ndarray, labels) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Average trials (axis 0) per condition label.

    Returns the sorted unique labels, the averages (condition, ...) and the trial count of each.
    """
    labels = np.asarray(labels)
    if labels.shape[0] != x.shape[0]:
        raise ValueError(f"{labels.shape[0]} labels for {x.shape[0]} trials")
    conditions, inverse, counts = np.unique(labels, return_inverse=True, return_counts=True)
    sums = np.zeros((conditions.size, *x.shape[1:]))
    np.add.at(sums, inverse, x)
    return conditions, sums / counts.reshape(-1, *([1] * (x.ndim - 1))), counts


def resample_cubic(x: np.ndarray, t: np.ndarray, t_new: np.ndarray, axis: int = 1) -> np.ndarray:
    """Cubic-spline interpolation of ``x`` sampled at ``t`` onto ``t_new`` (inside ``t``)."""
    t, t_new = np.asarray(t, dtype=float), np.asarray(t_new, dtype=float)
    if t_new.min() < t.min() - 1e-9 or t_new.max() > t.max() + 1e-9:
        raise ValueError("resample_cubic does not extrapolate: t_new must lie inside t")
    return CubicSpline(t, x, axis=axis)(t_new)


def soft_normalise(x: np.ndarray, offset: float) -> np.ndarray:
    """``f / (range(f) + offset)`` per unit, the range taken over all conditions and times.

    ``x`` is (condition, time, unit); ``offset`` is in the units of ``x`` (P1: 5 Hz).
    """
    if offset < 0:
        raise ValueError(f"offset must be >= 0, got {offset}")
    flat = x.reshape(-1, x.shape[-1])
    span = flat.max(axis=0) - flat.min(axis=0)
    return x / (span + offset)


def mean_centre(x: np.ndarray) -> np.ndarray:
    """Subtract each unit's mean over conditions and times."""
    return x - x.reshape(-1, x.shape[-1]).mean(axis=0)


def select_reach_count(reach_counts, n_reaches: int) -> np.ndarray:
    """Mask of trials with exactly ``n_reaches`` reaches (RTT)."""
    return np.asarray(reach_counts) == n_reaches


@dataclass(frozen=True)
class PreprocessOptions:
    """Options of :func:`preprocess_session` (one block of ``config.preprocess``)."""

    bin_ms: float
    align_event: str
    condition_column: str
    window_ms: tuple[float, float | None]
    smooth_sigma_ms: float = 50.0
    sqrt: bool = True
    min_rate_hz: float = 1.0
    resample_ms: float | None = None
    average: bool = True
    n_reaches: int | None = None
    reach_column: str = "target_pos"
    soft_norm_offset_hz: float | None = 5.0
    mean_centre: bool = True
    only_successful: bool = True
    behavior: tuple[str, ...] = ("hand_pos", "hand_vel")

    @classmethod
    def from_config(cls, block: dict) -> "PreprocessOptions":
        block = dict(block)
        block["window_ms"] = tuple(block["window_ms"])
        block["behavior"] = tuple(block.get("behavior", cls.behavior))
        return cls(**block)

    def __post_init__(self):
        if self.bin_ms <= 0:
            raise InputError("config", "preprocess.bin_ms", f"must be > 0, got {self.bin_ms}")
        if self.resample_ms is not None and self.resample_ms <= 0:
            raise InputError("config", "preprocess.resample_ms", f"must be > 0, got "
                             f"{self.resample_ms}")
        start, stop = self.window_ms
        if stop is not None and stop <= start:
            raise InputError("config", "preprocess.window_ms", f"stop must exceed start, got "
                             f"{self.window_ms}")
        if stop is None and self.n_reaches is None:
            raise InputError("config", "preprocess.window_ms",
                             "an open window (stop null) needs n_reaches (RTT crop to shortest)")


def usable_trials(ds: xr.Dataset, opt: PreprocessOptions, source: str) -> np.ndarray:
    """Trials to use (a mask over ``trial``); every exclusion is logged with its reason and
    count."""
    align = ds[opt.align_event].values.astype(float)
    keep = np.ones(ds.sizes["trial"], dtype=bool)
    reasons = {f"{opt.align_event} is NaN": ~np.isfinite(align)}
    if opt.only_successful and "success" in ds:
        reasons["success is False"] = ~ds["success"].values.astype(bool)
    if opt.n_reaches is not None:
        count = ds[f"{opt.reach_column}_count"].values
        reasons[f"not exactly {opt.n_reaches} reaches"] = ~select_reach_count(count, opt.n_reaches)
    for reason, mask in reasons.items():
        new = mask & keep
        if new.any():
            log.info("%s: excluded %d of %d trials: %s", source, new.sum(), keep.size, reason)
        keep &= ~mask
    if not keep.any():
        raise InputError(source, "/intervals/trials", "no usable trials left after exclusions")
    return keep


def preprocess_session(ds: xr.Dataset, opt: PreprocessOptions,
                       trials: np.ndarray | None = None) -> xr.Dataset:
    """Preprocess one session into condition-averaged rates (condition, time, unit).

    ``trials`` (a mask over ``trial``) restricts the session to some of its usable trials (the
    split halves of a noise ceiling); the units kept are still those of the whole session.

    Returns a Dataset with ``rates`` (condition, time, unit), the behaviour series named in
    ``opt.behavior`` averaged the same way (condition, time, channel), per-condition trial counts,
    and attrs that count what was dropped.
    """
    source = ds.attrs.get("source", "session")
    bin_s = opt.bin_ms / 1e3
    keep = usable_trials(ds, opt, source)
    if trials is not None:
        keep &= np.asarray(trials, dtype=bool)
    align = ds[opt.align_event].values.astype(float)[keep]
    labels = ds[opt.condition_column].values[keep]
    start_s = opt.window_ms[0] / 1e3
    if opt.window_ms[1] is None:  # RTT: crop every selected trial to the shortest one
        duration = (ds["stop_time"].values[keep] - align).min()
        stop_s = start_s + bin_s * np.floor((duration - start_s) / bin_s)
        if opt.average:
            raise InputError("config", "preprocess.average", "must be false with an open window")
    else:
        stop_s = opt.window_ms[1] / 1e3
    pad = bin_s * np.ceil(SMOOTH_TRUNCATE * opt.smooth_sigma_ms / opt.bin_ms)
    n_units = ds.sizes["unit"]

    counts, centres = bin_spikes(ds["spike_time"].values, ds["spike_unit"].values, n_units,
                                 align, start_s - pad, stop_s + pad, bin_s)
    x = counts / bin_s
    if opt.sqrt:
        x = sqrt_transform(x)
    x = gaussian_smooth(x, opt.smooth_sigma_ms / 1e3, bin_s, axis=1)
    # keep one bin beyond each window edge when a spline must cover the whole window
    margin = bin_s if opt.resample_ms is not None else 0.0
    inside = (centres > start_s - margin) & (centres < stop_s + margin)
    x, centres = x[:, inside], centres[inside]

    rates = mean_rates_hz(ds["spike_unit"].values, n_units, float(ds.attrs["duration_s"]))
    units = keep_units_above(rates, opt.min_rate_hz)
    log.info("%s: dropped %d of %d units with mean rate < %g Hz", source, (~units).sum(),
             n_units, opt.min_rate_hz)
    if not units.any():
        raise InputError(source, "/units", f"no unit reaches {opt.min_rate_hz} Hz")
    x = x[:, :, units]

    missing = [name for name in opt.behavior if name not in ds]
    if missing:
        raise InputError(source, f"/processing/behavior/{missing[0]}", "series missing")
    behavior = {name: _sample_behavior(ds[name], align[:, None] + centres[None, :])
                for name in opt.behavior}
    if opt.average:
        conditions, x, n_trials = trial_average(x, labels)
        behavior = {k: trial_average(v, labels)[1] for k, v in behavior.items()}
    else:
        conditions, n_trials = ds["trial"].values[keep], np.ones(keep.sum(), dtype=int)

    times = centres
    if opt.resample_ms is not None:
        step = opt.resample_ms / 1e3
        times = start_s + step / 2 + step * np.arange(int(round((stop_s - start_s) / step)))
        x = resample_cubic(x, centres, times, axis=1)
        behavior = {k: resample_cubic(v, centres, times, axis=1) for k, v in behavior.items()}
    if opt.soft_norm_offset_hz is not None:
        x = soft_normalise(x, opt.soft_norm_offset_hz)
    if opt.mean_centre:
        x = mean_centre(x)

    out = xr.Dataset(
        {"rates": (("condition", "time", "unit"), x),
         "n_trials": ("condition", n_trials),
         "unit_id": ("unit", ds["unit_id"].values[units])},
        coords={"condition": conditions, "time": times, "unit": np.flatnonzero(units)},
    )
    for name, values in behavior.items():
        out[name] = (("condition", "time", f"{name}_channel"), values)
        out[name].attrs["units"] = ds[name].attrs.get("units", "")
    out["time"].attrs.update(units="s", align_event=opt.align_event)
    out["rates"].attrs["units"] = "sqrt(Hz)" if opt.sqrt else "Hz"
    out.attrs.update(
        source=source, align_event=opt.align_event, condition_column=opt.condition_column,
        n_units_recorded=int(n_units), n_units_dropped=int((~units).sum()),
        n_trials_used=int(keep.sum()), n_trials_excluded=int((~keep).sum()),
    )
    return out


def _sample_behavior(series: xr.DataArray, times: np.ndarray) -> np.ndarray:
    """Linear interpolation of a behaviour series at per-trial times (trial, time, channel)."""
    t = series[series.dims[0]].values
    values = series.values
    return np.stack([np.interp(times, t, values[:, ch]) for ch in range(values.shape[1])], -1)
