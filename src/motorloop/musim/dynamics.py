"""Rotational dynamics of cycling activity (P2 §3.15, Fig. 2k-l): jPCA per speed and pooled.

The paper reduces the activity to its top 4 PCs (which should hold >= 90 % of the variance) and
fits jPCA over two periods after movement onset, 150 ms and 620 ms; the authors' script fits
from onset to the end of each period, soft-normalises every unit (range + 1) and does not
subtract the cross-condition mean. Here each period is fitted on every speed alone and on all
speeds together (*pooled*), for the network and for the recorded neurons alike, so that one
table holds both.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
import xarray as xr

from motorloop.analysis.jpca import jpca
from motorloop.preprocess.spikes import soft_normalise

__all__ = ["JPCA_SCORES", "cycling_jpca", "jpca_scores", "soft_normalised"]

JPCA_SCORES = ("pc_variance", "jpc1_variance", "jpc1_share_of_pcs",
               "r2_skew", "r2_best", "r2_ratio", "r2_skew_top_plane", "r2_best_top_plane",
               "frequency_hz", "angle_mean", "angle_weighted_mean", "mean_cos_to_pi_over_2")


def jpca_scores(result: xr.Dataset) -> dict[str, float]:
    """The table scores of one :func:`motorloop.analysis.jpca.jpca` fit.

    ``pc_variance``: variance share of the top PCs (the paper asks >= 0.9);
    ``jpc1_variance``: share of the windowed data's total variance in the first jPC plane;
    ``jpc1_share_of_pcs``: the first plane's share of the PC state's variance; ``r2_skew``,
    ``r2_best`` and their ratio: the rotational (skew-symmetric) and the unconstrained linear fit
    of ``dx/dt``; the same two within the first plane; ``frequency_hz``: rotation of the first
    plane in cycles per time unit (Hz for a time axis in s); ``angle_mean`` and
    ``angle_weighted_mean`` (weighted by the state's radius): circular means of the angle
    between the state and its derivative in the first plane (pi/2: pure rotation);
    ``mean_cos_to_pi_over_2``: 1 for pure rotation, about 0 for none.
    """
    pc_variance = float(result["pc_variance_captured"].sum())
    planes = result["variance_captured"].values
    return {
        "pc_variance": pc_variance,
        "jpc1_variance": float(planes[0]),
        "jpc1_share_of_pcs": float(planes[0] / pc_variance),
        "r2_skew": float(result["r2_skew"]),
        "r2_best": float(result["r2_best"]),
        "r2_ratio": float(result["r2_skew"] / result["r2_best"]),
        "r2_skew_top_plane": float(result["r2_skew_top_plane"]),
        "r2_best_top_plane": float(result["r2_best_top_plane"]),
        "frequency_hz": float(result["frequency"][0] / (2 * np.pi)),
        "angle_mean": float(np.angle(np.mean(np.exp(1j * result["state_derivative_angle"])))),
        "angle_weighted_mean": float(result["angle_circular_mean"]),
        "mean_cos_to_pi_over_2": float(result["mean_cos_to_pi_over_2"]),
    }


def cycling_jpca(sources: Mapping[str, xr.DataArray], speeds_hz: Sequence[float],
                 splits: Sequence[str], *, onset: float, windows: Sequence[float],
                 n_pcs: int = 4, subtract_cross_condition_mean: bool = False,
                 soft_norm_offset: float | None = 1.0,
                 angle_bins: int = 24) -> tuple[pd.DataFrame, xr.Dataset]:
    """jPCA of each source over each window, per speed and pooled over speeds.

    Parameters
    ----------
    sources : mapping of str to xarray.DataArray
        Activity (condition, time, unit) by name (e.g. ``"musim"``, ``"recorded"``), the same
        conditions and time grid; the time coordinate in s.
    speeds_hz, splits : sequence
        Speed and split of each condition (``motorloop.musim.cycling.speed_splits``).
    onset : float
        Movement onset on the time axis (s).
    windows : sequence of float
        Each window runs from ``onset`` to ``onset + window`` (s), ends inclusive.
    n_pcs : int
        PCs the dynamics are fitted in (paper 4).
    subtract_cross_condition_mean : bool
        Subtract the mean over speeds before PCA, for the pooled fits (a single speed has no
        mean over conditions to subtract).
    soft_norm_offset : float or None
        Divide each unit by its range (over all conditions and times of the source) plus this
        before any fit, so that every fit sees the same normalised rates; None: no
        normalisation.
    angle_bins : int
        Bins over (-pi, pi] of the pooled fits' state-derivative angle histograms.

    Returns
    -------
    table : pandas.DataFrame
        One row per source, window and fit (``fit`` = ``pooled``, then ``speed`` rows in
        condition order); columns ``source, window_ms, fit, condition, speed_hz, split`` (the
        last three empty for pooled rows) and :data:`JPCA_SCORES`.
    plot : xarray.Dataset
        The pooled fits: ``projection`` (source, window_ms, condition, time, plane_axis) in the
        first jPC plane, NaN after a window's end (the windows share their start, so the
        shorter ones are prefixes of the longest), and ``angle_density`` (source, window_ms,
        angle_bin) of the state-derivative angles, a probability density.
    """
    speeds = np.asarray(speeds_hz, dtype=float)
    splits = np.asarray(splits, dtype=str)
    rows, projections, densities = [], [], []
    edges = np.linspace(-np.pi, np.pi, int(angle_bins) + 1)
    for name, rates in sources.items():
        _check_windows(rates["time"].values, onset, windows)
        rates = soft_normalised(rates, soft_norm_offset)
        per_window_projection, per_window_density = [], []
        for window in windows:
            options = {"n_pcs": n_pcs, "epoch_start": onset, "epoch_stop": onset + window}
            pooled = jpca(rates, subtract_cross_condition_mean=subtract_cross_condition_mean,
                          **options)
            rows.append(_row(name, window, "pooled", None, np.nan, "", pooled))
            for c in range(rates.sizes["condition"]):
                single = jpca(rates.isel(condition=[c]), **options)
                rows.append(_row(name, window, "speed", rates["condition"].values[c],
                                 speeds[c], splits[c], single))
            per_window_projection.append(pooled["projection"].isel(plane=0, drop=True))
            angles = pooled["state_derivative_angle"].values.ravel()
            per_window_density.append(np.histogram(angles, edges, density=True)[0])
        projections.append(xr.concat(per_window_projection, "window_ms", join="outer"))
        densities.append(per_window_density)
    plot = xr.Dataset({
        "projection": xr.concat(projections, "source"),
        "angle_density": (("source", "window_ms", "angle_bin"), np.asarray(densities)),
    }).assign_coords(source=list(sources), window_ms=[round(w * 1e3, 6) for w in windows],
                     angle_bin=0.5 * (edges[:-1] + edges[1:]))
    plot["angle_bin"].attrs["units"] = "rad"
    return pd.DataFrame(rows), plot


def soft_normalised(rates: xr.DataArray, offset: float | None) -> xr.DataArray:
    """``rates`` (condition, time, unit) with each unit divided by its range over all
    conditions and times plus ``offset`` (:func:`motorloop.preprocess.spikes.soft_normalise`);
    unchanged when ``offset`` is None."""
    rates = rates.transpose("condition", "time", "unit")
    if offset is None:
        return rates
    return rates.copy(data=soft_normalise(rates.values, float(offset)))


def _check_windows(times: np.ndarray, onset: float, windows: Sequence[float]) -> None:
    """Every window inside the data: a window cut short by the data's end would be fitted on
    less than it says. Samples stand for bins of one time step around them."""
    half = 0.5 * float(times[1] - times[0]) if times.size > 1 else 0.0
    start, end = times[0] - half, times[-1] + half
    tolerance = 1e-6 * max(half, 1e-12)
    if onset < start - tolerance:
        raise ValueError(f"onset: {onset:g} lies before the data, which start at {start:g}")
    for window in windows:
        if onset + window > end + tolerance:
            raise ValueError(f"windows: onset + {window:g} = {onset + window:g} ends after the "
                             f"data, which end at {end:g}")


def _row(source, window, fit, condition, speed, split, result) -> dict:
    return {"source": source, "window_ms": round(window * 1e3, 6), "fit": fit,
            "condition": "" if condition is None else str(condition), "speed_hz": speed,
            "split": str(split), **jpca_scores(result)}
