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


def summary_table(rows: Sequence[tuple[str, str, float]],
                  paper_values: Mapping[tuple[str, str], float]) -> xr.Dataset:
    """Tidy statistics table: one row per (result, quantity), with the paper's value beside
    (NaN where the paper reports none)."""
    return xr.Dataset(
        {
            "result": ("row", [r[0] for r in rows]),
            "quantity": ("row", [r[1] for r in rows]),
            "value": ("row", np.array([float(r[2]) for r in rows])),
            "paper_value": ("row", np.array([paper_values.get((r[0], r[1]), np.nan)
                                             for r in rows])),
        },
        coords={"row": np.arange(len(rows))},
    )


def _stats_rows(states: xr.Dataset, errors: xr.Dataset, betas: xr.Dataset, relations: xr.Dataset,
                features: xr.Dataset) -> list[tuple[str, str, float]]:
    """The (result, quantity, value) rows of the statistics table, in the table's order."""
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
    return [(a, b, float(c)) for a, b, c in rows]


def stats_table(state_tests: xr.Dataset, error_weibulls: xr.Dataset, beta_weibulls: xr.Dataset,
                relations: xr.Dataset, features: xr.Dataset,
                paper_values: Mapping[tuple[str, str], float]) -> xr.Dataset:
    """The statistics table: A², p, Weibull shape and scale, t, R², beside the paper's values.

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

    Returns
    -------
    xarray.Dataset
        :func:`summary_table` of the rows, with what they mean in its attrs.
    """
    table = summary_table(_stats_rows(state_tests, error_weibulls, beta_weibulls, relations,
                                      features), paper_values)
    table.attrs.update(lift_bins=beta_weibulls.attrs["lift_bins"],
                       alpha=error_weibulls.attrs["alpha"],
                       kl_direction=error_weibulls.attrs["kl_direction"],
                       r2_all="R² of the RANSAC line on all subjects",
                       r2_inliers="R² of the RANSAC line on its inliers")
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
