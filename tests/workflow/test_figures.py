"""Figure regression: every figure of the tiny run against its committed baseline.

Plot data are compared exactly, pixels with a tolerance. After an intended change, refresh with
``pytest tests/workflow/test_figures.py --update-baselines`` and commit tests/baselines/.
"""

import shutil

import pytest
import xarray as xr
from matplotlib.testing.compare import compare_images

from tests.conftest import ROOT

pytestmark = pytest.mark.workflow
BASELINES = ROOT / "tests" / "baselines"
FIGURES = {"pca_trajectories": "results/neural/figures"}
PIXEL_TOLERANCE = 2.0  # RMS over 0-255 grey levels


def _plot_data(path):
    ds = xr.load_dataset(path, engine="h5netcdf")
    ds.attrs = {}  # provenance holds code hashes and a timestamp; the data must match exactly
    return ds


@pytest.mark.parametrize("name", sorted(FIGURES))
def test_figure_matches_its_baseline(name, tiny_run, update_baselines):
    folder = tiny_run / FIGURES[name]
    png, data = folder / f"{name}.png", folder / f"{name}.nc"
    if update_baselines:
        BASELINES.mkdir(exist_ok=True)
        shutil.copy2(png, BASELINES / png.name)
        _plot_data(data).to_netcdf(BASELINES / data.name, engine="h5netcdf")
        pytest.skip("baseline refreshed")
    xr.testing.assert_identical(_plot_data(data), _plot_data(BASELINES / data.name))
    assert compare_images(str(BASELINES / png.name), str(png), tol=PIXEL_TOLERANCE) is None
