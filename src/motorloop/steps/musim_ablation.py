"""Steps of the P2 test-time ablations (Almani et al. §2.6, Fig. 4): a trained µSim controller
run on every recorded speed with observation channels or its recurrent connections removed
(:mod:`motorloop.musim.ablation`), and Figure 4.

The ablations run in the environment of :func:`motorloop.steps.musim.simulate_musim`, with its
seed, so that the intact run is ``simulate_musim``'s exactly.
"""

from __future__ import annotations

import logging

import xarray as xr

from motorloop.errors import InputError
from motorloop.io.artifacts import read_artifact, write_artifact, write_table
from motorloop.steps._common import attrs_for
from motorloop.steps._musim import read_policy, read_recordings

__all__ = ["ablate_musim", "plot_musim_fig4"]  # the steps, one per rule

log = logging.getLogger("motorloop")

_NEURAL = ("ablation", "condition", "time", "unit")


def ablate_musim(inputs, outputs, params):
    """The configured controller intact and with each ablation on every recorded speed: the
    activity of every run (``ablation`` x condition x time x unit) and the ablations table."""
    from motorloop.musim.ablation import ablation_activity, ablation_plan, ablation_table, jpca_fits
    from motorloop.musim.cycling import condition_splits
    from motorloop.musim.environments import check_observation, recorded_env
    from motorloop.steps.musim import env_for_recordings

    settings = params["ablations"]
    recordings = read_recordings(inputs.recordings)
    speeds, splits = condition_splits(recordings, params["task"], inputs.recordings)
    block = env_for_recordings(params["env"], recordings)
    env = recorded_env(recordings, speeds, block, inputs.recordings)
    plan = ablation_plan(settings["removed"], env.obs_slices)
    policy = read_policy(inputs.model)
    check_observation(policy, env, inputs.model)
    activity = ablation_activity(policy, env, plan, settings["removed"], params["seed"],
                                 recordings, speeds, splits, block)
    activity.attrs.update(model=settings["controller"], task="cycling",
                          recordings=params["session"])
    table = ablation_table(activity, jpca_fits(activity["rates"], settings["jpca"]))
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
    from motorloop.figures.style import save_figure
    from motorloop.musim.ablation import jpca_fits
    from motorloop.musim.figures.ablation import fig4_data, plot_fig4

    activity = read_artifact(inputs.activity, dims={"rates": _NEURAL,
                                                    "hand": ("ablation", "condition", "time",
                                                             "axis")})
    speeds = [int(c) for c in params["figure_speeds"]]
    if not all(0 <= c < activity.sizes["condition"] for c in speeds):
        raise InputError("config", "musim.ablations.figure_speeds", f"{speeds}: need condition "
                         f"indices below {activity.sizes['condition']}")
    table = read_artifact(inputs.table, dims={"value": ("row",)}).to_dataframe()
    data = fig4_data(activity, table, jpca_fits(activity["rates"], params["jpca"]), speeds)
    write_artifact(data, outputs.data, attrs_for("plot_musim_fig4", params, inputs))
    save_figure(plot_fig4(data), outputs.png)
