"""Steps of the P3 stage (Mitchell et al. 2021): lift states, DTDM errors, beta deviations, figures.

The science lives in :mod:`motorloop.dtdm` (states, betas, relations, summary, figures); each
step reads its artifacts, calls it, logs what was excluded and why, and writes its outputs.
"""

from __future__ import annotations

import functools
import logging

import numpy as np

from motorloop.errors import InputError
from motorloop.io.artifacts import read_artifact, write_artifact, write_table
from motorloop.steps._common import attrs_for, seed_for

# the steps, one per rule
__all__ = [
    "compare_beta_distributions",
    "compare_state_distributions",
    "compute_lift_states",
    "fit_error_distributions",
    "ingest_beta_images",
    "plot_dtdm_figure",
    "relate_errors_to_betas",
    "synthesize_beta_images",
    "tabulate_dtdm_stats",
    "transform_betas",
]

log = logging.getLogger("motorloop")


def _design(params):
    from motorloop.dtdm.conditions import condition_design

    return condition_design(params["conditions"], params["block_trials"])


# --------------------------------------------------------------------------- behaviour


def compute_lift_states(inputs, outputs, params):
    """Lift kinematics -> state per trial, and the per-subject counts of excluded trials."""
    from motorloop.dtdm.states import states_and_exclusions
    from motorloop.preprocess.kinematics import LiftCriteria

    lift = read_artifact(inputs[0], dims={"height_mm": ("trial", "sample"),
                                          "roll_deg": ("trial", "sample")})
    filt = params["filter"]
    criteria = LiftCriteria(fs=filt["rate_hz"], cutoff_hz=filt["cutoff_hz"], order=filt["order"],
                            **params["lift"])
    states, counts = states_and_exclusions(lift, criteria, _design(params), params["grasp"],
                                           params["min_trials"]["prepost"],
                                           params["min_trials"]["rot"], source=inputs[0])
    for name in counts["subject"].values:
        c = counts.sel(subject=name)
        log.info("%s: %d trials, %d other grasp, %d without a detectable lift (excluded), "
                 "%d outside the conditions, %d valid (%d errors > %g deg)", name,
                 int(c["n_trials"]), int(c["n_other_grasp"]), int(c["n_no_lift"]),
                 int(c["n_outside_conditions"]), int(c["n_valid"]), int(c["n_errors"]),
                 criteria.error_deg)
        if str(c["excluded_because"].values):
            log.warning("%s excluded from the per-subject analyses: %s", name,
                        c["excluded_because"].values)
    log.info("total: %d trials without a detectable lift, %d subjects excluded",
             int(counts["n_no_lift"].sum()), int((~counts["included"]).sum()))
    attrs = attrs_for("compute_lift_states", params, inputs)
    write_artifact(states, outputs.states, attrs)
    write_table(counts, outputs.csv, outputs.nc, attrs)


def compare_state_distributions(inputs, outputs, params):
    """State histograms per condition and Anderson-Darling tests of pre/post vs rot."""
    from motorloop.dtdm.states import STATE_COMPARISONS, state_distribution_tests

    states = read_artifact(inputs[0], dims={"state_deg": ("trial",)})
    ad = params["anderson_darling"]
    out = state_distribution_tests(states, _design(params), params["histogram_bins"],
                                   ad["n_resamples"], ad["n_repeats"],
                                   functools.partial(seed_for, params["seed"]), source=inputs[0],
                                   n_boot=params["bootstrap"]["n_boot"],
                                   confidence_level=params["bootstrap"]["confidence_level"])
    for name, _, _ in STATE_COMPARISONS:
        t = out.sel(comparison=name)
        log.info("states %s: A2 = %.3f, p = %.4g (n = %d, %d)", name, float(t["ad_statistic"]),
                 float(t["ad_p"]), *(int(n) for n in t["ad_n"].values))
    log.info("states pre/post resampled to n = %d vs rot: median A2 = %.3f, median p = %.4g "
             "(%d repeats)", out.attrs["n_rotation"], float(out["resampled_statistic_median"]),
             float(out["resampled_p_median"]), ad["n_repeats"])
    write_artifact(out, outputs[0], attrs_for("compare_state_distributions", params, inputs))


def fit_error_distributions(inputs, outputs, params):
    """Distance distributions, Weibull fits (pooled and per subject), DTDM/TDM/CVaR errors."""
    from motorloop.dtdm.states import error_distributions

    states = read_artifact(inputs[0], dims={"state_deg": ("trial",)})
    counts = read_artifact(inputs[1], dims={"included": ("subject",)})
    subjects = [str(s) for s in counts["subject"].values[counts["included"].values]]
    skipped = [str(s) for s in counts["subject"].values[~counts["included"].values]]
    if skipped:
        log.warning("subjects left out (see %s): %s", inputs[1], ", ".join(skipped))
    out = error_distributions(
        states, subjects, cvar_alpha=params["cvar_alpha"],
        histogram_bins=params["histogram_bins"],
        n_mc_samples=params["weibull_gof"]["n_mc_samples"],
        n_resamples=params["anderson_darling"]["n_resamples"],
        max_test_samples=params["max_test_samples"],
        seed_of=functools.partial(seed_for, params["seed"]),
        n_boot=params["bootstrap"]["n_boot"],
        confidence_level=params["bootstrap"]["confidence_level"])
    for k in ("ideal", "error"):
        f = out.sel(distribution=k)
        log.info("pooled W_%s: shape %.4f, scale %.4f (%d distances); AD goodness of fit on %d: "
                 "A2 = %.3f, p = %.4g", k[0], float(f["pooled_shape"]), float(f["pooled_scale"]),
                 int(f["pooled_n_distances"]), int(f["gof_n"]), float(f["gof_statistic"]),
                 float(f["gof_p"]))
    log.info("error vs ideal distances: A2 = %.3f, p = %.4g (%d and %d distances)",
             float(out["distance_ad_statistic"]), float(out["distance_ad_p"]),
             int(out["gof_n"].sel(distribution="error")),
             int(out["gof_n"].sel(distribution="ideal")))
    for s in subjects:
        f = out.sel(subject=s)
        log.info("%s: DTDM %.4f, TDM %.4f, CVaR %.4f", s, float(f["dtdm_error"]),
                 float(f["tdm_error"]), float(f["cvar_error"]))
    write_artifact(out, outputs[0], attrs_for("fit_error_distributions", params, inputs))


# --------------------------------------------------------------------------- betas


def synthesize_beta_images(inputs, outputs, params):
    """The built-in beta table written as SPM-style beta images with a label atlas."""
    from pathlib import Path

    import pandas as pd

    from motorloop.synth.betas_nifti import write_beta_images

    frame = pd.read_csv(inputs[0], sep="\t")
    manifest = write_beta_images(frame, Path(outputs.manifest).parent,
                                 seed_for(params["seed"], "beta_images"))
    missing = [p for p in outputs.images if not Path(p).is_file()]
    if missing:  # the table's subjects and runs differ from the config's synth.subjects
        raise InputError(inputs[0], "subject/run", f"no image written for {missing[0]}")
    log.info("wrote %d beta images and %s", len(outputs.images), manifest)


def ingest_beta_images(inputs, outputs, params):
    """Beta images + label atlas -> validated (subject, run, condition, fir_bin, roi) artifact."""
    from motorloop.io.nifti import read_beta_images

    manifest, atlas, labels = inputs[:3]  # then the built-in images, if any
    betas = read_beta_images(manifest, atlas, labels)
    write_artifact(betas.to_dataset(), outputs[0],
                   attrs_for("ingest_beta_images", params, inputs[:3]))
    log.info("betas from images: %s", dict(betas.sizes))


def transform_betas(inputs, outputs, params):
    """Betas -> treelet features (global and sensorimotor ROI sets) and PCA variance curves."""
    from motorloop.dtdm.betas import BETA_DIMS, beta_features

    b = params["betas"]
    betas = read_artifact(inputs[0], dims={"beta": BETA_DIMS})["beta"]
    out, missing = beta_features(betas, _design(params), n_fir_bins=b["n_fir_bins"],
                                 structures=b["sensorimotor_structures"],
                                 n_features=b["n_features"], pca_fraction=b["pca_fraction"],
                                 source=inputs[0])
    if missing:
        log.warning("sensorimotor structures without an ROI in %s: %s", inputs[0],
                    "; ".join(missing))
    log.info("ROI sets: global %d ROIs, sensorimotor %d ROIs",
             int(out["n_rois"].sel(roi_set="global")),
             int(out["n_rois"].sel(roi_set="sensorimotor")))
    log.info("PCs for %.0f%% of the global variance per FIR bin: %s", 100 * b["pca_fraction"],
             " ".join(map(str, out["n_pcs_for_fraction"].values)))
    write_artifact(out, outputs[0], attrs_for("transform_betas", params, inputs))


def compare_beta_distributions(inputs, outputs, params):
    """Beta distances per FIR bin -> Weibulls, lift bins, t-tests, mean beta deviation."""
    from motorloop.dtdm.betas import beta_distance_comparison, lift_bin_selection

    b = params["betas"]
    features = read_artifact(inputs[0], dims={
        "features": ("roi_set", "subject", "run", "condition", "fir_bin", "feature")})
    bins = lift_bin_selection(features.sizes["fir_bin"], b["fir_bin_s"],
                              b["pre_lift_onset_bin"], b["lift_onset_bin"], b["hrf"],
                              b["hrf_microtime"], b["lift_threshold"], b["pre_lift_bins"])
    log.info("P(lift | bin): %s", " ".join(f"{v:.3f}" for v in bins["p_lift"].values))
    log.info("lift bins (P > %g): %s; pre-lift bins: %s", b["lift_threshold"],
             bins["fir_bin"].values[bins["is_lift_bin"].values].tolist(),
             list(b["pre_lift_bins"]))
    out = beta_distance_comparison(features, _design(params), bins)
    for name in out["bin_set"].values:
        t = out.sel(bin_set=name)
        log.info("W_i^b vs W_e^b, %s bins %s: t(%d) = %.3f, p = %.4g", name,
                 str(t["t_bins"].values), int(t["t_df"]), float(t["t_statistic"]),
                 float(t["t_p"]))
    deviation = out["mean_beta_deviation"]
    for s in deviation["subject"].values:
        log.info("%s: mean beta deviation %.4f (global), %.4f (sensorimotor)", s,
                 float(deviation.sel(roi_set="global", subject=s)),
                 float(deviation.sel(roi_set="sensorimotor", subject=s)))
    write_artifact(out, outputs[0], attrs_for("compare_beta_distributions", params, inputs))


# --------------------------------------------------------------------------- relations, table


def relate_errors_to_betas(inputs, outputs, params):
    """TDM, CVaR and DTDM errors against the mean beta deviation (RANSAC lines and R²)."""
    from motorloop.dtdm.relations import beta_relations

    errors = read_artifact(inputs[0], dims={"dtdm_error": ("subject",)})
    betas = read_artifact(inputs[1], dims={"mean_beta_deviation": ("roi_set", "subject")})
    behaviour, neural = set(errors["subject"].values), set(betas["subject"].values)
    for s in sorted(neural - behaviour):
        log.warning("%s has betas but no behavioural errors (excluded from the relations)", s)
    for s in sorted(behaviour - neural):
        log.warning("%s has behavioural errors but no betas (excluded from the relations)", s)
    r = params["relations"]
    out = beta_relations(errors, betas, seed=r["ransac_seed"], max_trials=r["max_trials"],
                         residual_threshold=r["residual_threshold"])
    for name in out["relation"].values:
        x = out.sel(relation=name)
        log.info("%s error vs mean beta deviation: RANSAC slope %.4f, R2 %.3f (all %d), %.3f "
                 "(%d inliers); least squares slope %.4f, R2 %.3f", name, float(x["slope"]),
                 float(x["r2_all"]), int(out["n_subjects"]), float(x["r2_inliers"]),
                 int(x["n_inliers"]), float(x["slope_ols"]), float(x["r2_ols"]))
    log.info("sensorimotor vs global deviation: slope %.4f, R2 %.3f",
             float(out["roi_set_slope"]), float(out["roi_set_r2_all"]))
    write_artifact(out, outputs[0], attrs_for("relate_errors_to_betas", params, inputs))


def tabulate_dtdm_stats(inputs, outputs, params):
    """The statistics table (A², p, Weibull shape/scale, t, R²) and the per-subject table."""
    from motorloop.dtdm.summary import read_paper_values, stats_table, subjects_table

    artifacts = {name: read_artifact(getattr(inputs, name)) for name in (
        "state_tests", "error_weibulls", "beta_weibulls", "relations", "features")}
    attrs = attrs_for("tabulate_dtdm_stats", params, inputs)
    table = stats_table(**artifacts, paper_values=read_paper_values(inputs.paper_values),
                        n_boot=params["bootstrap"]["n_boot"],
                        confidence_level=params["bootstrap"]["confidence_level"],
                        seed=seed_for(params["seed"], "ttest_interval"))
    known = np.isfinite(table["within_ci"].values)
    log.info("paper values within the run's %.0f %% intervals: %d of %d with an interval",
             100 * params["bootstrap"]["confidence_level"],
             int(table["within_ci"].values[known].sum()), int(known.sum()))
    write_table(table, outputs.csv, outputs.nc, attrs)
    log.info("statistics table: %d rows (%d with the paper's value) -> %s", table.sizes["row"],
             int(np.isfinite(table["paper_value"].values).sum()), outputs.csv)
    subjects = subjects_table(artifacts["error_weibulls"], artifacts["beta_weibulls"])
    write_table(subjects, outputs.subjects_csv, outputs.subjects_nc, attrs)
    log.info("subjects table: %d subjects -> %s", subjects.sizes["subject"], outputs.subjects_csv)


# --------------------------------------------------------------------------- figures


def plot_dtdm_figure(inputs, outputs, params):
    """One P3 figure: its plot data (NetCDF) and PNG (motorloop.dtdm.figures)."""
    from motorloop.dtdm.figures import FIGURES
    from motorloop.figures.style import save_figure

    make_data, draw = FIGURES[params["figure"]]
    artifacts = [read_artifact(p) for p in inputs]
    try:
        data = make_data(*artifacts, **params["options"])
    except ValueError as exc:
        raise InputError("config", f"dtdm.figures.{params['figure']}", str(exc)) from exc
    write_artifact(data, outputs.data, attrs_for("plot_dtdm_figure", params, inputs))
    save_figure(draw(data), outputs.png)
