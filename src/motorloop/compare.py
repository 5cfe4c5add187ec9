"""One entry point for every dataset comparison, shared by the rules and ``motorloop compare``.

Each method takes (condition, time, unit) activity and the options of its ``config.analysis``
block, and returns the full result (``xarray.Dataset``) plus a JSON-ready summary, so a user's
command-line score and the workflow's table come from the same code with the same options.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import xarray as xr

from motorloop.errors import InputError

PAIR_METHODS = ("cca", "dsa", "procrustes", "lra")
SINGLE_METHODS = ("jpca",)
METHODS = PAIR_METHODS + SINGLE_METHODS


def load_activity(path: str | os.PathLike, time_step_s: float | None = None) -> xr.DataArray:
    """Activity (condition, time, unit) from an artifact's ``rates`` or a ``.npy`` array.

    A ``.npy`` array has no time axis; ``time_step_s`` gives it one (needed for jPCA frequencies
    in Hz), otherwise time is counted in bins.
    """
    from motorloop.io.artifacts import read_artifact

    path = Path(path)
    if path.suffix == ".npy":
        if not path.is_file():
            raise InputError(path, "file", "not found")
        values = np.load(path, allow_pickle=False)
        if values.ndim != 3:
            raise InputError(path, "array", f"expected (condition, time, unit), got shape "
                             f"{values.shape}")
        time = np.arange(values.shape[1]) * (time_step_s or 1.0)
        return xr.DataArray(values, dims=("condition", "time", "unit"),
                            coords={"time": ("time", time,
                                             {"units": "s" if time_step_s else "bin"})})
    ds = read_artifact(path, dims={"rates": ("condition", "time", "unit")})
    return ds["rates"]


def _epoch_s(epoch_ms):
    if epoch_ms is None:
        return None, None
    if len(epoch_ms) != 2:
        raise InputError("compare", "epoch_ms", f"expected [start, stop], got {epoch_ms}")
    return tuple(None if v is None else v / 1e3 for v in epoch_ms)


def compare(method: str, a: xr.DataArray, b: xr.DataArray | None = None,
            **options) -> tuple[xr.Dataset, dict]:
    """Run ``method`` on ``a`` (and ``b``) with ``options``; returns (result, summary).

    Options common to all methods: ``epoch_ms`` ([start, stop] around the alignment event, ms)
    selects a time window first. The rest go to the method's function.
    """
    if method not in METHODS:
        raise InputError("compare", "method", f"must be one of {', '.join(METHODS)}, got "
                         f"{method!r}")
    if method in PAIR_METHODS and b is None:
        raise InputError("compare", "B", f"{method} compares two datasets")
    options = dict(options)
    start, stop = _epoch_s(options.pop("epoch_ms", None))
    if method == "jpca":  # jPCA normalises over all times, then fits inside the epoch
        return _jpca(a, epoch_start=start, epoch_stop=stop, **options)
    a, b = (x.sel(time=slice(start, stop)) for x in (a, b))
    return _RUNNERS[method](a, b, **options)


def _cca(a, b, n_components=10):
    from motorloop.analysis.cca import cca_alignment

    result = cca_alignment(a, b, n_components=n_components)
    return result, {"canonical_correlation": result["canonical_correlation"].values.tolist(),
                    "auc": float(result["auc"])}


def _dsa(a, b, n_delays=5, delay_interval=2, rank=10, score_method="angular", seed=0):
    from motorloop.analysis.dsa import dsa

    result = dsa(a, b, n_delays=n_delays, delay_interval=delay_interval, rank=rank,
                 score_method=score_method, seed=seed)
    return result, {"score": float(result["score"]), "loss": float(result["loss"]),
                    "score_method": score_method}


def _procrustes(a, b, equalise="auto"):
    from motorloop.analysis.procrustes import procrustes_disparity

    result = procrustes_disparity(a, b, equalise=equalise)
    return result, {"mean_disparity": float(result["mean_disparity"]),
                    "disparity_pooled": float(result["disparity_pooled"])}


def _lra(a, b, mode="leave_one_condition_out", alpha=5e-2):
    from motorloop.analysis.lra import ridge_lra

    result = ridge_lra(a, b, mode=mode, alpha=alpha)
    return result, {"r2_pooled": float(result["r2_pooled"]),
                    "r2_per_condition": result["r2"].values.tolist()}


def _jpca(a, **options):
    from motorloop.analysis.jpca import jpca

    result = jpca(a, **options)
    frequency = result["frequency"].values
    summary = {"r2_skew": float(result["r2_skew"]), "r2_best": float(result["r2_best"]),
               "frequency": frequency.tolist(), "frequency_units": result["frequency"].attrs.get(
                   "units", ""),
               "variance_captured": result["variance_captured"].values.tolist()}
    return result, summary


_RUNNERS = {"cca": _cca, "dsa": _dsa, "procrustes": _procrustes, "lra": _lra}
