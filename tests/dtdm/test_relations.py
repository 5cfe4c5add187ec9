"""P3 relations: RANSAC lines of the errors against the beta deviation
(motorloop.dtdm.relations)."""

import numpy as np
import pytest
import xarray as xr

from motorloop.dtdm.relations import beta_relations, error_relations, roi_set_relation
from motorloop.errors import InputError


def _errors(subjects, tdm, cvar, dtdm_):
    return xr.Dataset({"tdm_error": ("subject", tdm), "cvar_error": ("subject", cvar),
                       "dtdm_error": ("subject", dtdm_)}, coords={"subject": subjects})


def test_exact_lines_are_recovered_with_r2_one():
    x = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    subjects = [f"s{i}" for i in range(5)]
    errors = _errors(subjects, 2 * x + 1, 0.5 * x, 3 * x - 2)
    deviation = xr.DataArray(x, dims="subject", coords={"subject": subjects})
    out = error_relations(errors, deviation, seed=0)
    np.testing.assert_allclose(out["slope"].values, [2.0, 0.5, 3.0])
    np.testing.assert_allclose(out["intercept"].values, [1.0, 0.0, -2.0], atol=1e-12)
    np.testing.assert_allclose(out["r2_all"].values, 1.0)
    assert out["n_inliers"].values.tolist() == [5, 5, 5]


def test_only_subjects_with_both_errors_and_betas_enter():
    subjects = ["a", "b", "c", "d"]
    x = np.array([1.0, 2.0, 3.0, 4.0])
    errors = _errors(subjects, x, x, x)
    deviation = xr.DataArray([1.0, 2.0, 4.0, 9.0], dims="subject",
                             coords={"subject": ["a", "b", "d", "z"]})
    out = error_relations(errors, deviation, seed=0)
    assert out["subject"].values.tolist() == ["a", "b", "d"]
    assert int(out["n_subjects"]) == 3


def test_fewer_than_three_shared_subjects_is_an_input_error():
    errors = _errors(["a", "b"], [1.0, 2.0], [1.0, 2.0], [1.0, 2.0])
    deviation = xr.DataArray([1.0, 2.0], dims="subject", coords={"subject": ["a", "b"]})
    with pytest.raises(InputError, match="2 subjects have both"):
        error_relations(errors, deviation, seed=0)


def test_an_outlier_subject_is_left_out_of_the_line():
    x = np.arange(1.0, 9.0)
    y = 2 * x
    y[3] = 40.0
    subjects = [f"s{i}" for i in range(8)]
    out = error_relations(_errors(subjects, y, y, y),
                          xr.DataArray(x, dims="subject", coords={"subject": subjects}),
                          seed=0)
    assert float(out["slope"].sel(relation="dtdm")) == pytest.approx(2.0)
    assert not out["inlier"].sel(relation="dtdm", subject="s3")
    assert float(out["r2_inliers"].sel(relation="dtdm")) == pytest.approx(1.0)
    assert float(out["r2_all"].sel(relation="dtdm")) < 1.0


def test_roi_set_relation_of_proportional_deviations():
    rng = np.random.default_rng(0)
    g = rng.uniform(1, 5, (4, 7, 3))
    dev = xr.DataArray(np.stack([g, 0.5 * g]), dims=("roi_set", "subject", "condition",
                                                     "fir_bin"),
                       coords={"roi_set": ["global", "sensorimotor"]})
    out = roi_set_relation(dev, seed=0)
    assert float(out["slope"]) == pytest.approx(0.5)
    assert float(out["r2_all"]) == pytest.approx(1.0)


def test_beta_relations_are_the_global_error_lines_and_the_roi_set_line():
    x = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    subjects = [f"s{i}" for i in range(5)]
    errors = _errors(subjects, 2 * x + 1, 0.5 * x, 3 * x - 2)
    deviation = np.stack([x, 10 * x])  # the sensorimotor set must not enter the error lines
    g = np.random.default_rng(0).uniform(1, 5, (5, 7, 3))
    betas = xr.Dataset(
        {"mean_beta_deviation": (("roi_set", "subject"), deviation),
         "condition_deviation": (("roi_set", "subject", "condition", "fir_bin"),
                                 np.stack([g, 0.5 * g]))},
        coords={"roi_set": ["global", "sensorimotor"], "subject": subjects})
    out = beta_relations(errors, betas, seed=0)
    np.testing.assert_allclose(out["slope"].values, [2.0, 0.5, 3.0])
    assert float(out["roi_set_slope"]) == pytest.approx(0.5)
    assert float(out["roi_set_r2_all"]) == pytest.approx(1.0)
    assert {"roi_set_intercept", "roi_set_r2_inliers"} <= set(out.data_vars)
