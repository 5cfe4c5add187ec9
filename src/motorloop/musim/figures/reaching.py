"""Figure 5 of P2 (µSim on centre-out reaching): plot data from the stage's artifacts
(:func:`fig5_data`), then the drawing (:func:`plot_fig5`), a pure function of that data.

Inputs: the reaching table (``evaluate_musim_reaching``), the reaching µSim's simulation
(``simulate_musim_reaching``) and the recorded session it tracked.
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.ticker import NullFormatter

from motorloop.figures.style import (REFERENCE_COLOUR, category_ticks, colour_key, grouped_bars,
                                     index_colours, key_line, legend_outside, new_figure, styled)

# the cross-task comparison (P2 Fig. 5f) and the models of the neural fit (Fig. 5b-c)
CROSS_TASK = ("reaching", "cycling", "random", "hold_still")
NETWORKS = ("reaching", "cycling", "random")
_MM_TO_CM = 0.1


def fig5_data(table: xr.Dataset, activity: xr.Dataset, recordings: xr.Dataset) -> xr.Dataset:
    """The table's scores by model, and the simulated and recorded hand paths (cm).

    Parameters
    ----------
    table : xarray.Dataset
        ``evaluate_musim_reaching``'s table (over ``row``: ``model``, ``kind``, ``round`` and
        the scores), with the ``mse_disparity_*`` attributes.
    activity : xarray.Dataset
        The reaching µSim on every reach: ``hand_pos`` (condition, time, channel) in the
        recordings' frame and units.
    recordings : xarray.Dataset
        The recorded session: ``hand_pos`` (condition, time, channel), mm.
    """
    scores = table.swap_dims(row="model").drop_vars("row")
    recorded = recordings["hand_pos"].isel(time=slice(0, activity.sizes["time"]))
    paths = xr.Dataset({
        "model_hand": (("condition", "time", "xy"), activity["hand_pos"].values * _MM_TO_CM),
        "recorded_hand": (("condition", "time", "xy"), recorded.values * _MM_TO_CM)},
        coords={"condition": activity["condition"].values, "time": activity["time"].values,
                "xy": ["x", "y"]})
    data = xr.merge([scores, paths])
    data.attrs = {k: v for k, v in table.attrs.items() if k.startswith("mse_disparity_")}
    return data


def _log_scale(ax, which: str, values):
    """A log axis where the values span a decade or more (MSEs from random to trained
    controllers), else linear; minor tick labels off, they crowd a log axis."""
    values = values[np.isfinite(values)]
    if values.size and values.max() >= 10 * values.min() > 0:
        getattr(ax, f"set_{which}scale")("log")
        getattr(ax, f"{which}axis").set_minor_formatter(NullFormatter())


def _draw_paths(ax, data):
    """Recorded (grey) and simulated reaches, one colour per reach condition."""
    colours = index_colours(data.sizes["condition"], "hsv", cyclic=True)
    for k, colour in enumerate(colours):
        rec, sim = data["recorded_hand"].values[k], data["model_hand"].values[k]
        ax.plot(rec[:, 0], rec[:, 1], color=REFERENCE_COLOUR, lw=1.6)
        ax.plot(sim[:, 0], sim[:, 1], color=colour, lw=0.8)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("hand x (cm)")
    ax.set_ylabel("hand y (cm)")
    ax.set_title("reaches")
    colour_key(ax, colours, data["condition"].values, "reach condition", location="bottom")
    legend_outside(ax, handles=[key_line("recorded", color=REFERENCE_COLOUR, lw=1.6),
                                key_line("µSim", color="k", lw=0.8)])


def _draw_neural_fit(ax, data):
    """CCA and LRA R² of the networks; LRA of the recorded-signal baselines (e.g. kinematics)."""
    baselines = [m for m, kind in zip(data.model.values, data.kind.values)
                 if kind == "baseline" and np.isfinite(data["lra_r2"].sel(model=m))]
    models = [*NETWORKS, *baselines]
    scores = np.stack([data[score].sel(model=models).values for score in ("cca_r2", "lra_r2")],
                      axis=1)
    grouped_bars(ax, scores, models, ["CCA", "LRA"], "R² vs recorded neurons")


def _draw_disparity(ax, data):
    """Procrustes disparity against kinematic MSE: the reaching training's controllers
    coloured by round, the cycling µSim apart."""
    sweep = [m for m, kind in zip(data.model.values, data.kind.values)
             if kind in ("random", "snapshot", "reaching")]
    rounds = data["round"].sel(model=sweep).values
    points = ax.scatter(data["kinematic_mse"].sel(model=sweep), data["procrustes_disparity"]
                        .sel(model=sweep), c=rounds, cmap="viridis", s=12)
    ax.scatter(data["kinematic_mse"].sel(model="cycling"),
               data["procrustes_disparity"].sel(model="cycling"), marker="^", s=20,
               color="tab:red", label="cycling µSim")
    ax.figure.colorbar(points, ax=ax, location="bottom", label="training round (reaching µSim)")
    _log_scale(ax, "x", data["kinematic_mse"].sel(model=[*sweep, "cycling"]).values)
    ax.set_xlabel("kinematic MSE (cm²)")
    ax.set_ylabel("Procrustes disparity")
    ax.set_title(f"Spearman ρ = {data.attrs['mse_disparity_rho']:.2f} "
                 f"(n = {data.attrs['mse_disparity_n']})")
    legend_outside(ax)


def _draw_cross_task(ax, data):
    mse = data["kinematic_mse"].sel(model=list(CROSS_TASK)).values
    ax.bar(np.arange(mse.size), mse, color="0.5")
    category_ticks(ax, np.arange(mse.size), CROSS_TASK)
    _log_scale(ax, "y", mse)
    ax.set_ylabel("kinematic MSE on reaching (cm²)")
    ax.set_title("cross-task")


@styled
def plot_fig5(data: xr.Dataset):
    """Fig. 5: reaches, neural fit (CCA, LRA vs the kinematics model), disparity against
    kinematic MSE across controllers, and the cross-task kinematic MSE."""
    fig, axes = new_figure(2, 2, panel_size=(3.4, 2.8))
    _draw_paths(axes[0, 0], data)
    _draw_neural_fit(axes[0, 1], data)
    _draw_disparity(axes[1, 0], data)
    _draw_cross_task(axes[1, 1], data)
    return fig
