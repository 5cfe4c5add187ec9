"""One look for every figure, rendered the same way everywhere (Agg, fixed fonts and sizes)."""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)

RC = {
    "font.family": "DejaVu Sans",  # ships with matplotlib, so glyphs match everywhere
    "font.size": 8,
    "axes.titlesize": 9,
    "axes.labelsize": 8,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "figure.dpi": 100,
    "savefig.dpi": 100,
    "lines.linewidth": 1.0,
    "svg.hashsalt": "motorloop",
    "path.simplify": False,
}
PNG_METADATA = {"Software": None}  # no version string: identical pixels give identical files


def new_figure(n_rows: int, n_cols: int, panel_size=(2.4, 2.2)):
    """A figure with a grid of axes in the project style; returns (figure, 2-D array of axes)."""
    with plt.rc_context(RC):
        fig, axes = plt.subplots(n_rows, n_cols, squeeze=False,
                                 figsize=(panel_size[0] * n_cols, panel_size[1] * n_rows),
                                 layout="constrained")
    return fig, axes


def grouped_bars(ax, values, groups, members, ylabel):
    """Bars of ``values`` (group, member) side by side per group, one colour per member."""
    width = 0.8 / len(members)
    for i, member in enumerate(members):
        ax.bar(np.arange(len(groups)) + i * width, values[:, i] if values.ndim > 1 else values,
               width, label=str(member))
    ax.set_xticks(np.arange(len(groups)) + 0.4 - width / 2, [str(g) for g in groups],
                  rotation=20)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=6, frameon=False)


def save_figure(fig, path: str | os.PathLike) -> Path:
    """Write ``fig`` as PNG atomically and close it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp.png")
    with plt.rc_context(RC):
        fig.savefig(tmp, format="png", metadata=PNG_METADATA)
    plt.close(fig)
    tmp.replace(path)
    return path
