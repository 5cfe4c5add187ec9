"""Figure 8 of P3 (robot adaptation), from the output of `run_adaptation`."""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.patches import Patch

from motorloop.dtdm.adaptation import check_adaptation
from motorloop.figures.style import legend_outside, new_figure, styled

__all__ = ["fig8_data", "plot_dtdm_fig8"]

# Paper colours: red = centred model and weight, green = not updated, blue = updated.
CONTROLLERS = {
    "centred": ("centred model, centred weight", "tab:red"),
    "none": ("not updated, off-centre weight", "tab:green"),
    "mse": ("updated (MSE), off-centre weight", "tab:grey"),
    "dtdm": ("updated (DTDM), off-centre weight", "tab:blue"),
}


def fig8_data(ds: xr.Dataset) -> xr.Dataset:
    """Plot data of Figure 8.

    Top: model error per trial, one curve per arm after the switch (the shared pre-switch part
    repeated). Bottom: |roll| over a trial (deg vs s), averaged over the last ``adapt_window``
    trials of each controller: centred (last pre-switch trials) and each arm after the switch.

    Parameters
    ----------
    ds : xarray.Dataset
        Output of `motorloop.train.adaptation.run_adaptation`.

    Returns
    -------
    xarray.Dataset
        ``model_error`` (arm, trial), ``abs_roll_deg`` (controller, time), ``abs_roll_sem``
        (controller, time); attrs ``switch_trial``.
    """
    check_adaptation(ds)
    switch, window = int(ds.attrs["switch_trial"]), int(ds.attrs["adapt_window"])
    dt = float(ds.attrs.get("control_dt_s", 1.0))
    n_trials = ds.sizes["trial"]
    pre = ds["abs_roll_deg"].isel(arm=0, trial=slice(switch - window, switch))
    rows = {"centred": pre}
    for arm in ds["arm"].values:
        rows[str(arm)] = ds["abs_roll_deg"].sel(arm=arm).isel(
            trial=slice(max(switch, n_trials - window), n_trials))
    names = [c for c in CONTROLLERS if c in rows]
    mean = np.stack([rows[c].mean("trial").values for c in names])
    sem = np.stack([rows[c].std("trial", ddof=1).values / np.sqrt(rows[c].sizes["trial"])
                    if rows[c].sizes["trial"] > 1 else np.zeros(ds.sizes["step"])
                    for c in names])
    time = (ds["step"].values + 1) * dt
    return xr.Dataset(
        {"model_error": ds["model_error"],
         "abs_roll_deg": (("controller", "time"), mean),
         "abs_roll_sem": (("controller", "time"), sem)},
        coords={"controller": names, "time": ("time", time, {"units": "s"})},
        attrs={"switch_trial": switch, "window": window},
    )


@styled
def plot_dtdm_fig8(data: xr.Dataset):
    """Figure 8: model error vs trial with the switch (top), |roll| over a trial (bottom)."""
    fig, axes = new_figure(2, 1, panel_size=(6.0, 2.4))
    top, bottom = axes[0, 0], axes[1, 0]
    switch = int(data.attrs["switch_trial"])
    trial = data["trial"].values
    for arm in data["arm"].values:
        label, color = CONTROLLERS[str(arm)]
        post = trial >= switch - 1
        top.plot(trial[post], data["model_error"].sel(arm=arm).values[post], color=color,
                 label=label.split(",")[0])
    top.plot(trial[trial < switch], data["model_error"].isel(arm=0).values[trial < switch],
             color="black", label="before the switch")
    top.axvline(switch - 0.5, color="0.5", linestyle="--", linewidth=0.8,
                label="centre of mass moved")
    top.set_yscale("log")
    top.set_xlabel("trial")
    top.set_ylabel("model error")
    legend_outside(top)
    t = data["time"].values
    for c in data["controller"].values:
        label, color = CONTROLLERS[str(c)]
        m = data["abs_roll_deg"].sel(controller=c).values
        s = data["abs_roll_sem"].sel(controller=c).values
        bottom.plot(t, m, color=color, label=label)
        bottom.fill_between(t, m - s, m + s, color=color, alpha=0.2, linewidth=0)
    bottom.set_xlabel("time in trial (s)")
    bottom.set_ylabel("|roll| (deg)")
    legend_outside(bottom, handles=[*bottom.get_legend_handles_labels()[0],
                                    Patch(color="0.5", alpha=0.2, label="± SEM")])
    return fig
