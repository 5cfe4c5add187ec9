"""Benchmark: vectorised session bootstrap vs a Python loop over scipy.stats.bootstrap.

The Table 3 set: 6 rows (Monkey + five models) x 2 monkeys x 5 sessions, B = 10 000. Both sides
compute, for every cell, the percentile 95 % CI of the mean, and the paired delta against the
Monkey row with its percentile CI and two-sided bootstrap p.

Run: ``python bench/bench_bootstrap.py``. Prints ours, reference and their ratio (best of repeats).
"""

from __future__ import annotations

import time

import numpy as np
import xarray as xr
from scipy import stats

from motorloop.stats.bootstrap import bootstrap_p_value, paired_bootstrap

N_BOOT = 10_000
MODELS = ["Monkey", "SR Dense", "SR Moderate", "SR Sparse", "CO Multi", "CO Single"]


def table3_like(seed: int = 0) -> xr.DataArray:
    """Per-session CCA-AUC values shaped (model, monkey, session) = (6, 2, 5)."""
    rng = np.random.default_rng(seed)
    return xr.DataArray(rng.normal(7.0, 0.3, size=(6, 2, 5)), dims=("model", "monkey", "session"),
                        coords={"model": MODELS, "monkey": ["C", "M"]})


def ours(table: xr.DataArray) -> xr.Dataset:
    return paired_bootstrap(table, table.sel(model="Monkey"), n_boot=N_BOOT, seed=1)


def _mean(x, axis):
    return np.mean(x, axis=axis)


def _mean_diff(a, b, axis):
    return np.mean(a - b, axis=axis)


def reference(table: xr.DataArray) -> np.ndarray:
    """Same outputs from one scipy.stats.bootstrap call per cell and quantity."""
    rng = np.random.default_rng(1)
    out = np.empty((table.sizes["model"], table.sizes["monkey"], 5))
    for i in range(table.sizes["model"]):
        for j in range(table.sizes["monkey"]):
            x = table.values[i, j]
            r = table.sel(model="Monkey").values[j]
            mean = stats.bootstrap((x,), _mean, n_resamples=N_BOOT, method="percentile",
                                   vectorized=True, rng=rng)
            delta = stats.bootstrap((x, r), _mean_diff, paired=True, n_resamples=N_BOOT,
                                    method="percentile", vectorized=True, rng=rng)
            p = bootstrap_p_value(delta.bootstrap_distribution, np.mean(x - r))
            out[i, j] = (*mean.confidence_interval, *delta.confidence_interval, p)
    return out


def best_time(func, arg, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        func(arg)
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    table = table3_like()
    ours(table), reference(table)  # warm up imports and caches
    t_ours = best_time(ours, table, repeats=7)
    t_ref = best_time(reference, table, repeats=3)
    ds, ref = ours(table), reference(table)
    gap = np.max(np.abs(ds["ci_high"].values - ref[..., 1]))
    print(f"Table 3 set: 6 x 2 x 5, B = {N_BOOT}")
    print(f"ours (motorloop.stats.paired_bootstrap): {t_ours * 1e3:8.1f} ms")
    print(f"reference (loop over scipy.stats.bootstrap, 24 calls): {t_ref * 1e3:8.1f} ms")
    print(f"ratio reference / ours: {t_ref / t_ours:6.1f}x  (under 1 s: {t_ours < 1.0})")
    print(f"largest |ci_high difference| (Monte-Carlo): {gap:.4f}")


if __name__ == "__main__":
    main()
