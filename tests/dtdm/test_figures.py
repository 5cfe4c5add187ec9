"""P3 figure data functions (motorloop.dtdm.figures): what is drawn, computed exactly."""

import matplotlib.figure
import numpy as np
import pytest
import xarray as xr
from scipy import stats

from motorloop.dtdm import figures as p3


def _error_weibulls():
    subjects = ["a", "b", "c", "d", "e"]
    return xr.Dataset(
        {
            "shape": (("subject", "distribution"), np.tile([1.0, 2.0], (5, 1))),
            "scale": (("subject", "distribution"), np.tile([2.0, 5.0], (5, 1))),
            "dtdm_error": ("subject", [3.0, 1.0, 5.0, 2.0, 4.0]),
            "density": (("subject", "distribution", "distance_bin"), np.ones((5, 2, 4)) / 8),
            "pooled_density": (("distribution", "distance_bin"), np.ones((2, 4)) / 8),
            "distance_edges": ("distance_edge", np.linspace(0, 8, 5)),
            "pooled_shape": ("distribution", [1.0, 2.0]),
            "pooled_scale": ("distribution", [2.0, 5.0]),
            "gof_statistic": ("distribution", [0.5, 0.7]), "gof_p": ("distribution", [0.3, 0.2]),
            "distance_ad_statistic": 42.0,
        },
        coords={"subject": subjects, "distribution": ["ideal", "error"]})


def _relations():
    x = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    return xr.Dataset(
        {"x": ("subject", x), "y": (("relation", "subject"), np.stack([x, 2 * x, 3 * x])),
         "inlier": (("relation", "subject"), np.ones((3, 5), dtype=bool)),
         "slope": ("relation", [1.0, 2.0, 3.0]), "intercept": ("relation", [0.0, 1.0, -1.0]),
         "r2_all": ("relation", [1.0, 1.0, 1.0]), "r2_inliers": ("relation", [1.0, 1.0, 1.0])},
        coords={"relation": ["tdm", "cvar", "dtdm"], "subject": ["a", "b", "c", "d", "e"]})


def test_representative_subjects_are_nearest_the_quartiles_of_the_dtdm_error():
    assert p3.representative_subjects(_error_weibulls()["dtdm_error"]) == ["d", "e"]


def test_chosen_subjects_must_exist():
    with pytest.raises(ValueError, match=r"fig7 subjects \['zz'\]"):
        p3.representative_subjects(_error_weibulls()["dtdm_error"], ["a", "zz"])


def test_fig5_curves_are_the_fitted_weibull_densities():
    data = p3.fig5_data(_error_weibulls())
    grid = data["distance"].values
    assert grid[-1] == 8.0 and grid[0] > 0
    np.testing.assert_allclose(data["pdf"].sel(distribution="error").values,
                               stats.weibull_min.pdf(grid, 2.0, scale=5.0))


def test_fig7_lines_run_across_the_subjects_x_range():
    data = p3.fig7_data(_error_weibulls(), _relations())
    assert data["line_x"].values.tolist() == [1.0, 5.0]
    assert data["line"].sel(relation="cvar").values.tolist() == [3.0, 11.0]
    assert data["shown_subject"].values.tolist() == ["d", "e"]
    assert isinstance(p3.plot_fig7(data), matplotlib.figure.Figure)


def _beta_weibulls():
    conditions = ["pre_2_4", "rot_11"]
    scale = np.array([[1.0, 1.0, 1.0], [1.0, 2.0, 4.0]])
    return xr.Dataset(
        {"condition_shape": (("condition", "fir_bin"), np.full((2, 3), 2.0)),
         "condition_scale": (("condition", "fir_bin"), scale),
         "condition_mean": (("condition", "fir_bin"), scale * 0.886),
         "pooled_mean": (("distribution", "fir_bin"), scale * 0.886),
         "is_lift_bin": ("fir_bin", [False, False, True]),
         "group": ("condition", ["pre", "rot"])},
        coords={"condition": conditions, "fir_bin": [0, 1, 2],
                "distribution": ["ideal", "error"]})


def test_fig6_gives_each_shown_bin_its_own_distance_grid():
    data = p3.fig6_data(_beta_weibulls(), bins=[0, 2])
    assert data["distance"].sel(shown_bin=2).values[-1] == pytest.approx(12.0)
    assert data["distance"].sel(shown_bin=0).values[-1] == pytest.approx(3.0)
    grid = data["distance"].sel(shown_bin=2).values
    np.testing.assert_allclose(data["pdf"].sel(condition="rot_11", shown_bin=2).values,
                               stats.weibull_min.pdf(grid, 2.0, scale=4.0))
    assert isinstance(p3.plot_fig6(data), matplotlib.figure.Figure)


def test_fig6_bins_outside_the_data_are_an_error():
    with pytest.raises(ValueError, match=r"fig6 bins \[15\] are not FIR bins"):
        p3.fig6_data(_beta_weibulls(), bins=[0, 15])


def test_fig4_reports_the_pre_post_vs_rotation_statistic():
    tests = xr.Dataset(
        {"count": (("condition", "state_bin"), np.ones((2, 3))),
         "resampled_count": (("condition", "state_bin"), np.ones((2, 3))),
         "edges": ("edge", [0.0, 1.0, 2.0, 3.0]), "n": ("condition", [3, 3]),
         "group": ("condition", ["pre", "rot"]),
         "ad_statistic": ("comparison", [80.0, 0.5]), "resampled_statistic_median": 30.0},
        coords={"condition": ["pre_2_4", "rot_11"],
                "comparison": ["prepost_vs_rot", "pre_vs_post"]})
    data = p3.fig4_data(tests)
    assert float(data["ad_statistic"]) == 80.0
    assert isinstance(p3.plot_fig4(data), matplotlib.figure.Figure)
