"""P3 tables (motorloop.dtdm.summary): the paper's values as data, the statistics table beside
them, and the subjects table."""

import re
import tomllib
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from tests.conftest import ROOT

import motorloop.dtdm
from motorloop.dtdm.summary import (
    PAPER_VALUES_FILE,
    read_paper_values,
    stats_table,
    subjects_table,
    summary_table,
)
from motorloop.errors import InputError


def test_summary_table_puts_the_paper_value_beside_ours():
    table = summary_table([("states_prepost_vs_rot", "A2", 120.0),
                           ("states_pre_vs_post", "A2", 0.3)], read_paper_values())
    assert table["value"].values.tolist() == [120.0, 0.3]
    assert table["paper_value"].values[0] == pytest.approx(89.21431)
    assert np.isnan(table["paper_value"].values[1])


def test_the_package_file_holds_the_papers_fifteen_values():
    values = read_paper_values(PAPER_VALUES_FILE)
    assert len(values) == 15
    assert values[("weibull_error", "scale")] == 4.947
    assert values[("beta_ttest_lift", "t")] == -8.73572
    assert values[("pca_global", "n_pcs_max")] == 40.0
    assert all(isinstance(v, float) for v in values.values())


@pytest.mark.parametrize("text, field", [
    ("weibull_ideal: {shape: one}\n", "weibull_ideal.shape"),
    ("weibull_ideal: {shape: true}\n", "weibull_ideal.shape"),
    ("weibull_ideal: 1.062\n", "weibull_ideal"),
    ("- 1.062\n", "top level"),
    ("weibull_ideal: {shape: [1\n", "file"),
])
def test_a_bad_paper_values_file_is_an_input_error_naming_the_file_and_entry(tmp_path, text,
                                                                            field):
    path = tmp_path / "values.yaml"
    path.write_text(text)
    with pytest.raises(InputError, match=re.escape(f"{path}: {field}:")):
        read_paper_values(path)


def test_an_installed_package_has_the_paper_values_file():
    package_data = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"][
        "package-data"]
    inside = PAPER_VALUES_FILE.relative_to(Path(motorloop.dtdm.__file__).parent)
    assert PAPER_VALUES_FILE.is_file()
    assert any(inside.match(pattern) for pattern in package_data["motorloop.dtdm"])


def test_the_table_rule_reads_the_package_file_as_an_input():
    # the rule's code version covers Python only: the file must be an input to rerun the table
    rules = (ROOT / "workflow" / "rules" / "dtdm.smk").read_text()
    rule = re.search(r"^rule tabulate_dtdm_stats:\n(.*?)^    output:", rules,
                     re.DOTALL | re.MULTILINE).group(1)
    assert 'paper_values=str(SRC / "dtdm" / "paper_values.yaml")' in rule


def _artifacts():
    """The five P3 artifacts the table reads, with round numbers; fir bins 2 and 3 are lift."""
    states = xr.Dataset(
        {"ad_statistic": ("comparison", [90.0, 0.5]), "ad_p": ("comparison", [0.001, 0.6]),
         "resampled_statistic_median": 20.0, "resampled_p_median": 0.002},
        coords={"comparison": ["prepost_vs_rot", "pre_vs_post"]})
    errors = xr.Dataset(
        {"distance_ad_statistic": 60.0, "distance_ad_p": 0.001,
         "pooled_shape": ("distribution", [1.1, 1.5]), "pooled_scale": ("distribution", [2.0, 5.0]),
         "gof_statistic": ("distribution", [1.2, 1.7]), "gof_p": ("distribution", [0.3, 0.1]),
         "pooled_dtdm_error": 3.0, "pooled_tdm_error": 2.0, "pooled_cvar_error": 1.0,
         "shape": (("subject", "distribution"), [[1.0, 2.0], [1.5, 2.5]]),
         "scale": (("subject", "distribution"), [[3.0, 4.0], [3.5, 4.5]]),
         "dtdm_error": ("subject", [0.1, 0.2]), "tdm_error": ("subject", [0.3, 0.4]),
         "cvar_error": ("subject", [0.5, 0.6])},
        coords={"distribution": ["ideal", "error"], "subject": ["a", "b"]},
        attrs={"alpha": 0.1, "kl_direction": "KL(W_i || W_e)"})
    betas = xr.Dataset(
        {"is_lift_bin": ("fir_bin", [False, False, True, True]),
         "p_lift": ("fir_bin", [0.0, 0.45, 0.6, 0.9]),
         "lift_margin": ("fir_bin", [-0.5, -0.05, 0.1, 0.4]),
         "pooled_shape": (("distribution", "fir_bin"), [[9, 9, 1.0, 3.0], [9, 9, 2.0, 4.0]]),
         "pooled_scale": (("distribution", "fir_bin"), [[9, 9, 5.0, 7.0], [9, 9, 6.0, 8.0]]),
         "t_statistic": ("bin_set", [-1.5, -8.0]), "t_df": ("bin_set", [1, 1]),
         "t_p": ("bin_set", [0.2, 0.01]),
         "mean_beta_deviation": (("roi_set", "subject"), [[1.0, 2.0, 3.0], [0.5, 1.0, 1.5]])},
        coords={"distribution": ["ideal", "error"], "bin_set": ["pre_lift", "lift"],
                "roi_set": ["global", "sensorimotor"], "subject": ["a", "b", "c"],
                "fir_bin": [0, 1, 2, 3]},
        attrs={"lift_bins": "2 3", "lift_threshold": 0.5})
    keys = ("slope", "intercept", "r2_all", "r2_inliers", "n_inliers", "slope_ols", "r2_ols")
    relations = xr.Dataset(
        {**{k: ("relation", [1.0, 2.0, 3.0]) for k in keys},
         "roi_set_slope": 0.5, "roi_set_intercept": 0.0, "roi_set_r2_all": 0.9},
        coords={"relation": ["tdm", "cvar", "dtdm"]})
    features = xr.Dataset({"n_pcs_for_fraction": ("fir_bin", [30, 28, 41, 35])})
    return states, errors, betas, relations, features


def test_stats_table_has_every_result_with_the_paper_value_where_it_reports_one():
    table = stats_table(*_artifacts(), paper_values=read_paper_values())
    assert table.sizes["row"] == 55 + 4 * 3
    rows = {(r, q): (v, p) for r, q, v, p in zip(*(table[k].values for k in (
        "result", "quantity", "value", "paper_value")))}
    assert rows[("states_prepost_vs_rot", "A2")] == (90.0, pytest.approx(89.21431))
    assert rows[("weibull_error", "scale")] == (5.0, pytest.approx(4.947))
    # the beta Weibulls are averaged over the lift bins only
    assert rows[("beta_weibull_ideal_lift_bins", "shape")][0] == 2.0
    assert rows[("beta_weibull_error_lift_bins", "scale")][0] == 7.0
    assert rows[("dtdm_vs_beta_deviation", "r2_all")] == (3.0, pytest.approx(0.55))
    assert rows[("pca_global", "n_pcs_min")][0] == 28 and rows[("pca_global", "n_pcs_max")][0] == 41
    assert np.isnan(rows[("sensorimotor_vs_global", "slope")][1])
    assert int(np.isfinite(table["paper_value"].values).sum()) == 15
    assert table.attrs["lift_bins"] == "2 3" and table.attrs["alpha"] == 0.1
    # every FIR bin's P(lift) and its margin to the threshold
    assert rows[("fir_bin_1", "p_lift")][0] == 0.45
    assert rows[("fir_bin_1", "lift_margin")][0] == pytest.approx(-0.05)
    assert rows[("fir_bin_2", "is_lift_bin")][0] == 1.0
    assert table.attrs["lift_threshold"] == 0.5


def test_subjects_table_keeps_a_subject_without_errors_with_nan_errors():
    _, errors, betas, _, _ = _artifacts()
    table = subjects_table(errors, betas)
    assert table["subject"].values.tolist() == ["a", "b", "c"]
    assert table["we_scale"].sel(subject="b") == 4.5
    assert np.isnan(table["dtdm_error"].sel(subject="c"))
    assert table["beta_deviation_sensorimotor"].sel(subject="c") == 1.5
