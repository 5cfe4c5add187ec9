"""Steps of the P2 test-time ablations (Almani et al. §2.6, Fig. 4): a trained µSim controller
run on every recorded speed with observation channels or its recurrent connections removed, scored
by its kinematic MSE and the jPCA of its RNN activity; and Figure 4.

An ablation is a copy of the trained policy
(:func:`motorloop.models.musim_controller.ablated_policy`: removed channels fed 0, or ``W_hh``
zeroed) simulated in the environment of :func:`motorloop.steps.musim.simulate_musim`, with its
seed. The intact controller takes the same path with nothing removed, so its run is
``simulate_musim``'s exactly.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
import xarray as xr

from motorloop.errors import InputError
from motorloop.io.artifacts import read_artifact, write_artifact, write_table
from motorloop.steps._common import attrs_for
from motorloop.steps._musim import activity_dataset, condition_speeds, read_recordings, recorded_env

__all__ = ["ablate_musim", "plot_musim_fig4"]  # the steps, one per rule

log = logging.getLogger("motorloop")

INTACT = "intact"
RECURRENT = "recurrent"  # the part of an ablation that is the RNN's W_hh, not a channel
_CONFIG = "musim.ablations"
# what each ablation changes; the target, the speeds and the splits are the same for all
_PER_RUN = ("rates", "hand_pos", "hand", "excitation", "distance", "reward")
_NEURAL = ("ablation", "condition", "time", "unit")


def _ablation_plan(removed: Mapping[str, Sequence[str]],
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


def _policy(path, env):
    """The trained policy of a checkpoint, checked against the environment's observation."""
    from motorloop.train.sac import policy_from_checkpoint

    try:
        policy = policy_from_checkpoint(path)
    except (ValueError, RuntimeError) as exc:
        raise InputError(path, "agent.policy", str(exc)) from exc
    if policy.n_obs != env.observation_space.shape[0]:
        raise InputError(path, "dims.n_obs", f"the controller observes {policy.n_obs} values, "
                         f"the environment gives {env.observation_space.shape[0]}")
    return policy


def _stacked(runs: Mapping[str, xr.Dataset], removed: Mapping[str, Sequence[str]]) -> xr.Dataset:
    """The runs side by side along ``ablation``; what they share is kept once."""
    names = pd.Index(list(runs), name="ablation")
    ds = runs[INTACT].drop_vars(list(_PER_RUN))
    for var in _PER_RUN:
        ds[var] = xr.concat([runs[n][var] for n in names], dim=names)
    ds["removed"] = ("ablation", [" ".join(removed.get(n, [])) or "nothing" for n in names])
    return ds


def _window_ms(settings: Mapping, width_ms: float) -> list[float]:
    onset = float(settings["onset_ms"])
    return [onset, onset + float(width_ms)]


def _jpca_fits(rates: xr.DataArray, settings: Mapping) -> dict:
    """(ablation, window ms) -> the jPCA of that run's activity over all speeds, or the reason
    it cannot be fitted (e.g. activity that settles at a fixed point spans fewer than n_pcs
    dimensions). Each run's rates are soft-normalised over that run as Fig. 2's jPCA does
    (``soft_norm_offset``), so the intact row is Fig. 2's pooled fit of the same controller."""
    from motorloop.compare import compare
    from motorloop.musim.dynamics import soft_normalised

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
    from motorloop.musim.cycling import SPLITS
    from motorloop.train.musim_rollout import kinematic_mse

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


_JPCA_UNITS = {"jpc_variance": "fraction", "pc_variance": "fraction", "r2_skew": "R2",
               "r2_best": "R2", "angle_circular_mean": "rad", "mean_cos_to_pi_over_2": "cos",
               "top_plane_hz": "Hz"}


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


def _ablation_table(activity: xr.Dataset, fits: Mapping) -> pd.DataFrame:
    """The ablations table (long format): kinematic MSE rows, then jPCA rows.

    Columns ``ablation, removed, metric, split, window_ms, value, units, note``.
    """
    table = pd.concat([_kinematic_rows(activity), _jpca_rows(fits)], ignore_index=True)
    removed = dict(zip(activity["ablation"].values, activity["removed"].values))
    table.insert(1, "removed", table.ablation.map(removed))
    return table


# ---------------------------------------------------------------------------------------------
# steps


def ablate_musim(inputs, outputs, params):
    """The configured controller intact and with each ablation on every recorded speed: the
    activity of every run (``ablation`` x condition x time x unit) and the ablations table."""
    from motorloop.models.musim_controller import ablated_policy
    from motorloop.musim.cycling import speed_splits
    from motorloop.train.musim_rollout import simulate

    settings = params["ablations"]
    recordings = read_recordings(inputs.recordings)
    speeds = condition_speeds(recordings, params["task"], inputs.recordings)
    splits = speed_splits(speeds, params["task"]["train_speeds"])
    env = recorded_env(recordings, speeds, params["env"], inputs.recordings)
    plan = _ablation_plan(settings["removed"], env.obs_slices)
    policy = _policy(inputs.model, env)
    runs = {}
    for name, (slots, recurrent) in plan.items():
        sim = simulate(ablated_policy(policy, slots, recurrent), env, seed=params["seed"])
        runs[name] = activity_dataset(sim, recordings, speeds, splits, params["env"])
        log.info("%s (%d observation slots fed 0%s)", name, slots.size,
                 ", W_hh = 0" if recurrent else "")
    activity = _stacked(runs, settings["removed"])
    activity.attrs.update(model=settings["controller"], task="cycling",
                          recordings=params["session"])
    table = _ablation_table(activity, _jpca_fits(activity["rates"], settings["jpca"]))
    for row in table[(table.metric == "kinematic_mse") & (table.split == "all")].itertuples():
        log.info("%s: kinematic MSE %.3g cm2", row.ablation, row.value)
    for row in table[table.metric == "jpc_variance"].itertuples():
        log.info("%s, %g ms: jPC plane 1 variance %.3f %s", row.ablation, row.window_ms,
                 row.value, row.note)
    provenance = attrs_for("ablate_musim", params, inputs)
    write_artifact(activity, outputs.activity, provenance)
    ds = xr.Dataset.from_dataframe(table.rename_axis("row"))
    ds["value"].attrs["description"] = "in the row's units; NaN where note says why"
    write_table(ds, outputs.csv, outputs.nc, provenance)


def plot_musim_fig4(inputs, outputs, params):
    """Fig. 4: hand paths, kinematic MSE, jPC-plane trajectories, jPC variance and
    state-derivative angles of the intact and ablated controller."""
    from motorloop.musim.figures.ablation import fig4_data, plot_fig4
    from motorloop.figures.style import save_figure

    activity = read_artifact(inputs.activity, dims={"rates": _NEURAL,
                                                    "hand": ("ablation", "condition", "time",
                                                             "axis")})
    speeds = [int(c) for c in params["figure_speeds"]]
    if not all(0 <= c < activity.sizes["condition"] for c in speeds):
        raise InputError("config", f"{_CONFIG}.figure_speeds", f"{speeds}: need condition "
                         f"indices below {activity.sizes['condition']}")
    table = read_artifact(inputs.table, dims={"value": ("row",)}).to_dataframe()
    data = fig4_data(activity, table, _jpca_fits(activity["rates"], params["jpca"]), speeds)
    write_artifact(data, outputs.data, attrs_for("plot_musim_fig4", params, inputs))
    save_figure(plot_fig4(data), outputs.png)
