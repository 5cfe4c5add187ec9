"""Every figure of a finished run passes the readability check
(:func:`motorloop.figures.style.layout_problems`), drawn again from the plot data that the
workflow saves beside each PNG (``<figure>.nc``).

The run is the tiny workflow (the ``tiny_run`` fixture). To check another results folder
without running the workflow (seconds, e.g. while editing a figure):
``MOTORLOOP_FIGURE_RESULTS=path/to/results pytest tests/workflow/test_figure_readability.py``.
"""

import importlib
import os
from pathlib import Path

import matplotlib.pyplot as plt
import pytest
import xarray as xr

from motorloop.figures.style import layout_problems
from tests.conftest import TINY_RUN_GROUP

RESULTS_ENV = "MOTORLOOP_FIGURE_RESULTS"
# a results folder of one's own needs no workflow run
pytestmark = [] if os.environ.get(RESULTS_ENV) else [pytest.mark.workflow, TINY_RUN_GROUP]

# each figure's path under results/ -> the drawing function its rule calls on the plot data
FIGURES = {
    "neural/figures/pca_trajectories": "figures.neural:plot_pca_trajectories",
    **{f"p1_pretrain/figures/fig{n}": f"pretrain.figures:plot_fig{n}" for n in range(3, 8)},
    "p2_musim/figures/fig2": "musim.figures.cycling:plot_fig2",
    "p2_musim/figures/fig3": "musim.figures.nusim:plot_fig3",
    "p2_musim/figures/fig4": "musim.figures.ablation:plot_fig4",
    "p2_musim/figures/fig5": "musim.figures.reaching:plot_fig5",
    **{f"p3_dtdm/figures/fig{n}": f"dtdm.figures:plot_fig{n}" for n in (1, 2, 4, 5, 6, 7)},
    "p3_dtdm/figures/fig8": "dtdm.robot_figures:plot_dtdm_fig8",
}


def draw(results: Path, figure: str):
    """The figure ``figure`` drawn from its plot data in ``results``."""
    module, function = FIGURES[figure].split(":")
    plot = getattr(importlib.import_module(f"motorloop.{module}"), function)
    return plot(xr.load_dataset(results / f"{figure}.nc", engine="h5netcdf"))


@pytest.fixture(scope="module")
def results(request) -> Path:
    folder = os.environ.get(RESULTS_ENV)
    return Path(folder) if folder else request.getfixturevalue("tiny_run") / "results"


@pytest.mark.parametrize("figure", FIGURES)
def test_figure_is_readable(figure, results):
    fig = draw(results, figure)
    try:
        problems = layout_problems(fig)
    finally:
        plt.close(fig)
    assert problems == [], f"{figure}:\n" + "\n".join(problems)
