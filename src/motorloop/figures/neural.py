"""Figures of the recorded (or built-in) neural data."""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib import colormaps

from motorloop.analysis.pca import pca_project
from motorloop.figures.style import new_figure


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


def plot_pca_trajectories(data: xr.Dataset):
    """One panel per session, rows by subject: PC1 vs PC2, one line per condition."""
    subjects = list(dict.fromkeys(data["subject"].values.tolist()))
    per_subject = [data.session.values[data["subject"].values == s] for s in subjects]
    n_cols = max(len(s) for s in per_subject)
    fig, axes = new_figure(len(subjects), n_cols)
    cmap = colormaps["hsv"]
    for row, names in enumerate(per_subject):
        for col in range(n_cols):
            ax = axes[row, col]
            if col >= len(names):
                ax.set_axis_off()
                continue
            traj = data["trajectory"].sel(session=names[col])
            conditions = traj.condition.values[~np.isnan(traj.isel(time=0, pc=0).values)]
            for k, condition in enumerate(conditions):
                xy = traj.sel(condition=condition).values
                color = cmap(k / max(len(conditions), 1))
                ax.plot(xy[:, 0], xy[:, 1], color=color)
                ax.plot(xy[0, 0], xy[0, 1], "o", color=color, markersize=2)
            evr = data["explained_variance_ratio"].sel(session=names[col]).values
            ax.set_title(f"{names[col]}")
            ax.set_xlabel(f"PC1 ({100 * evr[0]:.0f}%)")
            ax.set_ylabel(f"PC2 ({100 * evr[1]:.0f}%)")
    return fig
