"""Steps of the P3 stage (Mitchell et al. 2021): lift states, DTDM errors, beta deviations, figures.

The science lives in :mod:`motorloop.dtdm.pipeline` and :mod:`motorloop.dtdm.figures`; each step
reads its artifacts, calls them, logs what was excluded and why, and writes its outputs.
"""

from __future__ import annotations

import logging

import numpy as np
import xarray as xr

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
    from motorloop.dtdm.pipeline import ConditionDesign

    try:
        return ConditionDesign.from_config(params["conditions"], params["block_trials"])
    except ValueError as exc:
        raise InputError("config", "dtdm.conditions", str(exc)) from exc


def _checked(source, call, *args, **kwargs):
    """Run a statistics call whose ValueError means the data cannot support it."""
    try:
        return call(*args, **kwargs)
    except InputError:
        raise
    except ValueError as exc:
        raise InputError(source, call.__name__, str(exc)) from exc


# --------------------------------------------------------------------------- behaviour


def compute_lift_states(inputs, outputs, params):
    """Lift kinematics -> state per trial, and the per-subject counts of excluded trials."""
    from motorloop.dtdm.pipeline import included_subjects, trial_states
    from motorloop.preprocess.kinematics import LiftCriteria

    lift = read_artifact(inputs[0], dims={"height_mm": ("trial", "sample"),
                                          "roll_deg": ("trial", "sample")})
    filt = params["filter"]
    criteria = LiftCriteria(fs=filt["rate_hz"], cutoff_hz=filt["cutoff_hz"], order=filt["order"],
                            **params["lift"])
    states, counts = trial_states(lift, criteria, _design(params), params["grasp"],
                                  source=inputs[0])
    reasons = included_subjects(counts, params["min_trials"]["prepost"],
                                params["min_trials"]["rot"])
    counts["excluded_because"] = reasons
    counts["included"] = reasons == ""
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
    from motorloop.dtdm.pipeline import state_histograms, state_samples
    from motorloop.stats.rank_tests import anderson_darling, anderson_darling_resampled

    states = read_artifact(inputs[0], dims={"state_deg": ("trial",)})
    design = _design(params)
    seed, ad = params["seed"], params["anderson_darling"]
    hist = state_histograms(states, design, params["histogram_bins"],
                            seed_for(seed, "resampled_histograms"))
    samples = state_samples(states)
    tests = {}
    for name, a, b in (("prepost_vs_rot", "prepost", "rot"), ("pre_vs_post", "pre", "post")):
        tests[name] = _checked(inputs[0], anderson_darling, {a: samples[a], b: samples[b]},
                               n_resamples=ad["n_resamples"], seed=seed_for(seed, name))
        log.info("states %s: A2 = %.3f, p = %.4g (n = %d, %d)", name,
                 float(tests[name]["statistic"]), float(tests[name]["p"]),
                 samples[a].size, samples[b].size)
    resampled = _checked(inputs[0], anderson_darling_resampled, samples["prepost"],
                         samples["rot"], n_repeats=ad["n_repeats"],
                         seed=seed_for(seed, "resampled_ad"))
    log.info("states pre/post resampled to n = %d vs rot: median A2 = %.3f, median p = %.4g "
             "(%d repeats)", samples["rot"].size, float(resampled["statistic_median"]),
             float(resampled["p_tabulated_median"]), ad["n_repeats"])
    out = hist.assign(
        ad_statistic=("comparison", [float(t["statistic"]) for t in tests.values()]),
        ad_p=("comparison", [float(t["p"]) for t in tests.values()]),
        ad_n=(("comparison", "sample"), [t["n"].values for t in tests.values()]),
        resampled_statistic=("repeat", resampled["statistic"].values),
        resampled_statistic_median=resampled["statistic_median"],
        resampled_p_median=resampled["p_tabulated_median"],
    ).assign_coords(comparison=list(tests), sample=["first", "second"])
    out.attrs.update(ad_method="k-sample Anderson-Darling (midrank), permutation p",
                     resampled_method=resampled.attrs["method"])
    write_artifact(out, outputs[0], attrs_for("compare_state_distributions", params, inputs))


def fit_error_distributions(inputs, outputs, params):
    """Distance distributions, Weibull fits (pooled and per subject), DTDM/TDM/CVaR errors."""
    from motorloop.dtdm.pipeline import (
        distance_histograms,
        subject_error_distributions,
        subsample,
    )
    from motorloop.stats.rank_tests import anderson_darling, weibull_goodness_of_fit

    states = read_artifact(inputs[0], dims={"state_deg": ("trial",)})
    counts = read_artifact(inputs[1], dims={"included": ("subject",)})
    subjects = [str(s) for s in counts["subject"].values[counts["included"].values]]
    skipped = [str(s) for s in counts["subject"].values[~counts["included"].values]]
    if skipped:
        log.warning("subjects left out (see %s): %s", inputs[1], ", ".join(skipped))
    fits, distances = subject_error_distributions(states, subjects, params["cvar_alpha"])
    hist = distance_histograms(distances, params["histogram_bins"])
    rng = np.random.default_rng(seed_for(params["seed"], "distance_subsample"))
    gof, most = params["weibull_gof"], params["max_test_samples"]
    ideal, error = (subsample(d, most, rng) for d in distances["pooled"])
    tests = [_checked("distances", weibull_goodness_of_fit, d, n_mc_samples=gof["n_mc_samples"],
                      seed=seed_for(params["seed"], f"gof_{k}"))
             for k, d in (("ideal", ideal), ("error", error))]
    ad = _checked("distances", anderson_darling, {"error": error, "ideal": ideal},
                  n_resamples=params["anderson_darling"]["n_resamples"],
                  seed=seed_for(params["seed"], "distance_ad"))
    for k, t in zip(("ideal", "error"), tests):
        log.info("pooled W_%s: shape %.4f, scale %.4f (%d distances); AD goodness of fit on %d: "
                 "A2 = %.3f, p = %.4g", k[0], float(fits["pooled_shape"].sel(distribution=k)),
                 float(fits["pooled_scale"].sel(distribution=k)),
                 int(fits["pooled_n_distances"].sel(distribution=k)), int(t["n"]),
                 float(t["statistic"]), float(t["p"]))
    log.info("error vs ideal distances: A2 = %.3f, p = %.4g (%d and %d distances)",
             float(ad["statistic"]), float(ad["p"]), error.size, ideal.size)
    for s in subjects:
        f = fits.sel(subject=s)
        log.info("%s: DTDM %.4f, TDM %.4f, CVaR %.4f", s, float(f["dtdm_error"]),
                 float(f["tdm_error"]), float(f["cvar_error"]))
    out = xr.merge([fits, hist], combine_attrs="override").assign(
        gof_statistic=("distribution", [float(t["statistic"]) for t in tests]),
        gof_p=("distribution", [float(t["p"]) for t in tests]),
        gof_n=("distribution", [int(t["n"]) for t in tests]),
        gof_shape=("distribution", [float(t["shape"]) for t in tests]),
        distance_ad_statistic=float(ad["statistic"]), distance_ad_p=float(ad["p"]),
    )
    out.attrs.update(fits.attrs, test_samples=f"at most {most} distances per set, drawn "
                     "without replacement (seeded)")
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
    from motorloop.dtdm.pipeline import (
        BETA_DIMS,
        check_betas,
        pca_variance_curves,
        roi_sets,
        treelet_features,
    )

    b = params["betas"]
    betas = read_artifact(inputs[0], dims={"beta": BETA_DIMS})["beta"]
    betas = check_betas(betas, _design(params), b["n_fir_bins"], source=inputs[0])
    sets, missing = roi_sets(betas["roi"].values, b["sensorimotor_structures"], source=inputs[0])
    if missing:
        log.warning("sensorimotor structures without an ROI in %s: %s", inputs[0],
                    "; ".join(missing))
    log.info("ROI sets: global %d ROIs, sensorimotor %d ROIs", len(sets["global"]),
             len(sets["sensorimotor"]))
    features = treelet_features(betas, sets, b["n_features"])
    pca = pca_variance_curves(betas.sel(roi=sets["global"]), b["pca_fraction"])
    needed = pca["n_pcs_for_fraction"].values
    log.info("PCs for %.0f%% of the global variance per FIR bin: %s", 100 * b["pca_fraction"],
             " ".join(map(str, needed)))
    out = xr.merge([features, pca], combine_attrs="drop")
    out.attrs.update(fraction=float(b["pca_fraction"]), basis=features.attrs["basis"],
                     sensorimotor_rois="; ".join(sets["sensorimotor"]))
    write_artifact(out, outputs[0], attrs_for("transform_betas", params, inputs))


def compare_beta_distributions(inputs, outputs, params):
    """Beta distances per FIR bin -> Weibulls, lift bins, t-tests, mean beta deviation."""
    from motorloop.dtdm.pipeline import beta_distance_weibulls, beta_ttests, lift_bin_selection

    b = params["betas"]
    features = read_artifact(inputs[0], dims={
        "features": ("roi_set", "subject", "run", "condition", "fir_bin", "feature")})
    n_bins = features.sizes["fir_bin"]
    bins = lift_bin_selection(n_bins, b["fir_bin_s"], b["pre_lift_onset_bin"],
                              b["lift_onset_bin"], b["hrf"], b["hrf_microtime"],
                              b["lift_threshold"], b["pre_lift_bins"])
    lift = bins["fir_bin"].values[bins["is_lift_bin"].values]
    log.info("P(lift | bin): %s", " ".join(f"{v:.3f}" for v in bins["p_lift"].values))
    log.info("lift bins (P > %g): %s; pre-lift bins: %s", b["lift_threshold"],
             lift.tolist(), list(b["pre_lift_bins"]))
    weibulls = beta_distance_weibulls(features, _design(params))
    tests = beta_ttests(weibulls["subject_mean"].sel(roi_set="global"), bins)
    for name in tests["bin_set"].values:
        t = tests.sel(bin_set=name)
        log.info("W_i^b vs W_e^b, %s bins %s: t(%d) = %.3f, p = %.4g", name, str(t["bins"].values),
                 int(t["df"]), float(t["t"]), float(t["p"]))
    deviation = weibulls["deviation"].sel(fir_bin=lift).mean("fir_bin")
    for s in deviation["subject"].values:
        log.info("%s: mean beta deviation %.4f (global), %.4f (sensorimotor)", s,
                 float(deviation.sel(roi_set="global", subject=s)),
                 float(deviation.sel(roi_set="sensorimotor", subject=s)))
    out = xr.merge([weibulls, bins.drop_vars("time"),
                    tests.rename({"t": "t_statistic", "p": "t_p", "df": "t_df", "bins": "t_bins"})],
                   combine_attrs="drop")
    out["mean_beta_deviation"] = deviation
    out.attrs.update(weibulls.attrs, lift_bins=" ".join(map(str, lift)),
                     t_test=tests.attrs["test"])
    write_artifact(out, outputs[0], attrs_for("compare_beta_distributions", params, inputs))


# --------------------------------------------------------------------------- relations, table


def relate_errors_to_betas(inputs, outputs, params):
    """TDM, CVaR and DTDM errors against the mean beta deviation (RANSAC lines and R²)."""
    from motorloop.dtdm.pipeline import error_relations, roi_set_relation

    errors = read_artifact(inputs[0], dims={"dtdm_error": ("subject",)})
    betas = read_artifact(inputs[1], dims={"mean_beta_deviation": ("roi_set", "subject")})
    behaviour, neural = set(errors["subject"].values), set(betas["subject"].values)
    for s in sorted(neural - behaviour):
        log.warning("%s has betas but no behavioural errors (excluded from the relations)", s)
    for s in sorted(behaviour - neural):
        log.warning("%s has behavioural errors but no betas (excluded from the relations)", s)
    r = params["relations"]
    rel = error_relations(errors, betas["mean_beta_deviation"].sel(roi_set="global", drop=True),
                          seed=r["ransac_seed"], max_trials=r["max_trials"],
                          residual_threshold=r["residual_threshold"])
    for name in rel["relation"].values:
        x = rel.sel(relation=name)
        log.info("%s error vs mean beta deviation: RANSAC slope %.4f, R2 %.3f (all %d), %.3f "
                 "(%d inliers); least squares slope %.4f, R2 %.3f", name, float(x["slope"]),
                 float(x["r2_all"]), int(rel["n_subjects"]), float(x["r2_inliers"]),
                 int(x["n_inliers"]), float(x["slope_ols"]), float(x["r2_ols"]))
    sets = roi_set_relation(betas["condition_deviation"], seed=r["ransac_seed"],
                            max_trials=r["max_trials"])
    log.info("sensorimotor vs global deviation: slope %.4f, R2 %.3f", float(sets["slope"]),
             float(sets["r2_all"]))
    out = rel.assign({f"roi_set_{k}": v for k, v in sets.data_vars.items()})
    write_artifact(out, outputs[0], attrs_for("relate_errors_to_betas", params, inputs))


def tabulate_dtdm_stats(inputs, outputs, params):
    """The statistics table (A², p, Weibull shape/scale, t, R²) and the per-subject table."""
    from motorloop.dtdm.pipeline import summary_table

    states, errors, betas, relations, features = (read_artifact(p) for p in inputs)
    rows = []
    for comparison in states["comparison"].values:
        s = states.sel(comparison=comparison)
        rows += [(f"states_{comparison}", "A2", s["ad_statistic"]), (f"states_{comparison}",
                 "p", s["ad_p"])]
    rows += [("states_prepost_vs_rot_resampled", "A2_median",
              states["resampled_statistic_median"]),
             ("states_prepost_vs_rot_resampled", "p_median", states["resampled_p_median"]),
             ("distances_error_vs_ideal", "A2", errors["distance_ad_statistic"]),
             ("distances_error_vs_ideal", "p", errors["distance_ad_p"])]
    for dist in ("ideal", "error"):
        e = errors.sel(distribution=dist)
        rows += [(f"weibull_{dist}", "shape", e["pooled_shape"]),
                 (f"weibull_{dist}", "scale", e["pooled_scale"]),
                 (f"weibull_{dist}", "gof_A2", e["gof_statistic"]),
                 (f"weibull_{dist}", "gof_p", e["gof_p"])]
    rows += [(f"pooled_{k}", "value", errors[f"pooled_{k}"])
             for k in ("dtdm_error", "tdm_error", "cvar_error")]
    lift = betas["is_lift_bin"].values
    for dist in ("ideal", "error"):
        w = betas.sel(distribution=dist)
        rows += [(f"beta_weibull_{dist}_lift_bins", "shape", w["pooled_shape"][lift].mean()),
                 (f"beta_weibull_{dist}_lift_bins", "scale", w["pooled_scale"][lift].mean())]
    for name in betas["bin_set"].values:
        t = betas.sel(bin_set=name)
        rows += [(f"beta_ttest_{name}", "t", t["t_statistic"]), (f"beta_ttest_{name}", "df",
                 t["t_df"]), (f"beta_ttest_{name}", "p", t["t_p"])]
    for name in relations["relation"].values:
        r = relations.sel(relation=name)
        rows += [(f"{name}_vs_beta_deviation", k, r[k])
                 for k in ("slope", "intercept", "r2_all", "r2_inliers", "n_inliers", "slope_ols",
                           "r2_ols")]
    rows += [("sensorimotor_vs_global", k, relations[f"roi_set_{k}"])
             for k in ("slope", "intercept", "r2_all")]
    needed = features["n_pcs_for_fraction"].values
    rows += [("pca_global", "n_pcs_min", needed.min()), ("pca_global", "n_pcs_max", needed.max())]
    attrs = attrs_for("tabulate_dtdm_stats", params, inputs)
    table = summary_table([(a, b, float(c)) for a, b, c in rows])
    table.attrs.update(lift_bins=betas.attrs["lift_bins"], alpha=errors.attrs["alpha"],
                       kl_direction=errors.attrs["kl_direction"],
                       r2_all="R² of the RANSAC line on all subjects",
                       r2_inliers="R² of the RANSAC line on its inliers")
    write_table(table, outputs.csv, outputs.nc, attrs)
    log.info("statistics table: %d rows (%d with the paper's value) -> %s", table.sizes["row"],
             int(np.isfinite(table["paper_value"].values).sum()), outputs.csv)
    subjects = xr.Dataset({
        "wi_shape": errors["shape"].sel(distribution="ideal", drop=True),
        "wi_scale": errors["scale"].sel(distribution="ideal", drop=True),
        "we_shape": errors["shape"].sel(distribution="error", drop=True),
        "we_scale": errors["scale"].sel(distribution="error", drop=True),
        "dtdm_error": errors["dtdm_error"], "tdm_error": errors["tdm_error"],
        "cvar_error": errors["cvar_error"],
    })
    deviation = betas["mean_beta_deviation"]
    subjects = xr.merge([subjects,
                         deviation.sel(roi_set="global", drop=True).rename("beta_deviation_global"),
                         deviation.sel(roi_set="sensorimotor", drop=True).rename(
                             "beta_deviation_sensorimotor")], join="outer")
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
