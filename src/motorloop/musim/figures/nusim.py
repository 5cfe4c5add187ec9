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

from motorloop.figures.style import (REFERENCE_COLOUR, banded_figure, colour_key, grouped_bars,
                                     index_colours, key_line, legend_outside, styled)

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
        ``compare_nusim``'s table (:func:`motorloop.musim.nusim.nusim_fit_table`).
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
    disparity = fit[fit.analysis == "procrustes_disparity_pooled"].pivot(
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
    """Recorded (grey) and ηµSim hand paths per speed, dashed at the speeds it did not train
    on; speeds keyed by a colour bar."""
    speeds, splits = data["speed_hz"].values, data["split"].values.astype(str)
    colours = index_colours(speeds.size)
    for c, colour in enumerate(colours):
        ax.plot(*data["hand_recorded"].values[c].T, color=REFERENCE_COLOUR, lw=2.0)
        ax.plot(*data["hand_model"].values[c].T, color=colour, lw=0.8,
                ls="-" if splits[c] == "train" else "--")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("hand x (mm)")
    ax.set_ylabel("hand y (mm)")
    ax.set_title("ηµSim hand paths")
    colour_key(ax, colours, [f"{v:g} Hz ({split})" for v, split in zip(speeds, splits)],
               "cycling speed", location="bottom", max_ticks=4)
    legend_outside(ax, handles=[key_line("recorded", color=REFERENCE_COLOUR, lw=2.0),
                                key_line("ηµSim, trained\nspeed", color="k"),
                                key_line("ηµSim, unseen\nspeed", color="k", ls="--")])


def _draw_scatter(ax, data, other: str, legend: bool):
    colours = {"seen": "tab:blue", "unseen": "tab:orange"}
    for j, split in enumerate(data["split_group"].values):
        x = data["r2"].sel(model=other).values[j]
        y = data["r2"].sel(model="nusim").values[j]
        ax.scatter(x, y, s=5, color=colours[str(split)], label=f"{split} speeds")
    finite = data["r2"].values[np.isfinite(data["r2"].values)]
    lo = float(min(finite.min(), 0.0)) if finite.size else 0.0
    ax.plot([lo, 1], [lo, 1], color=REFERENCE_COLOUR, ls="--", lw=0.6, label="identity")
    ax.set_xlabel(f"R² per neuron, {other}")
    ax.set_ylabel("R² per neuron, ηµSim")
    if legend:
        legend_outside(ax)


@styled
def plot_fig3(data: xr.Dataset):
    """Fig. 3: ηµSim's kinematics, per-neuron R² against µSim and the EMG model (top);
    Procrustes disparity and example neurons at an unseen speed (bottom)."""
    fig, (top, bottom) = banded_figure([(1, 3), (1, 2)], panel_size=(3.2, 2.8))
    _draw_paths(top[0, 0], data)
    _draw_scatter(top[0, 1], data, "musim_lra", legend=False)
    _draw_scatter(top[0, 2], data, "emg_lra", legend=True)
    grouped_bars(bottom[0, 0], data["disparity"].values, data["model"].values,
                 [f"{split} speeds" for split in data["split_group"].values],
                 "Procrustes disparity D")
    ax = bottom[0, 1]
    t = data["time"].values
    for k, unit in enumerate(data["example"].values):
        ax.plot(t, data["example_recorded"].values[k], color=f"C{k}", lw=1.5, alpha=0.5)
        ax.plot(t, data["example_model"].values[k], color=f"C{k}", lw=0.8, ls="--",
                label=f"unit {unit}")
    ax.set_title(f"best-fitted neurons at {data.attrs['example_speed_hz']:g} Hz")
    ax.set_xlabel("time from movement onset (s)")
    ax.set_ylabel("rate (spikes/s)")
    legend_outside(ax, handles=[*ax.get_legend_handles_labels()[0],
                                key_line("recorded", color="k", lw=1.5, alpha=0.5),
                                key_line("ηµSim", color="k", lw=0.8, ls="--")])
    return fig
