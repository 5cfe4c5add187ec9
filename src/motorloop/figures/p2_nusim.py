"""Figure 3 of P2 (ηµSim): its kinematics, its units against the recorded neurons next to µSim's
and the EMG's reconstructions, and the Procrustes disparity of each.

The plot data come from ``simulate_musim`` (the ηµSim activity, with the hand in the recordings'
frame), the recorded session and ``compare_nusim``'s table (``fig3_data``); ``plot_fig3`` is a
pure function of them.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import xarray as xr
from matplotlib import colormaps

from motorloop.figures.style import new_figure

N_EXAMPLE_NEURONS = 3
MODELS = ("nusim", "musim_lra", "emg_lra")


def fig3_data(nusim: xr.Dataset, hand_recorded: xr.DataArray, fit: pd.DataFrame,
              predicted: np.ndarray, recorded: np.ndarray) -> xr.Dataset:
    """Plot data of Fig. 3.

    Parameters
    ----------
    nusim : xarray.Dataset
        ηµSim's simulation (``hand_pos``, ``speed_hz``, ``split``).
    hand_recorded : xarray.DataArray
        The recorded hand paths on the same grid (condition, time, channel).
    fit : pandas.DataFrame
        ``compare_nusim``'s table.
    predicted, recorded : ndarray (condition, time, unit)
        ηµSim's units mapped to the recorded units, and the recorded rates; the figure shows
        the best-fitted neurons at the fastest test speed.
    """
    per_neuron = fit[fit.analysis == "r2_per_neuron"]
    units = per_neuron.unit.unique()
    r2 = np.full((len(MODELS), 2, units.size), np.nan)
    for i, model in enumerate(MODELS):
        for j, split in enumerate(("seen", "unseen")):
            rows = per_neuron[(per_neuron.model == model) & (per_neuron.split == split)]
            if len(rows):
                r2[i, j] = rows.set_index("unit").score.reindex(units).values
    disparity = fit[fit.analysis == "procrustes_disparity"].pivot(
        index="model", columns="split", values="score").reindex(index=list(MODELS),
                                                                columns=["seen", "unseen"])
    splits = nusim["split"].values.astype(str)
    unseen = np.flatnonzero(splits != "train")
    shown = int(unseen[np.argmax(nusim["speed_hz"].values[unseen])]) if unseen.size else 0
    best = np.argsort(-np.nan_to_num(r2[0, 1 if unseen.size else 0], nan=-np.inf))
    examples = best[:N_EXAMPLE_NEURONS]
    time = nusim["time"].values
    return xr.Dataset(
        {"hand_model": (("condition", "time", "channel"), nusim["hand_pos"].values),
         "hand_recorded": (("condition", "time", "channel"), hand_recorded.values),
         "speed_hz": ("condition", nusim["speed_hz"].values),
         "split": ("condition", splits),
         "r2": (("model", "split_group", "unit"), r2),
         "disparity": (("model", "split_group"), disparity.values),
         "example_model": (("example", "time"), predicted[shown][:, examples].T),
         "example_recorded": (("example", "time"), recorded[shown][:, examples].T)},
        coords={"model": list(MODELS), "split_group": ["seen", "unseen"], "unit": units,
                "example": units[examples], "time": time},
        attrs={"example_condition": shown,
               "example_speed_hz": float(nusim["speed_hz"].values[shown])})


def _draw_paths(ax, data):
    cmap = colormaps["viridis"]
    speeds = data["speed_hz"].values
    for c in range(speeds.size):
        color = cmap(c / max(speeds.size - 1, 1))
        ls = "-" if data["split"].values[c] == "train" else "--"
        ax.plot(*data["hand_recorded"].values[c].T, color="0.75", lw=2.0)
        ax.plot(*data["hand_model"].values[c].T, color=color, ls=ls, lw=0.8,
                label=f"{speeds[c]:g} Hz")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title("ηµSim hand (dashed: unseen)", fontsize=8)
    ax.legend(fontsize=5, frameon=False, ncol=2)


def _draw_scatter(ax, data, other: str):
    colours = {"seen": "tab:blue", "unseen": "tab:orange"}
    for j, split in enumerate(data["split_group"].values):
        x = data["r2"].sel(model=other).values[j]
        y = data["r2"].sel(model="nusim").values[j]
        ax.scatter(x, y, s=5, color=colours[str(split)], label=str(split))
    finite = data["r2"].values[np.isfinite(data["r2"].values)]
    lo = float(min(finite.min(), 0.0)) if finite.size else 0.0
    ax.plot([lo, 1], [lo, 1], color="0.5", ls="--", lw=0.6)
    ax.set_xlabel(f"R² per neuron, {other}")
    ax.set_ylabel("R² per neuron, ηµSim")
    ax.legend(fontsize=6, frameon=False)


def plot_fig3(data: xr.Dataset):
    """Fig. 3: ηµSim's kinematics, per-neuron R² against µSim and the EMG model, disparity and
    example neurons at an unseen speed."""
    fig, axes = new_figure(1, 5)
    _draw_paths(axes[0, 0], data)
    _draw_scatter(axes[0, 1], data, "musim_lra")
    _draw_scatter(axes[0, 2], data, "emg_lra")
    d = data["disparity"].values
    x = np.arange(d.shape[0])
    for j, split in enumerate(data["split_group"].values):
        axes[0, 3].bar(x + 0.4 * j - 0.2, d[:, j], width=0.4, label=str(split))
    axes[0, 3].set_xticks(x, data["model"].values, fontsize=6)
    axes[0, 3].set_ylabel("Procrustes disparity D")
    axes[0, 3].legend(fontsize=6, frameon=False)
    t = data["time"].values
    for k, unit in enumerate(data["example"].values):
        color = f"C{k}"
        axes[0, 4].plot(t, data["example_recorded"].values[k], color=color, lw=1.5, alpha=0.5)
        axes[0, 4].plot(t, data["example_model"].values[k], color=color, lw=0.8, ls="--",
                        label=f"unit {unit}")
    axes[0, 4].set_title(f"{data.attrs['example_speed_hz']:g} Hz (solid: recorded)")
    axes[0, 4].set_xlabel("time (s)")
    axes[0, 4].set_ylabel("rate")
    axes[0, 4].legend(fontsize=6, frameon=False)
    return fig
