"""Figures 1, 2, 4, 5, 6 and 7 of P3 (Mitchell et al. 2021).

Each figure has a data function (artifacts in, an ``xarray.Dataset`` out: exactly what is drawn,
saved next to the PNG) and a drawing function (that Dataset in, a matplotlib Figure out).
The P3 rules call them through :data:`FIGURES`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import xarray as xr
from matplotlib import colormaps
from matplotlib.patches import Patch
from scipy import stats

from motorloop.figures.style import (colour_key, index_colours, key_line, legend_outside,
                                     new_figure, styled)

__all__ = [
    "FIGURES",
    "fig1_data", "fig2_data", "fig4_data", "fig5_data", "fig6_data", "fig7_data",
    "plot_fig1", "plot_fig2", "plot_fig4", "plot_fig5", "plot_fig6", "plot_fig7",
]

N_CURVE = 200  # points of each Weibull density curve
IDEAL_COLOR, ERROR_COLOR, LINE_COLOR = "tab:blue", "tab:orange", "tab:red"


def _weibull_pdf(shape, scale, grid) -> np.ndarray:
    """Densities on ``grid`` (last axis), broadcast over the shape of ``shape`` and ``scale``."""
    return stats.weibull_min.pdf(grid, np.asarray(shape)[..., None],
                                 scale=np.asarray(scale)[..., None])


def _centres(edges: np.ndarray) -> np.ndarray:
    return (edges[:-1] + edges[1:]) / 2


def _panel_grid(n: int, n_cols: int):
    fig, axes = new_figure(int(np.ceil(n / n_cols)), n_cols)
    flat = axes.ravel()
    for ax in flat[n:]:
        ax.set_axis_off()
    return fig, flat


# --------------------------------------------------------------------------- Fig 1


def fig1_data(beta_weibulls: xr.Dataset, relations: xr.Dataset) -> xr.Dataset:
    """Sensorimotor vs global deviation of every subject, condition and FIR bin."""
    dev = beta_weibulls["condition_deviation"]
    return xr.Dataset(
        {
            "global": dev.sel(roi_set="global", drop=True),
            "sensorimotor": dev.sel(roi_set="sensorimotor", drop=True),
            "is_lift_bin": beta_weibulls["is_lift_bin"],
            "slope": relations["roi_set_slope"], "intercept": relations["roi_set_intercept"],
            "r2_all": relations["roi_set_r2_all"],
        }
    )


@styled
def plot_fig1(data: xr.Dataset):
    """One panel per condition: sensorimotor (y) against global (x) deviations, identity line."""
    conditions = list(data["condition"].values)
    fig, axes = _panel_grid(len(conditions), 4)
    top = float(max(data["global"].max(), data["sensorimotor"].max())) * 1.05
    lift = data["is_lift_bin"].values
    for ax, condition in zip(axes, conditions):
        g = data["global"].sel(condition=condition).values
        s = data["sensorimotor"].sel(condition=condition).values
        ax.scatter(g[:, ~lift].ravel(), s[:, ~lift].ravel(), s=4, color="0.6",
                   label="other bins")
        ax.scatter(g[:, lift].ravel(), s[:, lift].ravel(), s=4, color="k", label="lift bins")
        ax.plot([0, top], [0, top], color=LINE_COLOR, label="identity")
        ax.plot([0, top],
                [float(data["intercept"]), float(data["intercept"] + data["slope"] * top)],
                color="k", linestyle="--", label="RANSAC line")
        ax.set_xlim(0, top)
        ax.set_ylim(0, top)
        ax.set_title(condition)
        ax.set_xlabel("global deviation (a.u.)")
        ax.set_ylabel("sensorimotor deviation (a.u.)")
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside right upper")
    fig.suptitle(f"sensorimotor vs global: slope {float(data['slope']):.2f}, "
                 f"R² {float(data['r2_all']):.2f}")
    return fig


# --------------------------------------------------------------------------- Fig 2


def fig2_data(features: xr.Dataset) -> xr.Dataset:
    """Cumulative explained variance of the beta PCA per FIR bin."""
    return features[["cumulative_explained_variance", "n_pcs_for_fraction"]].assign_attrs(
        fraction=features.attrs.get("fraction", 0.5))


@styled
def plot_fig2(data: xr.Dataset):
    """Explained variance ratio against the number of PCs, one line per FIR bin."""
    fig, axes = new_figure(1, 1, panel_size=(4.0, 3.0))
    ax = axes[0, 0]
    bins = data["fir_bin"].values
    colours = index_colours(len(bins))
    for b, colour in zip(bins, colours):
        curve = data["cumulative_explained_variance"].sel(fir_bin=b).values
        ax.plot(data["pc"].values, curve, color=colour)
    fraction = float(data.attrs["fraction"])
    ax.axhline(fraction, color=LINE_COLOR, linestyle="--", label=f"{fraction:.0%} of variance")
    needed = data["n_pcs_for_fraction"].values
    ax.set_title(f"{needed.min()}-{needed.max()} PCs for {fraction:.0%} of the variance")
    ax.set_xlabel("number of principal components")
    ax.set_ylabel("explained variance ratio")
    colour_key(ax, colours, bins, "FIR bin")
    ax.legend(handles=[key_line("one FIR bin", color=colours[len(colours) // 2]),
                       *ax.get_legend_handles_labels()[0]], loc="lower right")
    return fig


# --------------------------------------------------------------------------- Fig 4


def fig4_data(state_tests: xr.Dataset) -> xr.Dataset:
    """State histograms per condition, raw and with pre/post resampled to the rotation size."""
    return state_tests[["count", "resampled_count", "edges", "n", "group"]].assign(
        ad_statistic=state_tests["ad_statistic"].sel(comparison="prepost_vs_rot", drop=True),
        ad_resampled_median=state_tests["resampled_statistic_median"])


@styled
def plot_fig4(data: xr.Dataset):
    """Two rows of histograms: every condition, then each resampled to the rotation's size."""
    conditions = list(data["condition"].values)
    fig, axes = new_figure(2, len(conditions), panel_size=(1.6, 1.6))
    edges = data["edges"].values
    for col, condition in enumerate(conditions):
        color = ERROR_COLOR if data["group"].sel(condition=condition) == "rot" else IDEAL_COLOR
        for row, var in enumerate(("count", "resampled_count")):
            ax = axes[row, col]
            ax.stairs(data[var].sel(condition=condition).values, edges, fill=True, color=color)
            ax.set_title(condition if row == 0 else f"{condition} resampled", fontsize=7)
            ax.set_xlabel("state (deg)")
            ax.set_ylabel("trials")
    fig.legend(handles=[Patch(color=IDEAL_COLOR, label="pre/post"),
                        Patch(color=ERROR_COLOR, label="rotation")], loc="outside right upper")
    fig.suptitle(f"pre/post vs rot: A² = {float(data['ad_statistic']):.1f} "
                 f"(resampled, median {float(data['ad_resampled_median']):.1f})")
    return fig


# --------------------------------------------------------------------------- Fig 5


def fig5_data(error_weibulls: xr.Dataset) -> xr.Dataset:
    """Pooled distance histograms with their Weibull fits."""
    edges = error_weibulls["distance_edges"].values
    grid = np.linspace(edges[0], edges[-1], N_CURVE + 1)[1:]
    return xr.Dataset(
        {
            "density": error_weibulls["pooled_density"],
            "edges": ("distance_edge", edges),
            "pdf": (("distribution", "distance"), _weibull_pdf(
                error_weibulls["pooled_shape"].values, error_weibulls["pooled_scale"].values,
                grid)),
            "shape": error_weibulls["pooled_shape"], "scale": error_weibulls["pooled_scale"],
            "gof_statistic": error_weibulls["gof_statistic"], "gof_p": error_weibulls["gof_p"],
            "ad_statistic": error_weibulls["distance_ad_statistic"],
        },
        coords={"distance": grid},
    )


@styled
def plot_fig5(data: xr.Dataset):
    """Ideal and error distance distributions with their Weibull fits (one panel each)."""
    fig, axes = new_figure(1, 2, panel_size=(3.0, 2.4))
    for ax, dist, color in zip(axes[0], ("ideal", "error"), (IDEAL_COLOR, ERROR_COLOR)):
        ax.stairs(data["density"].sel(distribution=dist).values, data["edges"].values,
                  fill=True, color=color, alpha=0.5, label="empirical")
        ax.plot(data["distance"].values, data["pdf"].sel(distribution=dist).values, color="k",
                label="Weibull MLE")
        fit = data.sel(distribution=dist)
        pairs = "$W_i$: pre/post vs pre/post" if dist == "ideal" else "$W_e$: pre/post vs rot"
        ax.set_title(f"{pairs}\nshape {float(fit['shape']):.2f}, scale {float(fit['scale']):.2f}, "
                     f"GoF A² {float(fit['gof_statistic']):.2f}", fontsize=7)
        ax.set_xlabel("distance (deg)")
        ax.set_ylabel("density (1/deg)")
        legend_outside(ax)
    fig.suptitle(f"error vs ideal distances: A² = {float(data['ad_statistic']):.1f}")
    return fig


# --------------------------------------------------------------------------- Fig 6


def fig6_data(beta_weibulls: xr.Dataset, bins: Sequence[int]) -> xr.Dataset:
    """Per-condition beta Weibulls at the chosen FIR bins, and Weibull means against FIR bin."""
    chosen = [int(b) for b in bins]
    missing = [b for b in chosen if b not in set(beta_weibulls["fir_bin"].values)]
    if missing:
        raise ValueError(f"fig6 bins {missing} are not FIR bins of the data")
    shape = beta_weibulls["condition_shape"].sel(fir_bin=chosen).values
    scale = beta_weibulls["condition_scale"].sel(fir_bin=chosen).values
    # one distance grid per shown bin, up to three times its largest scale
    grid = np.linspace(0.0, 3 * scale.max(axis=0), N_CURVE + 1)[1:].T  # (shown_bin, point)
    pdf = _weibull_pdf(shape, scale, grid[None])
    return xr.Dataset(
        {
            "pdf": (("condition", "shown_bin", "point"), pdf),
            "distance": (("shown_bin", "point"), grid),
            "condition_mean": beta_weibulls["condition_mean"],
            "pooled_mean": beta_weibulls["pooled_mean"],
            "is_lift_bin": beta_weibulls["is_lift_bin"],
            "group": beta_weibulls["group"],
        },
        coords={"shown_bin": chosen},
    )


def _condition_colors(conditions, groups):
    cmap = {"pre": colormaps["Blues"], "post": colormaps["Greens"]}
    colors, seen = {}, {"pre": 0, "post": 0}
    n = {g: max(1, list(groups).count(g)) for g in ("pre", "post")}
    for c, g in zip(conditions, groups):
        if g == "rot":
            colors[c] = ERROR_COLOR
        else:
            seen[g] += 1
            colors[c] = cmap[g](0.4 + 0.5 * seen[g] / n[g])
    return colors


@styled
def plot_fig6(data: xr.Dataset):
    """Top: condition Weibulls at the shown bins; bottom: Weibull means against FIR bin."""
    shown = list(data["shown_bin"].values)
    fig, axes = new_figure(2, max(2, len(shown)), panel_size=(2.8, 2.2))
    conditions = list(data["condition"].values)
    colors = _condition_colors(conditions, data["group"].values)
    for col, b in enumerate(shown):
        ax = axes[0, col]
        for c in conditions:
            ax.plot(data["distance"].sel(shown_bin=b).values,
                    data["pdf"].sel(condition=c, shown_bin=b).values, color=colors[c], label=c)
        ax.set_title(f"FIR bin {b}")
        ax.set_xlabel("beta distance (a.u.)")
        ax.set_ylabel("density (1/a.u.)")
    legend_outside(axes[0, len(shown) - 1])
    bins = data["fir_bin"].values
    lift = bins[data["is_lift_bin"].values]
    ax = axes[1, 0]
    for c in conditions:
        ax.plot(bins, data["condition_mean"].sel(condition=c).values, "o-", markersize=2,
                color=colors[c], label=c)
    ax.set_title("condition vs others")
    ax = axes[1, 1]
    for dist, color in (("ideal", IDEAL_COLOR), ("error", ERROR_COLOR)):
        ax.plot(bins, data["pooled_mean"].sel(distribution=dist).values, "o-", markersize=2,
                color=color, label=f"$W_{dist[0]}^b$")
    ax.set_title("ideal and error")
    for ax in axes[1, :2]:
        ax.axvspan(lift.min() - 0.5, lift.max() + 0.5, color="0.9", zorder=0, label="lift bins")
        ax.set_xlabel("FIR bin")
        ax.set_ylabel("Weibull mean (a.u.)")
    legend_outside(axes[1, 1])
    for ax in axes[1, 2:]:
        ax.set_axis_off()
    return fig


# --------------------------------------------------------------------------- Fig 7


def representative_subjects(dtdm_error: xr.DataArray, chosen=None) -> list[str]:
    """The two subjects nearest the 25th and 75th percentiles of the DTDM error (or ``chosen``)."""
    names = list(dtdm_error["subject"].values)
    if chosen:
        unknown = [s for s in chosen if s not in names]
        if unknown:
            raise ValueError(f"fig7 subjects {unknown} are not among the analysed {names}")
        return list(chosen)
    values = dtdm_error.values
    picks = []
    for q in (25, 75):
        order = np.argsort(np.abs(values - np.percentile(values, q)), kind="stable")
        picks.append(next(names[i] for i in order if names[i] not in picks))
    return picks


def fig7_data(error_weibulls: xr.Dataset, relations: xr.Dataset, subjects=None) -> xr.Dataset:
    """Two subjects' W_i/W_e histograms, and the three errors against mean beta deviation."""
    picks = representative_subjects(error_weibulls["dtdm_error"], subjects)
    edges = error_weibulls["distance_edges"].values
    grid = np.linspace(edges[0], edges[-1], N_CURVE + 1)[1:]
    fits = error_weibulls.sel(subject=picks)
    x = relations["x"].values
    line_x = np.array([x.min(), x.max()])
    return xr.Dataset(
        {
            "density": (("shown_subject", "distribution", "distance_bin"),
                        fits["density"].values),
            "edges": ("distance_edge", edges),
            "pdf": (("shown_subject", "distribution", "distance"),
                    _weibull_pdf(fits["shape"].values, fits["scale"].values, grid)),
            "x": relations["x"], "y": relations["y"], "inlier": relations["inlier"],
            "line": (("relation", "end"), relations["slope"].values[:, None] * line_x
                     + relations["intercept"].values[:, None]),
            "line_x": ("end", line_x),
            "r2_all": relations["r2_all"], "r2_inliers": relations["r2_inliers"],
        },
        coords={"shown_subject": picks, "distribution": ["ideal", "error"], "distance": grid},
    )


@styled
def plot_fig7(data: xr.Dataset):
    """Top: two subjects' W_i/W_e; middle: TDM and CVaR; bottom: DTDM vs mean beta deviation."""
    fig, axes = new_figure(3, 2, panel_size=(2.8, 2.2))
    for col, subject in enumerate(data["shown_subject"].values):
        ax = axes[0, col]
        for dist, color in (("ideal", IDEAL_COLOR), ("error", ERROR_COLOR)):
            ax.stairs(data["density"].sel(shown_subject=subject, distribution=dist).values,
                      data["edges"].values, fill=True, alpha=0.4, color=color,
                      label=f"$W_{dist[0]}$")
            ax.plot(data["distance"].values,
                    data["pdf"].sel(shown_subject=subject, distribution=dist).values,
                    color=color)
        ax.set_title(str(subject))
        ax.set_xlabel("distance (deg)")
        ax.set_ylabel("density (1/deg)")
    legend_outside(axes[0, 1])
    names = {"tdm": "TDM", "cvar": "CVaR", "dtdm": "DTDM"}
    units = {"tdm": "deg", "cvar": "deg", "dtdm": "KL, nats"}
    for ax, relation in zip((axes[1, 0], axes[1, 1], axes[2, 0]), ("tdm", "cvar", "dtdm")):
        y = data["y"].sel(relation=relation).values
        inlier = data["inlier"].sel(relation=relation).values.astype(bool)
        ax.scatter(data["x"].values[inlier], y[inlier], s=10, color="k", label="inlier")
        ax.scatter(data["x"].values[~inlier], y[~inlier], s=10, facecolors="none",
                   edgecolors="k", label="outlier")
        ax.plot(data["line_x"].values, data["line"].sel(relation=relation).values,
                color=LINE_COLOR, label="RANSAC line")
        ax.set_title(f"{names[relation]}: R² "
                     f"{float(data['r2_all'].sel(relation=relation)):.2f}")
        ax.set_xlabel("mean beta deviation (a.u.)")
        ax.set_ylabel(f"{names[relation]} error ({units[relation]})")
    legend_outside(axes[1, 1])
    axes[2, 1].set_axis_off()
    return fig


#: figure -> (data function, drawing function); the artifacts each data function takes, in
#: order, are listed next to the rule (P3_FIGURE_INPUTS in workflow/rules/dtdm.smk).
FIGURES = {
    "fig1": (fig1_data, plot_fig1),
    "fig2": (fig2_data, plot_fig2),
    "fig4": (fig4_data, plot_fig4),
    "fig5": (fig5_data, plot_fig5),
    "fig6": (fig6_data, plot_fig6),
    "fig7": (fig7_data, plot_fig7),
}
