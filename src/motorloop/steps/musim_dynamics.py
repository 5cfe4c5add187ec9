"""Steps of the P2 population dynamics and Figure 2: jPCA and stacked ellipses of a simulated
controller's RNN activity next to the recorded cycling neurons, then the figure.

The controller is a wildcard of the rules: any activity file in the schema of
:func:`motorloop.steps.musim.simulate_musim` (``rates`` (condition, time, unit), ``speed_hz`` and
``split`` per condition, the recordings' conditions and time grid) is analysed the same way, so
a new controller (e.g. ``activity/nusim.nc``) needs no new rule. The recorded neurons are
analysed in every controller's run too, on the controller's time grid, so that each output
compares the two.
"""

from __future__ import annotations

import logging

import xarray as xr

from motorloop.errors import InputError
from motorloop.io.artifacts import read_artifact, write_artifact, write_table
from motorloop.musim.activity import check_finite, on_activity_grid
from motorloop.steps._common import attrs_for

__all__ = ["ellipses_musim", "jpca_musim", "plot_musim_fig2"]  # the steps, one per rule

log = logging.getLogger("motorloop")

RECORDED = "recorded"
_NEURAL = ("condition", "time", "unit")


def _sources(inputs, controller: str) -> tuple[dict[str, xr.DataArray], xr.Dataset]:
    """The controller's rates and the recorded rates on its grid, checked; and its activity."""
    activity = read_artifact(inputs.activity, dims={"rates": _NEURAL, "speed_hz": ("condition",),
                                                    "split": ("condition",)})
    recordings = read_artifact(inputs.recordings, dims={"rates": _NEURAL})
    recordings = on_activity_grid(activity, recordings, (inputs.activity, inputs.recordings))
    check_finite(activity["rates"].values, inputs.activity, "rates")
    check_finite(recordings["rates"].values, inputs.recordings, "rates")
    return {controller: activity["rates"], RECORDED: recordings["rates"]}, activity


def _config_error(block: str, exc: ValueError, inputs) -> InputError:
    """An analysis the data cannot support (a window past the data, too few units...)."""
    return InputError(f"config musim.{block} on {inputs.activity}", "rates", str(exc))


def jpca_musim(inputs, outputs, params):
    """jPCA (P2 §3.15) of a controller's RNN and of the recorded neurons, per window, per speed
    and pooled: the table, and the pooled fits' jPC-plane trajectories and angle densities."""
    from motorloop.musim.dynamics import cycling_jpca

    settings = params["jpca"]
    sources, activity = _sources(inputs, params["controller"])
    try:
        table, plot = cycling_jpca(
            sources, activity["speed_hz"].values, activity["split"].values,
            onset=params["onset_ms"] / 1e3, windows=[w / 1e3 for w in settings["windows_ms"]],
            n_pcs=settings["n_pcs"],
            subtract_cross_condition_mean=settings["subtract_cross_condition_mean"],
            soft_norm_offset=settings["soft_norm_offset"], angle_bins=settings["angle_bins"])
    except ValueError as exc:
        raise _config_error("jpca", exc, inputs) from exc
    table["meets_pc_variance"] = table.pc_variance >= settings["min_pc_variance"]
    for row in table[table.fit == "pooled"].itertuples():
        log.info("%s %g ms pooled: top %d PCs hold %.1f%% of the variance%s; jPC1 %.1f%%; "
                 "R2 skew %.3f / best %.3f; mean angle %.2f rad", row.source, row.window_ms,
                 settings["n_pcs"], 100 * row.pc_variance,
                 "" if row.meets_pc_variance else f" (paper: >= {settings['min_pc_variance']})",
                 100 * row.jpc1_variance, row.r2_skew, row.r2_best, row.angle_mean)
    attrs = attrs_for("jpca_musim", params, inputs)
    write_table(xr.Dataset.from_dataframe(table.rename_axis("row")), outputs.csv, outputs.nc,
                attrs)
    write_artifact(plot, outputs.plot, attrs)


def ellipses_musim(inputs, outputs, params):
    """Stacked elliptical trajectories (P2 Fig. 2m) of a controller's RNN and of the recorded
    neurons: rotation plane, speed axis and the cycle-averaged loops in them."""
    from motorloop.analysis.ellipses import stacked_ellipses
    from motorloop.musim.dynamics import soft_normalised

    settings = params["ellipses"]
    sources, activity = _sources(inputs, params["controller"])
    results = []
    for name, rates in sources.items():
        try:
            result = stacked_ellipses(soft_normalised(rates, settings["soft_norm_offset"]),
                                      activity["speed_hz"].values, params["onset_ms"] / 1e3,
                                      settings["phase_bins"])
        except ValueError as exc:
            raise _config_error("ellipses", exc, inputs) from exc
        log.info("%s: centres on the speed axis R2 %.3f, plane holds %.1f%% of the within-cycle "
                 "variance", name, float(result["speed_r2"]), 100 * float(result["plane_variance"]))
        results.append(result)
    # the two sources have their own units: their axes in unit space stay out of the file
    per_source = [r.drop_vars(["speed_axis", "plane_basis", "unit", "speed_hz", "n_cycles"])
                  for r in results]
    ds = xr.concat(per_source, "source").assign_coords(source=list(sources))
    ds["speed_hz"], ds["n_cycles"] = results[0]["speed_hz"], results[0]["n_cycles"]
    ds["split"] = ("condition", activity["split"].values)
    write_artifact(ds, outputs[0], attrs_for("ellipses_musim", params, inputs))


def _table(path, value: str):
    """A table artifact (``row`` dim) as a DataFrame."""
    return read_artifact(path, dims={value: ("row",)}).to_dataframe()


def plot_musim_fig2(inputs, outputs, params):
    """Fig. 2: hand paths, kinematic MSE, CCA and LRA R², jPC planes, angle distributions and
    stacked ellipses of the µSim controller next to the recorded neurons."""
    from motorloop.figures.style import save_figure
    from motorloop.musim.figures.cycling import fig2_data, plot_fig2

    hand = ("condition", "time", "hand_pos_channel")
    activity = read_artifact(inputs.activity, dims={"hand_pos": hand, "speed_hz": ("condition",),
                                                    "split": ("condition",)})
    recordings = read_artifact(inputs.recordings, dims={"hand_pos": hand})
    recordings = on_activity_grid(activity, recordings, (inputs.activity, inputs.recordings))
    ellipses = read_artifact(inputs.ellipses, dims={
        "projection": ("source", "condition", "phase", "ellipse_axis")})
    jpca_plot = read_artifact(inputs.jpca_plot, dims={
        "projection": ("source", "window_ms", "condition", "time", "plane_axis")})
    kinematics = _table(inputs.kinematics, "trained")
    # the table holds every controller (evaluate_musim); the figure shows this simulation's
    kinematics = kinematics[kinematics.controller == activity.attrs["model"]]
    data = fig2_data(activity, recordings, kinematics,
                     _table(inputs.neural_fit, "score"), _table(inputs.jpca, "r2_skew"),
                     jpca_plot, ellipses)
    write_artifact(data, outputs.data, attrs_for("plot_musim_fig2", params, inputs))
    save_figure(plot_fig2(data), outputs.png)
