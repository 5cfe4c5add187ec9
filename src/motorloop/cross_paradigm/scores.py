"""Score any model's activity against a recording with the four metrics of P1 and P2 at once.

Every row of one recording uses that recording's preprocessing (its artifact), one time window
(``window_s``, on the recording's time axis) and one set of metric options, so the rows of a
recording differ only in the activity scored. Conditions pair by position, as in P1 and P2.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import xarray as xr

from motorloop.compare import compare
from motorloop.errors import InputError

METRICS = ("cca_auc", "dsa", "procrustes", "lra_r2")
# metric -> (compare method, summary key): the CLI's `motorloop compare` methods
_METHODS = {"cca_auc": ("cca", "auc"), "dsa": ("dsa", "score"),
            "procrustes": ("procrustes", "mean_disparity"), "lra_r2": ("lra", "r2_pooled")}
# which way is better, for readers of the table and the figure
HIGHER_IS_CLOSER = {"cca_auc": True, "dsa": False, "procrustes": False, "lra_r2": True}


def metric_options(config: Mapping) -> dict:
    """The metrics' options from a run's config: P1's CCA and DSA (``analysis``), P2's
    Procrustes and ridge LRA (``musim.analysis``), the LRA mode of ``cross_paradigm``."""
    analysis, musim = config["analysis"], config["musim"]["analysis"]
    return {"cca": {"n_components": analysis["cca"]["n_components"]},
            "dsa": {k: v for k, v in analysis["dsa"].items() if k != "epoch_ms"},
            "procrustes": {"equalise": musim["procrustes_equalise"]},
            "lra": {"mode": config["cross_paradigm"]["lra_mode"], "alpha": musim["ridge_alpha"]}}


def score_on_recording(rates: xr.DataArray, recording: xr.DataArray, window_s, options: Mapping,
                       sources) -> dict[str, float]:
    """:func:`score` of ``rates`` against ``recording`` on the recording's window.

    ``sources`` (model, recording) name the files in errors."""
    times = recording_window(recording, window_s, sources[1])
    return score(on_recording(rates, recording, times, sources[0]),
                 on_recording(recording, recording, times, sources[1]), options)


def recording_window(recording: xr.DataArray, window_s, source) -> np.ndarray:
    """The recording's time points inside ``window_s`` ([start, stop] s, either null = open).

    Raises
    ------
    InputError
        Naming ``source`` and ``time`` when fewer than two time points fall inside.
    """
    start, stop = window_s
    time = recording["time"].values
    inside = np.ones(time.size, dtype=bool)
    if start is not None:
        inside &= time >= start - 1e-9
    if stop is not None:
        inside &= time <= stop + 1e-9
    if inside.sum() < 2:
        raise InputError(source, "time", f"fewer than 2 time points inside cross_paradigm."
                         f"window_s {list(window_s)} (the recording spans {time[0]:g} to "
                         f"{time[-1]:g} s)")
    return time[inside]


def on_recording(rates: xr.DataArray, recording: xr.DataArray, times: np.ndarray,
                 source) -> xr.DataArray:
    """``rates`` at the recording's window ``times``, unlabelled but for time, so that
    conditions and units pair by position.

    Raises
    ------
    InputError
        Naming ``source``: another number of conditions than the recording's, or a time axis
        without the window's time points.
    """
    if rates.sizes["condition"] != recording.sizes["condition"]:
        raise InputError(source, "condition", f"{rates.sizes['condition']} conditions; the "
                         f"recording has {recording.sizes['condition']}, paired by position")
    own = rates["time"].values
    index = np.searchsorted(own, times)
    found = (index < own.size) & np.isclose(own[np.minimum(index, own.size - 1)], times,
                                            rtol=0, atol=1e-6)
    if not found.all():
        raise InputError(source, "time", f"no time point at {times[~found][0]:g} s of the "
                         f"recording's window ({times[0]:g} to {times[-1]:g} s)")
    selected = rates.transpose("condition", "time", "unit").isel(time=index)
    return xr.DataArray(selected.values, dims=("condition", "time", "unit"),
                        coords={"time": times})


def score(model: xr.DataArray, recording: xr.DataArray, options: Mapping) -> dict[str, float]:
    """The four metrics of ``model`` against ``recording`` (both on the same window).

    Parameters
    ----------
    model, recording : xarray.DataArray
        Activity (condition, time, unit) from :func:`on_recording`.
    options : mapping
        Per compare method (``cca``, ``dsa``, ``procrustes``, ``lra``) its options
        (:func:`motorloop.compare.compare`).

    Returns
    -------
    dict
        ``cca_auc`` (CC-AUC of the top PCs; higher is closer), ``dsa`` (the DSA score; lower is
        closer), ``procrustes`` (mean disparity per condition; lower is closer), ``lra_r2``
        (ridge from the model's units to the recorded units, pooled R²; higher is closer).
    """
    out = {}
    for metric, (method, key) in _METHODS.items():
        _, summary = compare(method, model, recording, **dict(options.get(method) or {}))
        out[metric] = float(summary[key])
    return out


def trial_halves(conditions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two disjoint trial masks, alternating within each condition (1st, 3rd, ... and 2nd,
    4th, ... trial of a condition), so both halves hold every condition.

    Raises
    ------
    ValueError
        When a condition has fewer than 2 trials.
    """
    conditions = np.asarray(conditions)
    first = np.zeros(conditions.size, dtype=bool)
    for condition in np.unique(conditions):
        trials = np.flatnonzero(conditions == condition)
        if trials.size < 2:
            raise ValueError(f"condition {condition} has {trials.size} trial; split halves "
                             "need 2")
        first[trials[::2]] = True
    return first, ~first
