"""Figure 4 of P2 (µSim test-time ablations): plot data from the ablation artifacts
(:func:`fig4_data`), then the drawing (:func:`plot_fig4`), a pure function of that data.

Inputs are those of the ``ablate_musim`` rule: the activity of every run (``ablation`` x
condition x time x unit, with the hand and target paths), its long-format table (kinematic MSE
and jPCA summaries) and the jPCA fits per ablation and window.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
import xarray as xr
from matplotlib import colormaps

from motorloop.figures.style import (banded_figure, category_ticks, colour_key, index_colours,
                                     key_line, legend_outside, styled)

# state-derivative angle histogram: 24 bins of 15 degrees over (-pi, pi]
ANGLE_EDGES = np.linspace(-np.pi, np.pi, 25)
M_TO_CM = 100.0


def _by_ablation(table: pd.DataFrame, metric: str, column: str, names) -> pd.DataFrame:
    """One metric of the table as ablation x ``column`` (in the table's order of that column)."""
    rows = table[table.metric == metric]
    return rows.pivot(index="ablation", columns=column, values="value").reindex(
        index=names, columns=pd.unique(rows[column]))


def _padded_projection(fit, width: int, shape: tuple) -> np.ndarray:
    """The top jPC plane's states (condition, step, 2), NaN after the window's end or without
    a fit."""
    out = np.full(shape[:1] + (width, 2), np.nan)
    if not isinstance(fit, str):
        plane = fit["projection"].isel(plane=0).transpose("condition", "time", "plane_axis")
        out[:, : plane.sizes["time"]] = plane.values
    return out


def _angle_fraction(fit) -> np.ndarray:
    """Share of state-derivative angles per bin of :data:`ANGLE_EDGES` (NaN without a fit)."""
    if isinstance(fit, str):
        return np.full(ANGLE_EDGES.size - 1, np.nan)
    angles = fit["state_derivative_angle"].values.ravel()
    return np.histogram(angles, bins=ANGLE_EDGES)[0] / angles.size


def fig4_data(activity: xr.Dataset, table: pd.DataFrame, fits: Mapping,
              speeds: Sequence[int]) -> xr.Dataset:
    """Plot data of Fig. 4.

    Parameters
    ----------
    activity : xarray.Dataset
        ``ablate_musim``'s activity: ``hand`` (ablation, condition, time, axis) and ``target``
        (condition, time, axis) in m, ``speed_hz`` (condition).
    table : pandas.DataFrame
        ``ablate_musim``'s table (``ablation, metric, split, window_ms, value``).
    fits : mapping
        (ablation, window ms) -> jPCA result (:func:`motorloop.analysis.jpca.jpca`) or the
        reason there is none.
    speeds : sequence of int
        Condition indices whose hand paths are drawn.

    Returns
    -------
    xarray.Dataset
        ``hand`` (ablation, example, time, axis) and ``target`` (example, time, axis) in cm;
        ``kinematic_mse`` (ablation, split) cm²; ``jpc_variance``, ``angle_circular_mean``
        (ablation, window_ms); ``jpc_projection`` (ablation, window_ms, condition, jpc_step,
        plane_axis); ``angle_fraction`` (ablation, window_ms, angle).
    """
    names = list(activity["ablation"].values)
    windows = list(dict.fromkeys(w for _, w in fits))
    n_cond = activity.sizes["condition"]
    width = max((f["time"].size for f in fits.values() if not isinstance(f, str)), default=2)
    example = activity.isel(condition=list(speeds))
    mse = _by_ablation(table, "kinematic_mse", "split", names)
    variance = _by_ablation(table, "jpc_variance", "window_ms", names)[windows]
    angle = _by_ablation(table, "angle_circular_mean", "window_ms", names)[windows]
    projection = np.stack([np.stack([_padded_projection(fits[n, w], width, (n_cond,))
                                     for w in windows]) for n in names])
    fraction = np.stack([np.stack([_angle_fraction(fits[n, w]) for w in windows])
                         for n in names])
    return xr.Dataset({
        "hand": (("ablation", "example", "time", "axis"),
                 example["hand"].transpose("ablation", "condition", "time", "axis").values
                 * M_TO_CM, {"units": "cm"}),
        "target": (("example", "time", "axis"),
                   example["target"].transpose("condition", "time", "axis").values * M_TO_CM,
                   {"units": "cm"}),
        "kinematic_mse": (("ablation", "split"), mse.values, {"units": "cm^2"}),
        "jpc_variance": (("ablation", "window_ms"), variance.values),
        "angle_circular_mean": (("ablation", "window_ms"), angle.values, {"units": "rad"}),
        "jpc_projection": (("ablation", "window_ms", "condition", "jpc_step", "plane_axis"),
                           projection),
        "angle_fraction": (("ablation", "window_ms", "angle"), fraction),
    }, coords={"ablation": names, "example": example["speed_hz"].values,
               "time": activity["time"].values, "axis": activity["axis"].values,
               "split": list(mse.columns), "window_ms": windows,
               "condition": np.arange(n_cond),
               "speed_hz": ("condition", activity["speed_hz"].values),
               "jpc_step": np.arange(width), "plane_axis": ["x", "y"],
               "angle": 0.5 * (ANGLE_EDGES[1:] + ANGLE_EDGES[:-1])})


def _draw_paths(ax, data: xr.Dataset, k: int, colours) -> None:
    target = data["target"].values[k]
    ax.plot(target[:, 0], target[:, 1], color="k", lw=2.0, alpha=0.3, label="target")
    for name, colour in zip(data.ablation.values, colours):
        hand = data["hand"].sel(ablation=name).values[k]
        ax.plot(hand[:, 0], hand[:, 1], color=colour, lw=0.8, label=name)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("hand x (cm)")
    ax.set_ylabel("hand y (cm)")
    ax.set_title(f"hand paths, {float(data.example.values[k]):g} Hz")


def _greys(n: int) -> list:
    """Grey levels for the members of a bar group (splits or windows), light to dark."""
    return [colormaps["Greys"](0.35 + 0.5 * j / max(n - 1, 1)) for j in range(n)]


def _grouped_bars(ax, values: xr.DataArray, group: str, label) -> None:
    """Bars per ablation, one per entry of ``group`` side by side."""
    n_groups = values.sizes[group]
    step = 0.8 / n_groups
    x = np.arange(values.sizes["ablation"])
    for j, (key, colour) in enumerate(zip(values[group].values, _greys(n_groups))):
        ax.bar(x + (j - (n_groups - 1) / 2) * step, values.sel({group: key}).values, step,
               label=label(key), color=colour)
    category_ticks(ax, x, values.ablation.values)


def _draw_jpc(ax, data: xr.Dataset, name: str, window, colours) -> None:
    proj = data["jpc_projection"].sel(ablation=name, window_ms=window).values
    for c, colour in enumerate(colours):
        ax.plot(proj[c, :, 0], proj[c, :, 1], color=colour, lw=0.8)
        ax.plot(proj[c, 0, 0], proj[c, 0, 1], "o", ms=2, color=colour)
    variance = float(data["jpc_variance"].sel(ablation=name, window_ms=window))
    ax.set_title(f"{name}\n{window:g} ms, plane 1: {100 * variance:.0f} % var.", fontsize=7)
    ax.set_xlabel("jPC1 (a.u.)")
    ax.set_ylabel("jPC2 (a.u.)")


def _draw_angles(ax, data: xr.Dataset, name: str) -> None:
    width = float(data.angle.values[1] - data.angle.values[0])
    edges = np.append(data.angle.values - width / 2, data.angle.values[-1] + width / 2)
    for window, colour in zip(data.window_ms.values, _greys(data.sizes["window_ms"])):
        share = data["angle_fraction"].sel(ablation=name, window_ms=window).values
        ax.stairs(share, edges, label=f"{window:g} ms", color=colour)
    ax.axvline(np.pi / 2, color="r", lw=0.6, ls=":", label="π/2")
    ax.set_xlim(-np.pi, np.pi)
    ax.set_xticks([-np.pi, -np.pi / 2, 0, np.pi / 2, np.pi], ["-π", "-π/2", "0", "π/2", "π"])
    ax.set_title(f"{name}", fontsize=7)
    ax.set_xlabel("state-derivative angle (rad)")
    ax.set_ylabel("share of steps")


@styled
def plot_fig4(data: xr.Dataset):
    """Fig. 4: hand paths per example speed (first row); kinematic MSE (log scale), jPC
    variance and mean state-derivative angle per ablation (second row); the top jPC plane of
    each ablation, one row per window (colour: speed); last row the angle distributions."""
    names = list(data.ablation.values)
    n_examples = data.sizes["example"]
    n_windows = data.sizes["window_ms"]
    n_cols = max(len(names), n_examples + 1)
    fig, (paths, bars, planes) = banded_figure([(1, n_cols), (1, 3), (n_windows + 1, n_cols)],
                                               panel_size=(2.4, 2.3))
    path_colours = [colormaps["tab10"](k % 10) for k in range(len(names))]
    for k in range(n_examples):
        _draw_paths(paths[0, k], data, k, path_colours)
    legend_outside(paths[0, n_examples - 1])
    for ax in paths[0, n_examples:]:
        ax.set_axis_off()
    panels = [(data["kinematic_mse"], "split", str, "kinematic MSE (cm²)"),
              (data["jpc_variance"], "window_ms", lambda w: f"{w:g} ms",
               "jPC plane 1 variance (fraction)"),
              (data["angle_circular_mean"], "window_ms", lambda w: f"{w:g} ms",
               "mean angle (rad)")]
    for ax, (values, group, label, ylabel) in zip(bars[0], panels):
        _grouped_bars(ax, values, group, label)
        ax.set_ylabel(ylabel)
    bars[0, 0].set_yscale("log")
    bars[0, 2].axhline(np.pi / 2, color="r", lw=0.6, ls=":", label="π/2")
    for ax in bars[0]:
        legend_outside(ax)
    speed_colours = index_colours(data.sizes["condition"])
    for i, window in enumerate(data.window_ms.values):
        for j, name in enumerate(names):
            _draw_jpc(planes[i, j], data, name, window, speed_colours)
    colour_key(planes[:n_windows, :], speed_colours,
               [f"{v:g} Hz" for v in data["speed_hz"].values], "cycling speed")
    legend_outside(planes[0, len(names) - 1], handles=[
        key_line("start", color="k", marker="o", ms=2, ls="none")])
    for j, name in enumerate(names):
        _draw_angles(planes[-1, j], data, name)
    legend_outside(planes[-1, len(names) - 1])
    for ax in planes[:, len(names):].ravel():
        ax.set_axis_off()
    return fig
