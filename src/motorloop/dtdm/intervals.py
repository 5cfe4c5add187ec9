"""Confidence intervals of the P3 statistics that the paper reports, so that a run can say
whether it recovers the paper's value (``within_ci`` of the statistics table).

Subjects are the resampling unit (a cluster bootstrap): the states and distances of one
subject are not independent of each other, the subjects are. Each interval is a percentile
interval of ``n_boot`` resamples of the subjects with replacement; the R² of the relations,
whose RANSAC fit is too slow to repeat, gets the Fisher-z interval of the correlation.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import xarray as xr
from scipy import stats

from motorloop.stats.bootstrap import check_level
from motorloop.stats.rank_tests import _ad_tabulated

__all__ = ["bootstrap_interval", "r2_interval", "state_ad_intervals", "ttest_intervals",
           "weibull_intervals"]


def bootstrap_interval(statistic, n_items: int, n_boot: int, confidence_level: float,
                       seed: int) -> np.ndarray:
    """Percentile interval of ``statistic(indices)`` over resamples of ``n_items`` with replacement.

    Parameters
    ----------
    statistic : callable
        ``statistic(indices) -> array`` of one or more values; indices of the resampled items.
    n_items : int
        Items (subjects) to resample, at least 2.
    n_boot : int
        Resamples, at least 2.
    confidence_level : float
        In (0, 1).
    seed : int

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        Lower and upper bound per value of the statistic (NaN resamples left out).
    """
    confidence_level = check_level(confidence_level, "confidence_level")
    if n_items < 2 or n_boot < 2:
        raise ValueError(f"bootstrap: need at least 2 items and 2 resamples, got {n_items} "
                         f"and {n_boot}")
    rng = np.random.default_rng(seed)
    boot = np.array([statistic(rng.integers(0, n_items, n_items)) for _ in range(int(n_boot))],
                    dtype=float)
    tail = 100 * (1 - confidence_level) / 2
    return np.moveaxis(np.nanpercentile(boot, [tail, 100 - tail], axis=0), 0, -1)


def _fast_weibull(d: np.ndarray) -> tuple[float, float]:
    # the Newton MLE of the robot's DTDM update; scipy's fit equals it (tests) but is slower.
    # torch is imported here, as in motorloop.analysis.weibull, so that the P3 steps that draw
    # no Weibull intervals do not pay its import time (seconds a job)
    import torch

    from motorloop.analysis.weibull import fit_weibull_torch

    with torch.no_grad():
        k, lam = fit_weibull_torch(torch.as_tensor(d, dtype=torch.float64))
    return float(k), float(lam)


def weibull_intervals(distances: Mapping[str, tuple[np.ndarray, np.ndarray]],
                      subjects: Sequence[str], *, n_boot: int, confidence_level: float,
                      seed: int) -> xr.DataArray:
    """Intervals of the pooled Weibull shape and scale of the ideal and error distances.

    Returns
    -------
    xarray.DataArray
        Dims (distribution: ideal, error; parameter: shape, scale; bound: low, high).
    """
    per = [distances[s] for s in subjects]

    def statistic(idx):
        out = []
        for k in (0, 1):
            d = np.concatenate([per[i][k] for i in idx])
            out.append(_fast_weibull(d[d > 0]))
        return np.array(out)

    ci = bootstrap_interval(statistic, len(per), n_boot, confidence_level, seed)
    return xr.DataArray(ci, dims=("distribution", "parameter", "bound"),
                        coords={"distribution": ["ideal", "error"],
                                "parameter": ["shape", "scale"], "bound": ["low", "high"]})


def state_ad_intervals(samples_by_subject: Sequence[Mapping[str, np.ndarray]],
                       comparisons: Sequence[tuple[str, str, str]], *, n_boot: int,
                       confidence_level: float, seed: int) -> xr.DataArray:
    """Intervals of the k-sample Anderson-Darling A² of each state comparison.

    Parameters
    ----------
    samples_by_subject : sequence of mapping
        Per subject, its states by group (``prepost``, ``rot``, ...).
    comparisons : sequence of (name, first, second)
        As :data:`motorloop.dtdm.states.STATE_COMPARISONS`.

    Returns
    -------
    xarray.DataArray
        Dims (comparison, bound).
    """
    def a2(a, b):
        return _ad_tabulated(a, b)[0] if a.size >= 2 and b.size >= 2 else np.nan

    def statistic(idx):
        return np.array([a2(np.concatenate([samples_by_subject[i][first] for i in idx]),
                            np.concatenate([samples_by_subject[i][second] for i in idx]))
                         for _, first, second in comparisons])

    ci = bootstrap_interval(statistic, len(samples_by_subject), n_boot, confidence_level, seed)
    return xr.DataArray(ci, dims=("comparison", "bound"),
                        coords={"comparison": [c[0] for c in comparisons],
                                "bound": ["low", "high"]})


def ttest_intervals(subject_mean: xr.DataArray, bins: xr.Dataset, *, n_boot: int,
                    confidence_level: float, seed: int) -> xr.DataArray:
    """Intervals of the paired t of W_i^b vs W_e^b means, pre-lift and lift bins.

    Parameters
    ----------
    subject_mean : xarray.DataArray
        (subject, distribution, fir_bin) of one ROI set.
    bins : xarray.Dataset
        With ``is_pre_lift_bin`` and ``is_lift_bin`` over ``fir_bin``.

    Returns
    -------
    xarray.DataArray
        Dims (bin_set: pre_lift, lift; bound).
    """
    sets = {}
    for name, mask in (("pre_lift", bins["is_pre_lift_bin"]), ("lift", bins["is_lift_bin"])):
        m = subject_mean.sel(fir_bin=bins["fir_bin"].values[mask.values]).mean("fir_bin")
        sets[name] = (m.sel(distribution="ideal").values - m.sel(distribution="error").values)

    def statistic(idx):
        out = []
        for diff in sets.values():
            d = diff[idx]
            sd = d.std(ddof=1)
            out.append(d.mean() / (sd / np.sqrt(d.size)) if sd > 0 else np.nan)
        return np.array(out)

    ci = bootstrap_interval(statistic, subject_mean.sizes["subject"], n_boot, confidence_level,
                            seed)
    return xr.DataArray(ci, dims=("bin_set", "bound"),
                        coords={"bin_set": list(sets), "bound": ["low", "high"]})


def r2_interval(r2: float, n: int, confidence_level: float) -> tuple[float, float]:
    """Fisher-z interval of R² read as a squared correlation (r = sqrt(R²) >= 0) of n pairs.

    Returns (NaN, NaN) for fewer than 4 pairs or a non-finite R²; a negative R² (a RANSAC
    line worse than the mean) is clipped to 0.
    """
    confidence_level = check_level(confidence_level, "confidence_level")
    if n < 4 or not np.isfinite(r2):
        return float("nan"), float("nan")
    r = np.sqrt(np.clip(r2, 0.0, 1.0 - 1e-12))
    half = stats.norm.ppf(0.5 + confidence_level / 2) / np.sqrt(n - 3)
    low, high = np.tanh(np.arctanh(r) - half), np.tanh(np.arctanh(r) + half)
    low = max(low, 0.0)
    return float(low ** 2), float(high ** 2)
