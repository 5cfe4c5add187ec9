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
# figures by their path under results/; baselines mirror that path (papers reuse names like fig4)
FIGURES = ["neural/figures/pca_trajectories",
           *(f"p3_dtdm/figures/{fig}"
             for fig in ("fig1", "fig2", "fig4", "fig5", "fig6", "fig7", "fig8")),
           *(f"p1_pretrain/figures/fig{n}" for n in range(3, 8)),
           *(f"p2_musim/figures/fig{n}" for n in range(2, 6))]
PIXEL_TOLERANCE = 2.0  # RMS over 0-255 grey levels


def _plot_data(path):
    ds = xr.load_dataset(path, engine="h5netcdf")
    ds.attrs = {}  # provenance holds code hashes and a timestamp; the data must match exactly
    return ds


@pytest.mark.parametrize("figure", FIGURES)
def test_figure_matches_its_baseline(figure, tiny_run, update_baselines):
    png, data = (tiny_run / "results" / f"{figure}{ext}" for ext in (".png", ".nc"))
    base_png, base_data = (BASELINES / f"{figure}{ext}" for ext in (".png", ".nc"))
    if update_baselines:
        base_png.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(png, base_png)
        _plot_data(data).to_netcdf(base_data, engine="h5netcdf")
        pytest.skip("baseline refreshed")
    xr.testing.assert_identical(_plot_data(data), _plot_data(base_data))
    assert compare_images(str(base_png), str(png), tol=PIXEL_TOLERANCE) is None
