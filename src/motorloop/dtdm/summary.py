"""P3 tables: the statistics table with the paper's values beside ours, and the subjects table.

The paper's values are data (:data:`PAPER_VALUES_FILE`, ``result: {quantity: value}``), read by
:func:`read_paper_values`; the rule that writes the table lists the file as an input, so an edit
of a paper value rewrites the table.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import xarray as xr
import yaml

from motorloop.dtdm.intervals import r2_interval, ttest_intervals
from motorloop.errors import InputError

__all__ = ["PAPER_VALUES_FILE", "read_paper_values", "stats_table", "subjects_table",
           "summary_table"]

#: The paper's reported values (P3 §3.1, §3.3, Fig 2 and 7), in the package
PAPER_VALUES_FILE = Path(__file__).with_name("paper_values.yaml")


def read_paper_values(path: str | os.PathLike = PAPER_VALUES_FILE
                      ) -> dict[tuple[str, str], float]:
    """The paper's values as ``{(result, quantity): value}``.

    Parameters
    ----------
    path : path-like
        A YAML file mapping each result to ``{quantity: value}``.

    Raises
    ------
    InputError
        Naming the file and the entry that is not a number (or not a mapping).
    """
    try:
        raw = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise InputError(path, "file", f"not a readable YAML file ({exc})") from exc
    if not isinstance(raw, dict):
        raise InputError(path, "top level", "must map each result to {quantity: value}")
    values = {}
    for result, quantities in raw.items():
        if not isinstance(quantities, dict):
            raise InputError(path, str(result), "must map each quantity to the paper's value")
        for quantity, value in quantities.items():
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise InputError(path, f"{result}.{quantity}", f"{value!r} is not a number")
            values[(str(result), str(quantity))] = float(value)
    return values


def summary_table(rows: Sequence[tuple], paper_values: Mapping[tuple[str, str], float]
                  ) -> xr.Dataset:
    """Tidy statistics table: one row per (result, quantity), with the paper's value beside
    (NaN where the paper reports none), the row's confidence interval where it has one, and
    ``within_ci``: 1 where the paper's value lies in that interval, 0 where not, NaN where
    either is missing.

    Parameters
    ----------
    rows : sequence of (result, quantity, value) or (result, quantity, value, low, high)
    paper_values : mapping
        From :func:`read_paper_values`.
    """
    full = [tuple(r) + (np.nan, np.nan) if len(r) == 3 else tuple(r) for r in rows]
    paper = np.array([paper_values.get((r[0], r[1]), np.nan) for r in full])
    low = np.array([float(r[3]) for r in full])
    high = np.array([float(r[4]) for r in full])
    known = np.isfinite(paper) & np.isfinite(low) & np.isfinite(high)
    within = np.where(known, ((paper >= low) & (paper <= high)).astype(float), np.nan)
    return xr.Dataset(
        {
            "result": ("row", [r[0] for r in full]),
            "quantity": ("row", [r[1] for r in full]),
            "value": ("row", np.array([float(r[2]) for r in full])),
            "paper_value": ("row", paper),
            "ci_low": ("row", low),
            "ci_high": ("row", high),
            "within_ci": ("row", within),
        },
        coords={"row": np.arange(len(full))},
    )


def _ci(ds: xr.Dataset, name: str, **where) -> tuple[float, float]:
    """(low, high) of the interval variable ``name`` at ``where``; NaN when it is absent."""
    if name not in ds:
        return float("nan"), float("nan")
    ci = ds[name].sel(**where)
    return float(ci.sel(bound="low")), float(ci.sel(bound="high"))


def _stats_rows(states: xr.Dataset, errors: xr.Dataset, betas: xr.Dataset, relations: xr.Dataset,
                features: xr.Dataset, n_boot: int, confidence_level: float, seed: int
                ) -> list[tuple]:
    """The (result, quantity, value[, low, high]) rows of the statistics table, in order."""
    rows = []
    for comparison in states["comparison"].values:
        s = states.sel(comparison=comparison)
        rows += [(f"states_{comparison}", "A2", s["ad_statistic"],
                  *_ci(states, "ad_ci", comparison=comparison)),
                 (f"states_{comparison}", "p", s["ad_p"])]
    rows += [("states_prepost_vs_rot_resampled", "A2_median",
              states["resampled_statistic_median"]),
             ("states_prepost_vs_rot_resampled", "p_median", states["resampled_p_median"]),
             ("distances_error_vs_ideal", "A2", errors["distance_ad_statistic"]),
             ("distances_error_vs_ideal", "p", errors["distance_ad_p"])]
    for dist in ("ideal", "error"):
        e = errors.sel(distribution=dist)
        rows += [(f"weibull_{dist}", "shape", e["pooled_shape"],
                  *_ci(errors, "pooled_weibull_ci", distribution=dist, parameter="shape")),
                 (f"weibull_{dist}", "scale", e["pooled_scale"],
                  *_ci(errors, "pooled_weibull_ci", distribution=dist, parameter="scale")),
                 (f"weibull_{dist}", "gof_A2", e["gof_statistic"]),
                 (f"weibull_{dist}", "gof_p", e["gof_p"])]
    rows += [(f"pooled_{k}", "value", errors[f"pooled_{k}"])
             for k in ("dtdm_error", "tdm_error", "cvar_error")]
    lift = betas["is_lift_bin"].values
    for k in betas["fir_bin"].values:  # how far each bin's posterior is from the lift threshold
        b = betas.sel(fir_bin=k)
        rows += [(f"fir_bin_{int(k)}", "p_lift", b["p_lift"]),
                 (f"fir_bin_{int(k)}", "lift_margin", b["lift_margin"]),
                 (f"fir_bin_{int(k)}", "is_lift_bin", b["is_lift_bin"])]
    for dist in ("ideal", "error"):
        w = betas.sel(distribution=dist)
        rows += [(f"beta_weibull_{dist}_lift_bins", "shape", w["pooled_shape"][lift].mean()),
                 (f"beta_weibull_{dist}_lift_bins", "scale", w["pooled_scale"][lift].mean())]
    t_ci = (ttest_intervals(betas["subject_mean"].sel(roi_set="global"), betas,
                            n_boot=n_boot, confidence_level=confidence_level, seed=seed)
            if "subject_mean" in betas and betas.sizes["subject"] >= 2 else None)
    for name in betas["bin_set"].values:
        t = betas.sel(bin_set=name)
        low_high = ((float(t_ci.sel(bin_set=name, bound="low")),
                     float(t_ci.sel(bin_set=name, bound="high"))) if t_ci is not None else ())
        rows += [(f"beta_ttest_{name}", "t", t["t_statistic"], *low_high),
                 (f"beta_ttest_{name}", "df", t["t_df"]), (f"beta_ttest_{name}", "p", t["t_p"])]
    n = int(relations["n_subjects"]) if "n_subjects" in relations else 0
    for name in relations["relation"].values:
        r = relations.sel(relation=name)
        rows += [(f"{name}_vs_beta_deviation", k, r[k],
                  *(r2_interval(float(r[k]), n, confidence_level) if k == "r2_all" else ()))
                 for k in ("slope", "intercept", "r2_all", "r2_inliers", "n_inliers", "slope_ols",
                           "r2_ols")]
    rows += [("sensorimotor_vs_global", k, relations[f"roi_set_{k}"])
             for k in ("slope", "intercept", "r2_all")]
    needed = features["n_pcs_for_fraction"].values
    rows += [("pca_global", "n_pcs_min", needed.min()), ("pca_global", "n_pcs_max", needed.max())]
    return [(r[0], r[1], *map(float, r[2:])) for r in rows]


def stats_table(state_tests: xr.Dataset, error_weibulls: xr.Dataset, beta_weibulls: xr.Dataset,
                relations: xr.Dataset, features: xr.Dataset,
                paper_values: Mapping[tuple[str, str], float], *, n_boot: int = 200,
                confidence_level: float = 0.95, seed: int = 0) -> xr.Dataset:
    """The statistics table: A², p, Weibull shape and scale, t, R², beside the paper's values,
    with confidence intervals (:mod:`motorloop.dtdm.intervals`) and whether each holds the
    paper's value.

    Parameters
    ----------
    state_tests, error_weibulls, beta_weibulls, relations, features : xarray.Dataset
        The P3 artifacts of :func:`~motorloop.dtdm.states.state_distribution_tests`,
        :func:`~motorloop.dtdm.states.error_distributions`,
        :func:`~motorloop.dtdm.betas.beta_distance_comparison`,
        :func:`~motorloop.dtdm.relations.beta_relations` and
        :func:`~motorloop.dtdm.betas.beta_features`.
    paper_values : mapping
        From :func:`read_paper_values`.
    n_boot, confidence_level, seed : int, float, int
        Subject resamples, level and seed of the t intervals; the level of the R² intervals.

    Returns
    -------
    xarray.Dataset
        :func:`summary_table` of the rows, with what they mean in its attrs.
    """
    table = summary_table(_stats_rows(state_tests, error_weibulls, beta_weibulls, relations,
                                      features, n_boot, confidence_level, seed), paper_values)
    table.attrs.update(lift_bins=beta_weibulls.attrs["lift_bins"],
                       lift_threshold=beta_weibulls.attrs["lift_threshold"],
                       alpha=error_weibulls.attrs["alpha"],
                       kl_direction=error_weibulls.attrs["kl_direction"],
                       r2_all="R² of the RANSAC line on all subjects",
                       r2_inliers="R² of the RANSAC line on its inliers",
                       confidence_level=confidence_level,
                       intervals="subject bootstrap (percentile) of A², Weibull shape and scale "
                                 "and t; Fisher-z interval of the correlation for R²",
                       within_ci="1 where the paper's value lies in the row's interval")
    return table


def subjects_table(error_weibulls: xr.Dataset, beta_weibulls: xr.Dataset) -> xr.Dataset:
    """Per subject: W_i and W_e shape and scale, the three errors and the mean beta deviations.

    A subject with errors but no betas (or betas but no errors) has NaN where it lacks them.
    """
    errors = error_weibulls
    subjects = xr.Dataset({
        "wi_shape": errors["shape"].sel(distribution="ideal", drop=True),
        "wi_scale": errors["scale"].sel(distribution="ideal", drop=True),
        "we_shape": errors["shape"].sel(distribution="error", drop=True),
        "we_scale": errors["scale"].sel(distribution="error", drop=True),
        "dtdm_error": errors["dtdm_error"], "tdm_error": errors["tdm_error"],
        "cvar_error": errors["cvar_error"],
    })
    deviation = beta_weibulls["mean_beta_deviation"]
    return xr.merge([subjects,
                     deviation.sel(roi_set="global", drop=True).rename("beta_deviation_global"),
                     deviation.sel(roi_set="sensorimotor", drop=True).rename(
                         "beta_deviation_sensorimotor")], join="outer")
