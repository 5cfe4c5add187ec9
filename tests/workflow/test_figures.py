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

The baselines are made on a CPU's own vectorised kernels (fixture ``tiny_run_native``; each
baseline records them in its ``torch_kernels`` attribute) and CI compares the tiny run made
with torch's portable kernels (``tiny_run``, ``ATEN_CPU_CAPABILITY=default``), so every
comparison in CI crosses CPU code paths and a baseline that holds only on the CPU that made it
fails. The comparison on this CPU's own path is the slow test (``pytest -m slow``). After an
intended change, refresh with ``pytest tests/workflow/test_figures.py --update-baselines -m
slow`` (on a CPU with AVX2 or AVX-512) and commit tests/baselines/.
"""

import shutil
from typing import NamedTuple

import numpy as np
import pytest
import xarray as xr
from matplotlib.testing.compare import compare_images
from tests.conftest import ROOT, TINY_RUN_GROUP
from tests.workflow.conftest import PORTABLE, torch_kernels

BASELINES = ROOT / "tests" / "baselines"
# figures by their path under results/; baselines mirror that path (papers reuse names like fig4)
FIGURES = ["neural/figures/pca_trajectories",
           *(f"p3_dtdm/figures/{fig}"
             for fig in ("fig1", "fig2", "fig4", "fig5", "fig6", "fig7", "fig8")),
           *(f"p1_pretrain/figures/fig{n}" for n in range(3, 8)),
           *(f"p2_musim/figures/fig{n}" for n in range(2, 6)),
           "cross_paradigm/figure"]


class Tolerance(NamedTuple):
    """How far a figure's float plot data may move between CPUs.

    ``rtol`` is relative to each value; ``atol`` is relative to the largest magnitude of the
    variable, so values that cross zero are judged on the variable's own scale. ``pixels`` is
    the RMS over 0-255 grey levels allowed between the PNGs. ``variables`` loosens single
    variables that a figure draws from ill-conditioned quantities, each with its reason.
    """

    rtol: float
    atol: float
    pixels: float = 2.0
    variables: dict | None = None  # variable -> (rtol, atol) where it differs from the figure's


# Measured (tiny run of 296a15f, 2-core AMD EPYC): the normal CPU path (torch AVX-512, OpenBLAS
# Haswell) against torch's portable kernels and OpenBLAS Sandybridge (ATEN_CPU_CAPABILITY=default
# OPENBLAS_CORETYPE=Sandybridge), the largest difference of any float variable relative to its
# variable's largest magnitude: 1.5e-12 where only numpy/scipy ran on fixed inputs (P3 Fig. 7's
# R²), 1.7e-5 where torch trained the model drawn (P1 Fig. 5's AUCs; relative to the value
# 2.1e-5). Each tolerance is about 100 times its group's worst case.
ANALYSIS_ONLY = Tolerance(rtol=1e-10, atol=1e-10)
TRAINED = Tolerance(rtol=1e-3, atol=1e-3)
# P2 Fig. 4's angle histograms: in the tiny run an ablated controller's state barely moves, so
# the angle of its forward difference is set by rounding (measured between the two paths: the
# fractions move by 0.23 of their largest, the circular means by 0.08 rad, 6.0 RMS pixels).
# Their layout is still exact, each window's fractions still sum to 1 (checked below), and the
# other variables keep the TRAINED tolerance.
ABLATION_ANGLES = TRAINED._replace(
    pixels=12.0, variables={"angle_fraction": (0.0, 1.0), "angle_circular_mean": (0.0, 0.2)})
TOLERANCES = {
    "neural/figures/pca_trajectories": ANALYSIS_ONLY,
    **{f"p3_dtdm/figures/{fig}": ANALYSIS_ONLY
       for fig in ("fig1", "fig2", "fig4", "fig5", "fig6", "fig7")},
    **{f"p1_pretrain/figures/fig{n}": TRAINED for n in range(3, 8)},
    **{f"p2_musim/figures/fig{n}": TRAINED for n in (2, 3, 5)},
    "p2_musim/figures/fig4": ABLATION_ANGLES,
    "cross_paradigm/figure": TRAINED,  # scores of trained models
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
        rtol, atol = (tolerance.variables or {}).get(name, (tolerance.rtol, tolerance.atol))
        _close(actual[name].values, expected[name].values, rtol, atol, f"{figure}: {name}")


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


def _baseline_kernels(path) -> str:
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        return ds.attrs.get("torch_kernels", "not recorded")


@pytest.mark.workflow
@TINY_RUN_GROUP  # the run is requested by name (getfixturevalue)
@pytest.mark.parametrize("run", ["tiny_run",
                                 pytest.param("tiny_run_native", marks=pytest.mark.slow)])
@pytest.mark.parametrize("figure", FIGURES)
def test_figure_matches_its_baseline(figure, run, request, update_baselines):
    if update_baselines and run != "tiny_run_native":
        pytest.skip("baselines come from the run on this CPU's own kernels (-m slow)")
    workdir = request.getfixturevalue(run)
    png, data = (workdir / "results" / f"{figure}{ext}" for ext in (".png", ".nc"))
    base_png, base_data = (BASELINES / f"{figure}{ext}" for ext in (".png", ".nc"))
    if update_baselines:
        (made_with,) = set(torch_kernels(workdir).values())
        if made_with == PORTABLE:
            pytest.fail("torch runs its portable kernels on this CPU: baselines made here would "
                        "not check another CPU path in CI")
        base_png.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(png, base_png)
        _plot_data(data).assign_attrs(torch_kernels=made_with).to_netcdf(base_data,
                                                                         engine="h5netcdf")
        pytest.skip("baseline refreshed")
    # CI's run uses the portable kernels: the comparison crosses CPU paths only if the
    # baseline was made on vectorised ones
    assert _baseline_kernels(base_data) not in (PORTABLE, "not recorded"), base_data
    if figure == ROBOT:
        assert_robot_data_stable(_plot_data(data), _plot_data(base_data))
        return  # its lines part between CPUs, so its pixels do too
    tolerance = TOLERANCES[figure]
    actual = _plot_data(data)
    assert_plot_data_close(actual, _plot_data(base_data), tolerance, figure)
    if "angle_fraction" in actual:
        sums = actual["angle_fraction"].sum("angle", skipna=False).values
        np.testing.assert_allclose(sums[np.isfinite(sums)], 1.0, atol=1e-12)
    assert compare_images(str(base_png), str(png), tol=tolerance.pixels) is None
