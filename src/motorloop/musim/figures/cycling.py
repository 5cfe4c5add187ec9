"""Figure 2 of P2 (µSim, Almani et al.): cycling at every recorded speed by the µSim controller
next to the monkey. The plot data come from the stage's artifacts (:func:`fig2_data`); the
drawing (:func:`plot_fig2`) is a pure function of them returning a matplotlib Figure.

Inputs: the simulation (``simulate_musim``), the recordings on its time grid, the kinematics and
neural-fit tables (``evaluate_musim``, ``compare_musim``), the jPCA table and plot data
(``jpca_musim``) and the stacked ellipses (``ellipses_musim``). The neural-fit panels take
whatever models the table's ``model`` column holds, so a new baseline appears by itself.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import xarray as xr

from motorloop.figures.style import (REFERENCE_COLOUR, colour_key, grouped_bars,
                                     index_colours, key_line, legend_outside, new_figure,
                                     score_limits, styled)
from motorloop.musim.cycling import SPLITS

KINEMATIC_SCORES = ("trained", "hold_still", "untrained")
_NEURAL_FIT = {"cca_r2": "cca", "lra_r2": "lra"}
_HAND = "hand_pos"


def _by_split(table: pd.DataFrame, value: str, members: str) -> tuple[np.ndarray, list, list]:
    """``value`` as a (split, member) matrix: splits in :data:`SPLITS` order (then
    ``overall``), members in order of appearance; NaN where the table has no row."""
    splits = [s for s in (*SPLITS, "overall") if s in set(table.split)]
    names = list(pd.unique(table[members]))
    grid = table.pivot_table(index="split", columns=members, values=value, aggfunc="first")
    return grid.reindex(index=splits, columns=names).to_numpy(float), splits, names


def _neural_fit(neural_fit: pd.DataFrame) -> xr.Dataset:
    """CCA and LRA R² per split and model (each analysis with its own models)."""
    variables, coords = {}, {}
    for analysis, short in _NEURAL_FIT.items():
        values, splits, models = _by_split(neural_fit[neural_fit.analysis == analysis], "score",
                                           "model")
        variables[f"{short}_r2"] = ((f"{short}_split", f"{short}_model"), values)
        coords.update({f"{short}_split": splits, f"{short}_model": models})
    return xr.Dataset(variables, coords=coords)


def _kinematics(kinematics: pd.DataFrame) -> xr.Dataset:
    """Kinematic MSE (cm²) per split: trained, holding still, untrained."""
    rows = kinematics[kinematics.level == "split"].set_index("split")
    splits = [s for s in SPLITS if s in rows.index]
    values = rows.loc[splits, list(KINEMATIC_SCORES)].to_numpy(float)
    return xr.Dataset({"kinematic_mse": (("kinematic_split", "controller"), values)},
                      coords={"kinematic_split": splits, "controller": list(KINEMATIC_SCORES)})


def _jpca(table: pd.DataFrame, plot: xr.Dataset) -> xr.Dataset:
    """The pooled fits: first jPC plane trajectories, angle densities and variance shares."""
    pooled = table[table.fit == "pooled"].set_index(["source", "window_ms"])
    index = pd.MultiIndex.from_product([plot["source"].values, plot["window_ms"].values])
    shape = (plot.sizes["source"], plot.sizes["window_ms"])
    return xr.Dataset({
        "jpc_projection": plot["projection"].rename(time="jpc_time"),
        "angle_density": plot["angle_density"],
        **{name: (("source", "window_ms"), pooled.loc[index, name].to_numpy(float).reshape(shape))
           for name in ("jpc1_variance", "pc_variance", "angle_mean")},
    })


def fig2_data(activity: xr.Dataset, recordings: xr.Dataset, kinematics: pd.DataFrame,
              neural_fit: pd.DataFrame, jpca_table: pd.DataFrame, jpca_plot: xr.Dataset,
              ellipses: xr.Dataset) -> xr.Dataset:
    """The plot data of Figure 2.

    Parameters
    ----------
    activity : xarray.Dataset
        The simulation: ``hand_pos`` (condition, time, channel) in the recordings' frame,
        ``speed_hz`` and ``split`` per condition.
    recordings : xarray.Dataset
        The recorded session on the simulation's conditions and time grid (``hand_pos``).
    kinematics, neural_fit, jpca_table : pandas.DataFrame
        The tables of ``evaluate_musim``, ``compare_musim`` and ``jpca_musim``.
    jpca_plot, ellipses : xarray.Dataset
        The plot data of ``jpca_musim`` and the stacked ellipses of ``ellipses_musim``.

    Returns
    -------
    xarray.Dataset
        ``hand_recorded``, ``hand_simulated`` (condition, time, channel), ``speed_hz`` and
        ``split`` (condition); ``kinematic_mse`` (kinematic_split, controller); ``cca_r2``
        and ``lra_r2`` (split, model of that analysis);
        ``jpc_projection`` (source, window_ms, condition, jpc_time, plane_axis),
        ``angle_density`` (source, window_ms, angle_bin) and the pooled fits' ``jpc1_variance``,
        ``pc_variance``, ``angle_mean`` (source, window_ms); ``ellipse_projection`` (source,
        condition, phase, ellipse_axis) and ``speed_r2``, ``plane_variance`` (source).
    """
    hands = xr.Dataset({"hand_recorded": recordings[_HAND], "hand_simulated": activity[_HAND],
                        "speed_hz": activity["speed_hz"], "split": activity["split"]})
    shapes = ellipses[["projection", "speed_r2", "plane_variance"]].rename(
        projection="ellipse_projection")
    return xr.merge([hands, _kinematics(kinematics), _neural_fit(neural_fit),
                     _jpca(jpca_table, jpca_plot), shapes], join="exact")


# ---------------------------------------------------------------------------------- drawing


def _speed_key(data: xr.Dataset) -> list[str]:
    """Colour-key labels of the conditions: speed and split."""
    return [f"{float(speed):g} Hz ({split})"
            for speed, split in zip(data["speed_hz"].values, data["split"].values)]


def _draw_hands(ax, data: xr.Dataset, colours) -> None:
    """Hand x against time per speed, stacked, recorded (dashed) under simulated."""
    t = data["time"].values
    recorded, simulated = data["hand_recorded"].values, data["hand_simulated"].values
    step = 1.2 * float(np.ptp(recorded[..., 0])) or 1.0
    for k, colour in enumerate(colours):
        ax.plot(t, recorded[k, :, 0] + k * step, color="k", ls="--", lw=0.6)
        ax.plot(t, simulated[k, :, 0] + k * step, color=colour, lw=0.8)
    units = data["hand_recorded"].attrs.get("units", "a.u.")
    # the traces are offset, so the y values are not positions: a scale bar gives the size
    ax.set_yticks([0.0, step / 1.2], ["0", f"{step / 1.2:.0f}"])
    ax.set_ylabel(f"hand x ({units}), one trace per speed")
    ax.set_xlabel("time from movement onset (s)")
    ax.set_title("hand x: recorded and µSim")
    legend_outside(ax, handles=[key_line("recorded", color="k", ls="--", lw=0.6),
                                key_line("µSim", color="0.4")])


def _draw_neural_fit(ax, data: xr.Dataset, short: str, ylabel: str) -> None:
    grouped_bars(ax, data[f"{short}_r2"].values, data[f"{short}_split"].values,
                 data[f"{short}_model"].values, ylabel)
    score_limits(ax, data[f"{short}_r2"].values)


def _draw_jpc_plane(ax, data: xr.Dataset, source, window, colours) -> None:
    projection = data["jpc_projection"].sel(source=source, window_ms=window).values
    for k, colour in enumerate(colours):
        path = projection[k][np.isfinite(projection[k, :, 0])]
        ax.plot(path[:, 0], path[:, 1], color=colour)
        ax.plot(path[0, 0], path[0, 1], "o", ms=2, color=colour)
    share = float(data["jpc1_variance"].sel(source=source, window_ms=window))
    ax.set_title(f"{source}, {window:g} ms\njPC1 {100 * share:.0f} % of variance")
    ax.set_xlabel("jPC1 (a.u.)")
    ax.set_ylabel("jPC2 (a.u.)")


def _draw_angles(ax, data: xr.Dataset, window, legend: bool) -> None:
    centres = data["angle_bin"].values
    for source in data["source"].values:
        density = data["angle_density"].sel(source=source, window_ms=window).values
        ax.step(centres, density, where="mid", label=str(source))
    ax.axvline(np.pi / 2, color=REFERENCE_COLOUR, ls="--", lw=0.6, label="π/2")
    ax.set_xlabel("angle, state vs derivative (rad)")
    ax.set_ylabel("density (1/rad)")
    ax.set_title(f"{window:g} ms from onset")
    if legend:
        legend_outside(ax)


def _draw_ellipses(fig, slot, data: xr.Dataset, source, colours) -> None:
    """The cycle-averaged loops in (plane x, plane y, speed axis), one colour per speed."""
    spec = slot.get_subplotspec()
    slot.remove()
    ax = fig.add_subplot(spec, projection="3d")
    projection = data["ellipse_projection"].sel(source=source).values
    for k, colour in enumerate(colours):
        loop = np.vstack([projection[k], projection[k, :1]])  # closed: a cycle
        ax.plot(loop[:, 0], loop[:, 1], loop[:, 2], color=colour)
    # projections in arbitrary units: the grid shows the shape, tick values would only crowd
    # the small 3-D panel
    for axis, label in ((ax.xaxis, "plane x"), (ax.yaxis, "plane y"), (ax.zaxis, "speed")):
        axis.set_ticklabels([])
        axis.set_label_text(f"{label} (a.u.)")
        axis.labelpad = -12
    ax.view_init(elev=25, azim=-30)  # plane y's label clear of the speed axis's
    ax.set_title(f"{source}: speed R² {float(data['speed_r2'].sel(source=source)):.2f}")


@styled
def plot_fig2(data: xr.Dataset):
    """Fig. 2: hand paths, kinematic MSE, CCA and LRA R², jPC planes, angle distributions and
    stacked ellipses of µSim and the recorded neurons."""
    sources, windows = data["source"].values, data["window_ms"].values
    n_cols = max(4, sources.size * windows.size, windows.size + sources.size)
    fig, axes = new_figure(3, n_cols, panel_size=(3.0, 2.6))
    colours = index_colours(data.sizes["condition"])
    _draw_hands(axes[0, 0], data, colours)
    grouped_bars(axes[0, 1], data["kinematic_mse"].values, data["kinematic_split"].values,
                 data["controller"].values, "kinematic MSE (cm²)")
    axes[0, 1].set_yscale("log")
    _draw_neural_fit(axes[0, 2], data, "cca", "CCA reconstruction R²")
    _draw_neural_fit(axes[0, 3], data, "lra", "LRA R² (held-out speed)")
    panels = [(s, w) for w in windows for s in sources]
    for ax, (source, window) in zip(axes[1], panels):
        _draw_jpc_plane(ax, data, source, window, colours)
    colour_key(axes[1, :len(panels)], colours, _speed_key(data), "cycling speed")
    legend_outside(axes[1, len(panels) - 1], handles=[
        key_line("start", color="k", marker="o", ms=2, ls="none")])
    for j, window in enumerate(windows):
        _draw_angles(axes[2, j], data, window, legend=j == windows.size - 1)
    for slot, source in zip(axes[2, windows.size:], sources):
        _draw_ellipses(fig, slot, data, source, colours)
    for ax in [*axes[0, 4:], *axes[1, len(panels):], *axes[2, windows.size + sources.size:]]:
        ax.axis("off")
    return fig
