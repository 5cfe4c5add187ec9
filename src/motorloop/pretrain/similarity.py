"""A model's activity against every recorded session of its task (P1 §2.3): CCA (the score is
the CC-AUC) or DSA (the angular score), one row per session."""

from __future__ import annotations

import logging
from collections.abc import Mapping

import numpy as np
import xarray as xr

from motorloop.compare import compare
from motorloop.errors import InputError

log = logging.getLogger("motorloop")
MIN_UNITS = 10  # CCA of P1 keeps 10 PCs per dataset


def check_activity(ds: xr.Dataset, min_units: int = MIN_UNITS, source: str = "activity") -> None:
    """Raise ``ValueError`` unless ``ds['rates']`` is (condition, time, unit) with enough units.

    The CCA of P1 keeps 10 PCs per dataset, so a dataset (model or recording, after unit
    filtering) with fewer than ``min_units`` units cannot be compared.
    """
    if "rates" not in ds:
        raise ValueError(f"{source}: no 'rates' variable")
    dims = tuple(ds["rates"].dims)
    if dims != ("condition", "time", "unit"):
        raise ValueError(f"{source}: rates has dims {dims}, expected ('condition', 'time', 'unit')")
    if ds.sizes["unit"] < min_units:
        raise ValueError(f"{source}: {ds.sizes['unit']} units, at least {min_units} are needed "
                         "(CCA keeps 10 PCs)")


def _unlabelled(rates: xr.DataArray) -> xr.DataArray:
    """Rates without condition and unit labels: model and recording label them differently, so
    conditions pair by position."""
    return rates.reset_coords(drop=True).drop_vars(["condition", "unit"], errors="ignore")


def _session_rates(source: str, session: xr.Dataset, model: xr.Dataset,
                   method: str) -> xr.DataArray:
    """A session's rates, checked for a comparison with the model's by ``method``.

    Raises
    ------
    InputError
        Naming ``source`` and ``rates``: too few units, or (CCA, which pairs conditions and
        times) another number of conditions or times than the model's.
    """
    try:
        check_activity(session, source=source)
    except ValueError as exc:
        raise InputError(source, "rates", str(exc).split(": ", 1)[-1]) from exc
    a, b = model["rates"], session["rates"]
    if method == "cca" and (a.sizes["condition"], a.sizes["time"]) != (
            b.sizes["condition"], b.sizes["time"]):
        raise InputError(source, "rates", f"CCA pairs conditions and times: the model has "
                         f"{a.sizes['condition']} x {a.sizes['time']}, the session "
                         f"{b.sizes['condition']} x {b.sizes['time']}")
    return b


def model_vs_sessions(method: str, model: xr.Dataset, sessions: Mapping[str, xr.Dataset],
                      options: dict) -> xr.Dataset:
    """Score the model's activity against each session's.

    Parameters
    ----------
    method : str
        ``cca`` or ``dsa`` (:func:`motorloop.compare.compare`).
    model : xarray.Dataset
        The model's activity (``rates`` over condition, time, unit; attributes ``model`` and
        ``family``).
    sessions : mapping
        Source (the file, named by errors) -> a session's activity (``rates``; attributes
        ``subject`` and ``session``).
    options : dict
        Options of the method.

    Returns
    -------
    xarray.Dataset
        Over ``session``: ``subject`` and ``score`` (CC-AUC for CCA, the DSA score otherwise),
        and for CCA the ``canonical_correlation`` curve over ``cc`` (1, 2, ...). Attributes
        ``method``, ``model``, ``family``.

    Raises
    ------
    InputError
        Naming a session's source whose rates cannot be compared with the model's.
    """
    rows = []
    for source, session in sessions.items():
        rates = _session_rates(source, session, model, method)
        result, summary = compare(method, _unlabelled(model["rates"]), _unlabelled(rates),
                                  **options)
        row = {"subject": session.attrs["subject"],
               "score": summary["auc"] if method == "cca" else summary["score"]}
        if method == "cca":
            row["canonical_correlation"] = result["canonical_correlation"].values
        rows.append((session.attrs["session"], row))
        log.info("%s %s vs %s: %.4f", method, model.attrs["model"], rows[-1][0],
                 row["score"])
    names = [name for name, _ in rows]
    ds = xr.Dataset({"subject": ("session", [r["subject"] for _, r in rows]),
                     "score": ("session", [r["score"] for _, r in rows])},
                    coords={"session": names})
    if method == "cca":
        ds["canonical_correlation"] = (("session", "cc"),
                                       np.stack([r["canonical_correlation"] for _, r in rows]))
        ds = ds.assign_coords(cc=np.arange(1, ds.sizes["cc"] + 1))
    ds.attrs.update(method=method, model=model.attrs["model"], family=model.attrs["family"])
    return ds
