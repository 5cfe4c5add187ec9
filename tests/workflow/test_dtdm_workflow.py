"""The P3 stage on the tiny profile: results contract, reruns, logged exclusions and bad input."""

import re

import numpy as np
import pandas as pd
import pytest
from tests.workflow.conftest import snakemake
from tests.workflow.test_tiny_workflow import _planned_jobs

from motorloop.io.artifacts import read_artifact

pytestmark = pytest.mark.workflow

P3 = "results/p3_dtdm"
FIGURES = ("fig1", "fig2", "fig4", "fig5", "fig6", "fig7")
RULES = ("compute_lift_states", "compare_state_distributions", "fit_error_distributions",
         "transform_betas", "compare_beta_distributions", "relate_errors_to_betas",
         "tabulate_dtdm_stats")


def test_p3_results_contract(tiny_run):
    for fig in FIGURES:
        assert (tiny_run / P3 / "figures" / f"{fig}.png").stat().st_size > 0
        read_artifact(tiny_run / P3 / "figures" / f"{fig}.nc")
    for table in ("stats", "subjects", "lift_exclusions"):
        assert (tiny_run / P3 / "tables" / f"{table}.csv").is_file()
        read_artifact(tiny_run / P3 / "tables" / f"{table}.nc")
    for rule in RULES:
        logs = list((tiny_run / "results/logs" / rule).glob("*.log"))
        assert logs and logs[0].stat().st_size > 0, rule


def test_stats_table_holds_a2_p_weibull_t_and_r2(tiny_run):
    table = pd.read_csv(tiny_run / P3 / "tables/stats.csv")
    value = table.set_index(["result", "quantity"])["value"]
    for key in [("states_prepost_vs_rot", "A2"), ("states_prepost_vs_rot", "p"),
                ("states_prepost_vs_rot_resampled", "A2_median"),
                ("distances_error_vs_ideal", "A2"),
                ("weibull_ideal", "shape"), ("weibull_error", "scale"),
                ("weibull_error", "gof_p"), ("beta_ttest_lift", "t"),
                ("beta_ttest_pre_lift", "t"), ("dtdm_vs_beta_deviation", "r2_all"),
                ("tdm_vs_beta_deviation", "r2_ols"), ("sensorimotor_vs_global", "slope")]:
        assert np.isfinite(value[key]), key
    assert value["states_prepost_vs_rot", "A2"] > value["states_pre_vs_post", "A2"]
    assert value["weibull_error", "scale"] > value["weibull_ideal", "scale"]
    assert table["paper_value"].notna().sum() >= 10


def test_lift_bins_and_their_posteriors_are_logged(tiny_run):
    log = (tiny_run / "results/logs/compare_beta_distributions/beta_weibulls.log").read_text()
    assert "lift bins (P > 0.5): [15, 16]; pre-lift bins: [0, 1]" in log
    assert re.search(r"P\(lift \| bin\): 0\.000 .* 0\.541", log)


def test_every_subject_is_counted_in_the_exclusion_table(tiny_run):
    counts = pd.read_csv(tiny_run / P3 / "tables/lift_exclusions.csv")
    assert len(counts) == 4
    assert (counts.n_valid + counts.n_no_lift + counts.n_outside_conditions
            == counts.n_trials - counts.n_other_grasp).all()


def test_changing_the_cvar_level_reruns_only_what_depends_on_it(repo_copy, tiny_run):
    result = snakemake(repo_copy, tiny_run, "-n", "--config", "dtdm={cvar_alpha: 0.2}")
    assert _planned_jobs(result) == {"fit_error_distributions": 1, "relate_errors_to_betas": 1,
                                     "tabulate_dtdm_stats": 1, "plot_dtdm_figure": 3,
                                     "summarise_benchmarks": 1, "all": 1}


def test_a_subject_without_any_lift_is_logged_and_left_out(repo_copy, tiny_run, tmp_path):
    lift = pd.read_csv(tiny_run / "results/data/lift.tsv", sep="\t")
    lift.loc[lift.subject == "sub-02", "height_mm"] = 0.0
    path = tmp_path / "lift.tsv"
    lift.to_csv(path, sep="\t", index=False)
    work = tmp_path / "work"
    snakemake(repo_copy, work, f"{P3}/tables/stats.csv", "--config", f"data={{lift: {path}}}")
    log = (work / "results/logs/compute_lift_states/lift_states.log").read_text()
    n = int((lift.subject == "sub-02").groupby([lift.run, lift.trial]).any().sum())
    assert (f"sub-02 excluded from the per-subject analyses: no valid trials ({n} of {n} "
            "without a detectable lift)") in log
    relations = (work / "results/logs/relate_errors_to_betas/relations.log").read_text()
    assert "sub-02 has betas but no behavioural errors (excluded from the relations)" in relations
    subjects = pd.read_csv(work / P3 / "tables/subjects.csv").set_index("subject")
    assert np.isnan(subjects.loc["sub-02", "dtdm_error"])
    assert np.isfinite(subjects.loc["sub-02", "beta_deviation_global"])


@pytest.mark.parametrize("edit, message", [
    ("drop_roi", ("design cells missing, first subject=sub-01, run=2, condition=post_12_14, "
                  "fir_bin=0, roi=GM Cerebellum L")),
    ("nan", "column 'beta': 1 NaN, infinite or non-numeric values"),
])
def test_bad_betas_stop_the_p3_stage_with_one_clear_line(repo_copy, tiny_run, tmp_path, edit,
                                                         message):
    betas = pd.read_csv(tiny_run / "results/data/betas.tsv", sep="\t")
    if edit == "drop_roi":
        betas = betas[~((betas.run == 2) & (betas.roi == "GM Cerebellum L"))]
    else:
        betas.loc[123, "beta"] = np.nan
    path = tmp_path / "betas.tsv"
    betas.to_csv(path, sep="\t", index=False)
    work = tmp_path / "work"
    result = snakemake(repo_copy, work, f"{P3}/betas/features.nc", "--config",
                       f"data={{betas: {path}}}", check=False)
    assert result.returncode != 0
    log = (work / "results/logs/ingest_betas/betas.log").read_text()
    assert message in log
    assert "Traceback" not in log
    assert not (work / P3 / "betas/features.nc").exists()


def test_the_beta_image_route_reads_the_same_betas_as_the_table(repo_copy, tiny_run, tmp_path):
    snakemake(repo_copy, tmp_path, f"{P3}/betas/features.nc", "--config",
              "dtdm={betas_source: nifti}")
    images = read_artifact(tmp_path / P3 / "ingested/beta_images.nc")["beta"]
    table = read_artifact(tiny_run / P3 / "ingested/betas.nc")["beta"]
    images = images.sel(roi=table["roi"], condition=table["condition"])
    np.testing.assert_allclose(images.values, table.values, atol=1e-6)
    assert (tmp_path / "results/data/beta_images/manifest.tsv").is_file()


def test_the_robot_table_has_three_seeds_per_controller_and_trials_to_adapt(tiny_run, config):
    table = pd.read_csv(tiny_run / P3 / "tables/robot.csv")
    seeds = config["dtdm"]["robot"]["adaptation_seeds"]
    assert len(seeds) >= 3
    assert (table.groupby("arm")["seed"].nunique() == len(seeds)).all()
    # NaN exactly for the runs that never came back below their threshold
    assert (table["adapted"] == table["trials_to_adapt"].notna()).all()
    adapted = table[table["adapted"]]
    assert len(adapted) > 0 and (adapted["trials_to_adapt"] >= 0).all()
    summary = pd.read_csv(tiny_run / P3 / "tables/robot_summary.csv").set_index("arm")
    counts = table.groupby("arm")["adapted"].agg(["size", "sum"])
    assert (summary.loc[counts.index, "n_runs"] == counts["size"]).all()
    assert (summary.loc[counts.index, "n_adapted"] == counts["sum"]).all()
    means = table.groupby("arm")["mean_abs_roll_post_deg"].mean()
    np.testing.assert_allclose(summary.loc[means.index, "mean_abs_roll_post_deg_mean"], means,
                               rtol=1e-5)  # the CSV keeps 6 significant digits
    assert (summary["mean_abs_roll_post_deg_ci_low"] <= summary["mean_abs_roll_post_deg_mean"]).all()


def test_fig8_shows_the_mean_and_interval_over_the_seeds(tiny_run, config):
    data = read_artifact(tiny_run / P3 / "figures/fig8.nc")
    assert data.attrs["n_seeds"] == len(config["dtdm"]["robot"]["adaptation_seeds"])
    low, high = data["abs_roll_ci_low"].values, data["abs_roll_ci_high"].values
    assert np.isfinite(low).all() and (low <= data["abs_roll_deg"].values + 1e-12).all()
    assert (high >= data["abs_roll_deg"].values - 1e-12).all() and (high > low).any()


def test_stats_table_reports_each_fir_bins_lift_posterior_and_margin(tiny_run, config):
    table = pd.read_csv(tiny_run / P3 / "tables/stats.csv").set_index(["result", "quantity"])
    threshold = config["dtdm"]["betas"]["lift_threshold"]
    for k in range(config["dtdm"]["betas"]["n_fir_bins"]):
        p, margin = (table.loc[(f"fir_bin_{k}", q), "value"] for q in ("p_lift", "lift_margin"))
        assert margin == pytest.approx(p - threshold, abs=1e-5)  # 6 significant digits
        assert table.loc[(f"fir_bin_{k}", "is_lift_bin"), "value"] == float(margin > 0)
    assert {"ci_low", "ci_high", "within_ci"} <= set(table.columns)
