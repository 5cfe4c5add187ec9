"""The P2 test-time ablations (Almani et al. §2.6, Fig. 4): a trained µSim controller run on every
recorded speed with observation channels or its recurrent connections removed, scored by its
kinematic MSE and the jPCA of its RNN activity.

An ablation is a copy of the trained policy
(:func:`motorloop.models.musim_controller.ablated_policy`: removed channels fed 0, or ``W_hh``
zeroed) simulated in the environment of the trained controller's own simulation, with its seed.
The intact controller takes the same path with nothing removed, so its run is that simulation
exactly.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
import xarray as xr

from motorloop.compare import compare
from motorloop.errors import InputError
from motorloop.models.musim_controller import ablated_policy
from motorloop.musim.activity import activity_dataset
from motorloop.musim.cycling import SPLITS
from motorloop.musim.dynamics import soft_normalised
from motorloop.train.musim_rollout import kinematic_mse, simulate

__all__ = ["INTACT", "RECURRENT", "ablation_activity", "ablation_plan", "ablation_table",
           "jpca_fits"]

log = logging.getLogger("motorloop")

INTACT = "intact"
RECURRENT = "recurrent"  # the part of an ablation that is the RNN's W_hh, not a channel
_CONFIG = "musim.ablations"
# what each ablation changes; the target, the speeds and the splits are the same for all
_PER_RUN = ("rates", "hand_pos", "hand", "excitation", "distance", "reward")
_JPCA_UNITS = {"jpc_variance": "fraction", "pc_variance": "fraction", "r2_skew": "R2",
               "r2_best": "R2", "angle_circular_mean": "rad", "mean_cos_to_pi_over_2": "cos",
               "top_plane_hz": "Hz"}


def ablation_plan(removed: Mapping[str, Sequence[str]],
                  obs_slices: Mapping[str, slice]) -> dict[str, tuple[np.ndarray, bool]]:
    """Ablation -> (observation slots fed 0, recurrent weights removed), ``intact`` first.

    Raises
    ------
    InputError
        Naming ``musim.ablations.removed.<name>`` for a part that is neither a channel the
        environment observes nor ``recurrent``.
    """
    plan = {INTACT: (np.array([], dtype=int), False)}
    for name, parts in removed.items():
        key = f"{_CONFIG}.removed.{name}"
        if name == INTACT:
            raise InputError("config", key, "the name is the controller without ablation")
        unknown = [p for p in parts if p != RECURRENT and p not in obs_slices]
        if unknown:
            raise InputError("config", key, f"{', '.join(unknown)}: not a channel the "
                             f"environment observes (musim.env.channels on: "
                             f"{', '.join(obs_slices)}) nor {RECURRENT!r}")
        slots = [np.arange(obs_slices[p].start, obs_slices[p].stop) for p in parts
                 if p != RECURRENT]
        plan[name] = (np.concatenate(slots) if slots else np.array([], dtype=int),
                      RECURRENT in parts)
    return plan


def _stacked(runs: Mapping[str, xr.Dataset], removed: Mapping[str, Sequence[str]]) -> xr.Dataset:
    """The runs side by side along ``ablation``; what they share is kept once."""
    names = pd.Index(list(runs), name="ablation")
    ds = runs[INTACT].drop_vars(list(_PER_RUN))
    for var in _PER_RUN:
        ds[var] = xr.concat([runs[n][var] for n in names], dim=names)
    ds["removed"] = ("ablation", [" ".join(removed.get(n, [])) or "nothing" for n in names])
    return ds


def ablation_activity(policy, env, plan: Mapping[str, tuple[np.ndarray, bool]],
                      removed: Mapping[str, Sequence[str]], seed: int, recordings: xr.Dataset,
                      speeds, splits, env_settings: dict) -> xr.Dataset:
    """The trained ``policy`` intact and with each ablation of ``plan`` (:func:`ablation_plan`
    of ``removed``) on every condition of ``env``: the runs in the recordings' schema
    (:func:`motorloop.musim.activity.activity_dataset` with ``speeds``, ``splits`` and the
    ``musim.env`` block ``env_settings``) along a leading ``ablation`` dim, with what each
    removed."""
    runs = {}
    for name, (slots, recurrent) in plan.items():
        sim = simulate(ablated_policy(policy, slots, recurrent), env, seed=seed)
        runs[name] = activity_dataset(sim, recordings, speeds, splits, env_settings)
        log.info("%s (%d observation slots fed 0%s)", name, slots.size,
                 ", W_hh = 0" if recurrent else "")
    return _stacked(runs, removed)


def _window_ms(settings: Mapping, width_ms: float) -> list[float]:
    onset = float(settings["onset_ms"])
    return [onset, onset + float(width_ms)]


def jpca_fits(rates: xr.DataArray, settings: Mapping) -> dict:
    """(ablation, window ms) -> the jPCA of that run's activity over all speeds, or the reason
    it cannot be fitted (e.g. activity that settles at a fixed point spans fewer than n_pcs
    dimensions). Each run's rates are soft-normalised over that run as Fig. 2's jPCA does
    (``soft_norm_offset``), so the intact row is Fig. 2's pooled fit of the same controller."""
    fits = {}
    for name in rates["ablation"].values:
        run = soft_normalised(rates.sel(ablation=name), settings["soft_norm_offset"])
        for width in settings["windows_ms"]:
            try:
                fits[str(name), float(width)] = compare(
                    "jpca", run, n_pcs=settings["n_pcs"],
                    epoch_ms=_window_ms(settings, width),
                    subtract_cross_condition_mean=settings["subtract_cross_condition_mean"])[0]
            except ValueError as exc:
                fits[str(name), float(width)] = str(exc)
    return fits


def _kinematic_rows(activity: xr.Dataset) -> pd.DataFrame:
    """Kinematic MSE (cm²) per ablation and split (and over all speeds), and vs intact."""
    mse = kinematic_mse(activity).transpose("ablation", "condition").to_pandas()
    splits = activity["split"].values
    groups = [s for s in SPLITS if s in set(splits)]
    means = {s: mse.loc[:, splits == s].mean(axis=1) for s in groups}
    means["all"] = mse.mean(axis=1)
    rows = []
    for split, values in means.items():
        for metric, v, units in (("kinematic_mse", values, "cm^2"),
                                 ("kinematic_mse_vs_intact", values / values[INTACT], "ratio")):
            rows.append(pd.DataFrame({"ablation": values.index, "metric": metric,
                                      "split": split, "window_ms": np.nan, "value": v.values,
                                      "units": units, "note": ""}))
    return pd.concat(rows, ignore_index=True)


def _jpca_summary(fit: xr.Dataset) -> dict[str, float]:
    """The summary numbers of one jPCA fit (metric names of :data:`_JPCA_UNITS`).

    ``jpc_variance``: fraction of the window's variance in the top jPC plane (the paper's
    "variance explained by jPCs"); ``pc_variance``: in the n_pcs PCs (paper: >= 90 %);
    ``angle_circular_mean``: radius-weighted mean angle between state and derivative in that
    plane (pi/2: rotation, pi: contraction onto a fixed point).
    """
    return {"jpc_variance": float(fit["variance_captured"].isel(plane=0)),
            "pc_variance": float(fit["pc_variance_captured"].sum()),
            "r2_skew": float(fit["r2_skew"]), "r2_best": float(fit["r2_best"]),
            "angle_circular_mean": float(fit["angle_circular_mean"]),
            "mean_cos_to_pi_over_2": float(fit["mean_cos_to_pi_over_2"]),
            "top_plane_hz": float(fit["frequency"].isel(plane=0)) / (2 * np.pi)}


def _jpca_rows(fits: Mapping) -> pd.DataFrame:
    """jPCA summaries per ablation and window; NaN with the reason where no fit exists."""
    rows = []
    for (name, width), fit in fits.items():
        failed = isinstance(fit, str)
        summary = dict.fromkeys(_JPCA_UNITS, np.nan) if failed else _jpca_summary(fit)
        for metric, value in summary.items():
            rows.append({"ablation": name, "metric": metric, "split": "all",
                         "window_ms": width, "value": value, "units": _JPCA_UNITS[metric],
                         "note": fit if failed else ""})
    return pd.DataFrame(rows)


def ablation_table(activity: xr.Dataset, fits: Mapping) -> pd.DataFrame:
    """The ablations table (long format): kinematic MSE rows, then jPCA rows.

    Parameters
    ----------
    activity : xarray.Dataset
        :func:`ablation_activity`'s runs.
    fits : mapping
        :func:`jpca_fits` of their rates.

    Returns
    -------
    pandas.DataFrame
        Columns ``ablation, removed, metric, split, window_ms, value, units, note``.
    """
    table = pd.concat([_kinematic_rows(activity), _jpca_rows(fits)], ignore_index=True)
    removed = dict(zip(activity["ablation"].values, activity["removed"].values))
    table.insert(1, "removed", table.ablation.map(removed))
    return table
