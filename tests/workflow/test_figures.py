"""Figure regression: every figure of the tiny run against its committed baseline, on any CPU.

Plot data are compared with tolerances, never exactly: BLAS, LAPACK and torch pick their kernels
by CPU (AVX-512, AVX2, FMA or not), so the same code rounds differently on another machine, and
training steps carry that rounding forward. Each figure's tolerance is stated in ``TOLERANCES``
with the measurement it comes from. Outputs with a free sign or rotation (PCA, CCA, jPC planes)
are made canonical by the analyses themselves (``motorloop.analysis``), so they need no
tolerance for it.

The robot's Fig. 8 is the exception: its random-shooting MPC picks the best of many sampled
action sequences through a learned model, so a rounding-level change flips near-ties between
candidates and the trajectories part from trial 0 on. Its baseline checks what is stable across
CPUs: the layout of trials, phases and controllers exactly, and bounds on the values.

CI runs this file a second time under another CPU code path (``.ci/run``). After an intended
change, refresh with ``pytest tests/workflow/test_figures.py --update-baselines`` and commit
tests/baselines/.
"""

import shutil
from typing import NamedTuple

import numpy as np
import pytest
import xarray as xr
from matplotlib.testing.compare import compare_images
from tests.conftest import ROOT

BASELINES = ROOT / "tests" / "baselines"
# figures by their path under results/; baselines mirror that path (papers reuse names like fig4)
FIGURES = ["neural/figures/pca_trajectories",
           *(f"p3_dtdm/figures/{fig}"
             for fig in ("fig1", "fig2", "fig4", "fig5", "fig6", "fig7", "fig8")),
           *(f"p1_pretrain/figures/fig{n}" for n in range(3, 8)),
           *(f"p2_musim/figures/fig{n}" for n in range(2, 6))]


class Tolerance(NamedTuple):
    """How far a figure's float plot data may move between CPUs.

    ``rtol`` is relative to each value; ``atol`` is relative to the largest magnitude of the
    variable, so values that cross zero are judged on the variable's own scale. ``pixels`` is
    the RMS over 0-255 grey levels allowed between the PNGs.
    """

    rtol: float
    atol: float
    pixels: float = 2.0


# Measured: the tiny run under the normal CPU path (AVX-512 torch, OpenBLAS Haswell) against
# ATEN_CPU_CAPABILITY=default MKL_ENABLE_INSTRUCTIONS=SSE4_2 OPENBLAS_CORETYPE=Sandybridge, the
# largest relative difference of any float variable per group below, with a margin of 100.
ANALYSIS_ONLY = Tolerance(rtol=1e-9, atol=1e-9)  # float64 numpy/scipy from fixed inputs
TRAINED = Tolerance(rtol=1e-3, atol=1e-4)  # float32 torch training carries rounding forward
TOLERANCES = {
    "neural/figures/pca_trajectories": ANALYSIS_ONLY,
    **{f"p3_dtdm/figures/{fig}": ANALYSIS_ONLY
       for fig in ("fig1", "fig2", "fig4", "fig5", "fig6", "fig7")},
    **{f"p1_pretrain/figures/fig{n}": TRAINED for n in range(3, 8)},
    **{f"p2_musim/figures/fig{n}": TRAINED for n in range(2, 6)},
}
ROBOT = "p3_dtdm/figures/fig8"


def _plot_data(path):
    ds = xr.load_dataset(path, engine="h5netcdf")
    ds.attrs = {}  # provenance holds code hashes and a timestamp
    return ds


def _same_layout(actual: xr.Dataset, expected: xr.Dataset, figure: str) -> None:
    """Same variables, dims, sizes, dtypes kinds and coordinates (float coordinates to 1e-12)."""
    assert set(actual.data_vars) == set(expected.data_vars), figure
    assert dict(actual.sizes) == dict(expected.sizes), figure
    for name in expected.variables:
        a, e = actual[name], expected[name]
        assert a.dims == e.dims, f"{figure}: {name} dims {a.dims} != {e.dims}"
        assert a.dtype.kind == e.dtype.kind, f"{figure}: {name} dtype {a.dtype} != {e.dtype}"
        if name in expected.coords:
            _close(a.values, e.values, 1e-12, 1e-12, f"{figure}: coordinate {name}")


def _close(actual: np.ndarray, expected: np.ndarray, rtol: float, atol: float, what: str):
    if expected.dtype.kind != "f":
        np.testing.assert_array_equal(actual, expected, err_msg=what)
        return
    finite = np.isfinite(expected)
    np.testing.assert_array_equal(np.isfinite(actual), finite, err_msg=f"{what}: NaN pattern")
    scale = float(np.max(np.abs(expected[finite]), initial=0.0))
    np.testing.assert_allclose(actual[finite], expected[finite], rtol=rtol, atol=atol * scale,
                               err_msg=what)


def assert_plot_data_close(actual: xr.Dataset, expected: xr.Dataset, tolerance: Tolerance,
                           figure: str) -> None:
    """Plot data equal in layout and, per float variable, within ``tolerance``."""
    _same_layout(actual, expected, figure)
    for name in expected.data_vars:
        _close(actual[name].values, expected[name].values, tolerance.rtol, tolerance.atol,
               f"{figure}: {name}")


def assert_robot_data_stable(actual: xr.Dataset, expected: xr.Dataset) -> None:
    """Fig. 8: the layout exactly; the values finite where the baseline's are, and in range."""
    _same_layout(actual, expected, ROBOT)
    for name in expected.data_vars:
        a, e = actual[name].values, expected[name].values
        np.testing.assert_array_equal(np.isfinite(a), np.isfinite(e), err_msg=name)
        assert np.all(a[np.isfinite(a)] >= 0), f"{ROBOT}: negative {name}"
    assert float(actual["abs_roll_deg"].max()) <= 180.0, "a roll beyond a half turn"


def test_every_figure_has_a_tolerance():
    assert set(TOLERANCES) | {ROBOT} == set(FIGURES)


def _dataset(values, label="a"):
    return xr.Dataset({"v": (("x",), np.asarray(values, dtype=float)), "label": ("x", [label] * 3)},
                      coords={"x": [0.0, 0.5, 1.0]})


def test_plot_data_within_tolerance_pass_and_beyond_it_fail():
    expected = _dataset([1.0, -2.0, 0.0])
    tolerance = Tolerance(rtol=1e-6, atol=1e-6)

    assert_plot_data_close(_dataset([1.0 + 1e-7, -2.0, 1e-6]), expected, tolerance, "f")
    for wrong in (_dataset([1.0 + 1e-4, -2.0, 0.0]),  # beyond rtol
                  _dataset([1.0, -2.0, 1e-4]),  # beyond atol x the scale (2)
                  _dataset([1.0, np.nan, 0.0]),  # a value lost
                  _dataset([1.0, -2.0, 0.0], label="b"),  # labels are exact
                  _dataset([1.0, -2.0, 0.0]).assign_coords(x=[0.0, 0.5, 1.1])):
        with pytest.raises(AssertionError):
            assert_plot_data_close(wrong, expected, tolerance, "f")


@pytest.mark.workflow
@pytest.mark.parametrize("figure", FIGURES)
def test_figure_matches_its_baseline(figure, tiny_run, update_baselines):
    png, data = (tiny_run / "results" / f"{figure}{ext}" for ext in (".png", ".nc"))
    base_png, base_data = (BASELINES / f"{figure}{ext}" for ext in (".png", ".nc"))
    if update_baselines:
        base_png.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(png, base_png)
        _plot_data(data).to_netcdf(base_data, engine="h5netcdf")
        pytest.skip("baseline refreshed")
    if figure == ROBOT:
        assert_robot_data_stable(_plot_data(data), _plot_data(base_data))
        return  # its lines part between CPUs, so its pixels do too
    tolerance = TOLERANCES[figure]
    assert_plot_data_close(_plot_data(data), _plot_data(base_data), tolerance, figure)
    assert compare_images(str(base_png), str(png), tol=tolerance.pixels) is None
