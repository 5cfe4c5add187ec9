"""Figures of the recorded (or built-in) neural data."""

from __future__ import annotations

import numpy as np
import xarray as xr

from motorloop.analysis.pca import pca_project
from motorloop.figures.style import colour_key, index_colours, key_line, new_figure, styled


def pca_trajectory_data(sessions: list[xr.Dataset], n_components: int = 2) -> xr.Dataset:
    """Top-PC trajectories of each session's condition averages.

    Each session gets its own PCA over (condition x time) samples (exact SVD with scikit-learn's
    sign convention, so the plot is deterministic).

    Returns
    -------
    xarray.Dataset
        ``trajectory`` (session, condition, time, pc) and ``explained_variance_ratio``
        (session, pc); sessions keep their own condition labels, padded with NaN.
    """
    if not sessions:
        raise ValueError("pca_trajectory_data needs at least one session")
    names = [ds.attrs.get("session", str(i)) for i, ds in enumerate(sessions)]
    trajectories, ratios = [], []
    for ds in sessions:
        projected = pca_project(ds["rates"], n_components=n_components)
        trajectories.append(projected["scores"].assign_coords(
            condition=np.arange(ds.sizes["condition"])))
        ratios.append(projected["explained_variance_ratio"])
    out = xr.Dataset({
        "trajectory": xr.concat(trajectories, dim="session", join="outer"),
        "explained_variance_ratio": xr.concat(ratios, dim="session"),
    })
    out = out.assign_coords(session=names,
                            subject=("session", [ds.attrs.get("subject", "") for ds in sessions]))
    return out


@styled
def plot_pca_trajectories(data: xr.Dataset):
    """One panel per session, rows by subject: PC1 vs PC2, one line per condition (the same
    colour for a condition index in every session, keyed by a colour bar)."""
    subjects = list(dict.fromkeys(data["subject"].values.tolist()))
    per_subject = [data.session.values[data["subject"].values == s] for s in subjects]
    n_cols = max(len(s) for s in per_subject)
    fig, axes = new_figure(len(subjects), n_cols, panel_size=(2.8, 2.6))
    colours = index_colours(data.sizes["condition"], "hsv", cyclic=True)
    for row, names in enumerate(per_subject):
        for col in range(n_cols):
            ax = axes[row, col]
            if col >= len(names):
                ax.set_axis_off()
                continue
            traj = data["trajectory"].sel(session=names[col])
            present = np.flatnonzero(~np.isnan(traj.isel(time=0, pc=0).values))
            for k in present:
                xy = traj.isel(condition=k).values
                ax.plot(xy[:, 0], xy[:, 1], color=colours[k])
                ax.plot(xy[0, 0], xy[0, 1], "o", color=colours[k], markersize=2)
            evr = data["explained_variance_ratio"].sel(session=names[col]).values
            ax.set_title(f"{names[col]}")
            ax.set_xlabel(f"PC1 (a.u., {100 * evr[0]:.0f} % of variance)")
            ax.set_ylabel(f"PC2 (a.u., {100 * evr[1]:.0f} % of variance)")
    colour_key(axes, colours, data.condition.values + 1, "condition")
    fig.legend(handles=[key_line("start", color="k", marker="o", ms=2, ls="none")],
               loc="outside lower right")
    return fig
