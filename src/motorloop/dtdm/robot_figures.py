"""Figure 8 of P3 (robot adaptation), from the outputs of `run_adaptation`, one per seed."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import xarray as xr
from matplotlib.patches import Patch

from motorloop.dtdm.adaptation import check_runs, mean_ci
from motorloop.figures.style import legend_outside, new_figure, styled

__all__ = ["fig8_data", "plot_dtdm_fig8"]

# Paper colours: red = centred model and weight, green = not updated, blue = updated.
CONTROLLERS = {
    "centred": ("centred model, centred weight", "tab:red"),
    "none": ("not updated, off-centre weight", "tab:green"),
    "mse": ("updated (MSE), off-centre weight", "tab:grey"),
    "dtdm": ("updated (DTDM), off-centre weight", "tab:blue"),
}


def fig8_data(runs: Sequence[xr.Dataset], confidence_level: float = 0.95) -> xr.Dataset:
    """Plot data of Figure 8: mean and confidence interval over seeds.

    Top: model error per trial, one curve per arm after the switch (the shared pre-switch part
    repeated). Bottom: |roll| over a trial (deg vs s): per seed, the mean over the last
    ``adapt_window`` trials of each controller (centred: the last pre-switch trials; each arm:
    the last post-switch trials), then mean and interval over seeds.

    Parameters
    ----------
    runs : sequence of xarray.Dataset
        Outputs of `motorloop.train.adaptation.run_adaptation`, one per seed (one design).
    confidence_level : float
        Of the Student-t interval over seeds.

    Returns
    -------
    xarray.Dataset
        ``model_error``, ``model_error_ci_low``, ``model_error_ci_high`` (arm, trial);
        ``abs_roll_deg``, ``abs_roll_ci_low``, ``abs_roll_ci_high`` (controller, time), the
        lower bounds cut at 0 (both quantities are non-negative); attrs
        ``switch_trial``, ``window``, ``n_seeds``, ``confidence_level``.
    """
    check_runs(runs)
    first = runs[0]
    switch, window = int(first.attrs["switch_trial"]), int(first.attrs["adapt_window"])
    dt = float(first.attrs.get("control_dt_s", 1.0))
    n_trials = first.sizes["trial"]
    arms = [str(a) for a in first["arm"].values]
    names = [c for c in CONTROLLERS if c == "centred" or c in arms]

    def controllers(ds):
        rows = {"centred": ds["abs_roll_deg"].isel(arm=0, trial=slice(switch - window, switch))}
        for arm in arms:
            rows[arm] = ds["abs_roll_deg"].sel(arm=arm).isel(
                trial=slice(max(switch, n_trials - window), n_trials))
        return np.stack([rows[c].mean("trial").values for c in names])

    error = np.stack([ds["model_error"].values for ds in runs])
    roll = np.stack([controllers(ds) for ds in runs])
    e_mean, e_low, e_high, _ = mean_ci(error, confidence_level)
    r_mean, r_low, r_high, _ = mean_ci(roll, confidence_level)
    # both quantities are >= 0: a t-interval of few seeds reaching below 0 is cut there
    e_low, r_low = np.maximum(e_low, 0.0), np.maximum(r_low, 0.0)  # NaN (one seed) stays NaN
    time = (first["step"].values + 1) * dt
    return xr.Dataset(
        {"model_error": (("arm", "trial"), e_mean),
         "model_error_ci_low": (("arm", "trial"), e_low),
         "model_error_ci_high": (("arm", "trial"), e_high),
         "abs_roll_deg": (("controller", "time"), r_mean),
         "abs_roll_ci_low": (("controller", "time"), r_low),
         "abs_roll_ci_high": (("controller", "time"), r_high)},
        coords={"arm": arms, "trial": first["trial"].values, "controller": names,
                "time": ("time", time, {"units": "s"})},
        attrs={"switch_trial": switch, "window": window, "n_seeds": len(runs),
               "confidence_level": confidence_level},
    )


@styled
def plot_dtdm_fig8(data: xr.Dataset):
    """Figure 8: model error vs trial with the switch (top), |roll| over a trial (bottom); each
    curve the mean over seeds, its band the confidence interval over seeds."""
    fig, axes = new_figure(2, 1, panel_size=(6.0, 2.4))
    top, bottom = axes[0, 0], axes[1, 0]
    switch = int(data.attrs["switch_trial"])
    trial = data["trial"].values

    def band(ax, x, low, high, color):
        if np.isfinite(low).any():
            ax.fill_between(x, low, high, color=color, alpha=0.2, linewidth=0)

    for arm in data["arm"].values:
        label, color = CONTROLLERS[str(arm)]
        post = trial >= switch - 1
        e = data.sel(arm=arm)
        top.plot(trial[post], e["model_error"].values[post], color=color,
                 label=label.split(",")[0])
        band(top, trial[post], e["model_error_ci_low"].values[post],
             e["model_error_ci_high"].values[post], color)
    pre = data.isel(arm=0)
    top.plot(trial[trial < switch], pre["model_error"].values[trial < switch], color="black",
             label="before the switch")
    band(top, trial[trial < switch], pre["model_error_ci_low"].values[trial < switch],
         pre["model_error_ci_high"].values[trial < switch], "black")
    top.axvline(switch - 0.5, color="0.5", linestyle="--", linewidth=0.8,
                label="centre of mass moved")
    top.set_yscale("log")
    top.set_xlabel("trial")
    top.set_ylabel("model error (s.d. units)")
    legend_outside(top)
    t = data["time"].values
    for c in data["controller"].values:
        label, color = CONTROLLERS[str(c)]
        r = data.sel(controller=c)
        bottom.plot(t, r["abs_roll_deg"].values, color=color, label=label)
        band(bottom, t, r["abs_roll_ci_low"].values, r["abs_roll_ci_high"].values, color)
    bottom.set_xlabel("time in trial (s)")
    bottom.set_ylabel("|roll| (deg)")
    level = 100 * float(data.attrs["confidence_level"])
    spread = (f"{level:.0f} % CI over {int(data.attrs['n_seeds'])} seeds"
              if int(data.attrs["n_seeds"]) > 1 else "one seed: no CI")
    legend_outside(bottom, handles=[*bottom.get_legend_handles_labels()[0],
                                    Patch(color="0.5", alpha=0.2, label=f"mean, {spread}")])
    return fig
