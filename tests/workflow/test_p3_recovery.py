"""P3 parameter recovery (profiles/p3_recovery.yaml): the generator is configured from the
paper's distance Weibulls, rotation-state A², lift-bin beta t and the TDM, CVaR and DTDM
relation R², and the P3 stage recovers each within its confidence interval.

This is recovery, not reproduction: it shows that the pipeline would find the paper's numbers
in data that have them, not that the built-in data have them.
"""

import subprocess

import numpy as np
import pandas as pd
import pytest
import xarray as xr
import yaml
from tests.workflow.conftest import SNAKEMAKE, job_environment

from motorloop.dtdm.summary import read_paper_values
from motorloop.synth.betas import deviation_targets

pytestmark = pytest.mark.workflow

STATS = "results/p3_dtdm/tables/stats.csv"
ERRORS = "results/p3_dtdm/behaviour/error_weibulls.nc"


@pytest.fixture(scope="module")
def recovery_run(repo_copy, tmp_path_factory):
    workdir = tmp_path_factory.mktemp("p3_recovery")
    cmd = [*SNAKEMAKE, "--snakefile", str(repo_copy / "Snakefile"), "--directory", str(workdir),
           "--configfile", str(repo_copy / "profiles" / "p3_recovery.yaml"), "--cores", "2",
           STATS]
    result = subprocess.run(cmd, capture_output=True, text=True, env=job_environment())
    assert result.returncode == 0, f"snakemake failed:\n{result.stdout}\n{result.stderr}"
    return workdir


@pytest.fixture(scope="module")
def recovery_stats(recovery_run):
    return pd.read_csv(recovery_run / STATS).set_index(["result", "quantity"])


def test_every_paper_value_has_a_within_ci_entry(recovery_stats):
    rows = recovery_stats.loc[recovery_stats["paper_value"].notna()]
    assert len(rows) == len(read_paper_values())
    assert {"ci_low", "ci_high", "within_ci"} <= set(recovery_stats.columns)
    known = rows["within_ci"].notna()
    # within_ci says whether the paper's value lies in the row's own interval
    inside = (rows["paper_value"] >= rows["ci_low"]) & (rows["paper_value"] <= rows["ci_high"])
    assert (rows.loc[known, "within_ci"].astype(bool) == inside[known]).all()


@pytest.mark.parametrize("result", ["weibull_ideal", "weibull_error"])
@pytest.mark.parametrize("quantity", ["shape", "scale"])
def test_the_papers_distance_weibulls_are_recovered_within_their_ci(recovery_stats, result,
                                                                     quantity):
    row = recovery_stats.loc[(result, quantity)]
    assert row["ci_low"] < row["value"] < row["ci_high"]
    assert row["within_ci"] == 1.0, (result, quantity, row.to_dict())
    # and the interval is narrow enough to mean something: at most 40 % of the value wide (the
    # subjects' spread of scales, profile header, makes the subject bootstrap's 7-33 %)
    assert row["ci_high"] - row["ci_low"] < 0.4 * row["value"]
    assert np.isclose(row["value"], row["paper_value"], rtol=0.1)


def test_the_papers_state_a2_is_recovered_within_its_ci(recovery_stats):
    # the generator offsets each subject's states so that the pooled A² is the paper's (the
    # within-subject distances, and so the Weibulls above, do not change)
    row = recovery_stats.loc[("states_prepost_vs_rot", "A2")]
    assert row["ci_low"] < row["value"] < row["ci_high"]
    assert row["within_ci"] == 1.0, row.to_dict()
    assert np.isclose(row["value"], row["paper_value"], rtol=0.25)
    # and the pre/post vs rotation difference is still significant, as in the paper (p < 0.01)
    assert recovery_stats.loc[("states_prepost_vs_rot", "p"), "value"] <= 0.01


def test_the_papers_lift_bin_beta_t_is_recovered_within_its_ci(recovery_stats):
    # the generator sizes the subjects' rotation deviations so that their t is the paper's; the
    # pipeline measures it through the treelet features and the distance Weibulls of the betas
    row = recovery_stats.loc[("beta_ttest_lift", "t")]
    assert row["ci_low"] < row["value"] < row["ci_high"]
    assert row["within_ci"] == 1.0, row.to_dict()
    # the noise floor of the measured distances shrinks |t| a little (profile header: ~2.5 %)
    assert np.isclose(row["value"], row["paper_value"], rtol=0.1), row.to_dict()


def test_the_pre_lift_bins_have_no_deviation(recovery_stats):
    # not configured (the paper's pre-lift t, -1.57, is not significant either): no deviation
    # is generated before lift, so the pre-lift test finds none
    assert recovery_stats.loc[("beta_ttest_pre_lift", "p"), "value"] > 0.05


def _configured_r2(repo_copy):
    profile = yaml.safe_load((repo_copy / "profiles" / "p3_recovery.yaml").read_text())
    return profile["synth"]["betas"]["deviation_model"]["r2"]


@pytest.mark.parametrize("relation", ["tdm", "cvar", "dtdm"])
def test_the_configured_relation_r2_is_recovered_within_its_ci(recovery_stats, repo_copy,
                                                                relation):
    # the generator sets the sizes' R² with each configured error in these very subjects
    target = _configured_r2(repo_copy)[relation]
    rows = recovery_stats.xs(f"{relation}_vs_beta_deviation", level="result")
    r2 = rows.loc["r2_all"]
    assert target == r2["paper_value"]
    assert r2["ci_low"] <= r2["value"] < r2["ci_high"]
    assert r2["within_ci"] == 1.0, r2.to_dict()
    # the least-squares R² of the measured deviations keeps the target (the measurement is
    # affine in the size), and the RANSAC line's R² on all subjects can only be lower
    assert rows.loc["r2_ols", "value"] == pytest.approx(target, abs=0.05)
    assert r2["value"] <= rows.loc["r2_ols", "value"] + 1e-9
    assert rows.loc["slope_ols", "value"] > 0


def test_the_papers_three_r2_are_configured_and_the_subjects_errors_admit_them(recovery_run,
                                                                            repo_copy):
    # the profile configures the paper's three R²; the subjects' spread of state scales is what
    # lets one deviation have all three (rho' C^-1 rho <= 1 for these subjects' errors)
    errors = xr.open_dataset(recovery_run / ERRORS)
    paper = read_paper_values()
    configured = _configured_r2(repo_copy)
    assert configured == {k: paper[(f"{k}_vs_beta_deviation", "r2_all")]
                          for k in ("tdm", "cvar", "dtdm")}
    e = np.column_stack([errors[f"{k}_error"].values for k in configured])
    z = (e - e.mean(axis=0)) / e.std(axis=0, ddof=1)
    rho = np.sqrt(list(configured.values()))
    assert rho @ np.linalg.solve(z.T @ z / (len(z) - 1), rho) < 0.9
    deviation_targets(e, list(configured.values()), paper[("beta_ttest_lift", "t")], seed=0)


def test_dtdm_explains_the_deviations_best(recovery_stats):
    # the paper's claim (DTDM 0.55 above TDM 0.44 and CVaR 0.46) holds for the least-squares R²
    r2 = {k: recovery_stats.loc[(f"{k}_vs_beta_deviation", "r2_ols"), "value"]
          for k in ("tdm", "cvar", "dtdm")}
    assert r2["dtdm"] > max(r2["tdm"], r2["cvar"]), r2
