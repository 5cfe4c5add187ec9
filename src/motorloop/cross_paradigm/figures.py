"""The cross-paradigm figure: for each recorded task (rows) and metric (columns), every model's
score on every recording by family, with the split-half ceiling and the untrained networks as
reference lines (their mean over the task's recordings)."""

from __future__ import annotations

import numpy as np
import xarray as xr

from motorloop.cross_paradigm.scores import HIGHER_IS_CLOSER, METRICS
from motorloop.cross_paradigm.table import REFERENCE_FAMILIES
from motorloop.figures.style import (REFERENCE_COLOUR, index_colours, key_line, legend_outside,
                                     new_figure, styled)

LABELS = {"cca_auc": "CC-AUC", "dsa": "DSA score", "procrustes": "Procrustes disparity",
          "lra_r2": "LRA R²"}


def figure_data(table: xr.Dataset) -> xr.Dataset:
    """Plot data from the cross-paradigm table (``table.nc``).

    Returns
    -------
    xarray.Dataset
        ``score`` (point, metric): every model row, with ``task``, ``family``, ``model`` and
        ``recording`` per point; ``family_mean`` (group, metric): the mean of a family's points
        on a task (``group_task``, ``group_family``); ``reference`` (line, metric): the mean
        over a task's recordings of the ceiling and of each untrained network (``line_task``,
        ``line_model``, ``line_family``).
    """
    frame = table.to_dataframe()
    models = frame[~frame.family.isin(REFERENCE_FAMILIES)]
    groups = models.groupby(["task", "family"], sort=True)[list(METRICS)].mean()
    references = (frame[frame.family.isin(REFERENCE_FAMILIES)]
                  .groupby(["task", "family", "model"], sort=True)[list(METRICS)].mean())
    return xr.Dataset(
        {"score": (("point", "metric"), models[list(METRICS)].to_numpy(float)),
         "family_mean": (("group", "metric"), groups.to_numpy(float)),
         "reference": (("line", "metric"), references.to_numpy(float))},
        coords={"metric": list(METRICS),
                "task": ("point", models.task.to_numpy(str)),
                "family": ("point", models.family.to_numpy(str)),
                "model": ("point", models.model.to_numpy(str)),
                "recording": ("point", models.recording.to_numpy(str)),
                "group_task": ("group", groups.index.get_level_values(0).to_numpy(str)),
                "group_family": ("group", groups.index.get_level_values(1).to_numpy(str)),
                "line_task": ("line", references.index.get_level_values(0).to_numpy(str)),
                "line_family": ("line", references.index.get_level_values(1).to_numpy(str)),
                "line_model": ("line", references.index.get_level_values(2).to_numpy(str))})


@styled
def plot_figure(data: xr.Dataset):
    """Rows: recorded tasks; columns: metrics. Grey dots: a model on one recording; black bar:
    the family's mean; dashed grey: the split-half ceiling; coloured dotted: untrained
    networks."""
    tasks = sorted(set(data["group_task"].values))
    fig, axes = new_figure(len(tasks), len(METRICS), panel_size=(3.2, 2.3))
    untrained = sorted(set(data["line_model"].values[data["line_family"].values == "untrained"]))
    colours = dict(zip(untrained, index_colours(len(untrained), "tab10")))
    handles = {"ceiling": key_line("ceiling (split halves)", color=REFERENCE_COLOUR,
                                   linestyle="--"),
               "model": key_line("a model on one recording", color="0.4", marker="o",
                                 linestyle="none", markersize=3),
               "mean": key_line("family mean", color="black", marker="|", linestyle="none",
                                markersize=9)}
    handles.update({m: key_line(f"untrained: {m}", color=colours[m], linestyle=":")
                    for m in untrained})
    for row, task in enumerate(tasks):
        families = list(data["group_family"].values[data["group_task"].values == task])
        for col, metric in enumerate(METRICS):
            ax = axes[row, col]
            _draw_panel(ax, data, task, families, metric, colours)
            direction = "higher" if HIGHER_IS_CLOSER[metric] else "lower"
            ax.set_xlabel(f"{LABELS[metric]} ({direction} = closer)")
            ax.set_yticks(np.arange(len(families)), families)
            ax.set_ylabel(f"family ({task} recordings)")
    legend_outside(axes[0, -1], handles=list(handles.values()))
    return fig


def _draw_panel(ax, data, task, families, metric, colours) -> None:
    points = data.sel(metric=metric)
    for y, family in enumerate(families):
        mine = (points["task"].values == task) & (points["family"].values == family)
        values = points["score"].values[mine]
        ax.plot(values, np.full(values.size, y), "o", color="0.4", markersize=3)
        group = (data["group_task"].values == task) & (data["group_family"].values == family)
        ax.plot(points["family_mean"].values[group], [y], "|", color="black", markersize=9)
    lines = data["line_task"].values == task
    for index in np.flatnonzero(lines):
        family, model = data["line_family"].values[index], data["line_model"].values[index]
        value = points["reference"].values[index]
        if family == "ceiling":
            ax.axvline(value, color=REFERENCE_COLOUR, linestyle="--")
        else:
            ax.axvline(value, color=colours[model], linestyle=":")
    ax.set_ylim(-0.6, len(families) - 0.4)
