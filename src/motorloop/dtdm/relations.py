"""P3 relations: the behavioural errors against the mean beta deviation, and the two ROI sets.

Each line is a RANSAC fit (``RANSACRegressor(LinearRegression())``, seeded), with the
least-squares line on every subject beside it.
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from scipy import stats as sps

from motorloop.errors import InputError
from motorloop.stats.regression import ransac_line

__all__ = ["beta_relations", "error_relations", "roi_set_relation"]


def error_relations(errors: xr.Dataset, deviation: xr.DataArray, *, seed: int,
                    max_trials: int = 1000, residual_threshold: float | None = None
                    ) -> xr.Dataset:
    """RANSAC lines of the TDM, CVaR and DTDM errors (y) against the mean beta deviation (x).

    Parameters
    ----------
    errors : xarray.Dataset
        ``tdm_error``, ``cvar_error``, ``dtdm_error`` over ``subject``.
    deviation : xarray.DataArray
        Mean beta deviation over ``subject``. Only subjects present in both enter.

    Returns
    -------
    xarray.Dataset
        Over ``relation`` (tdm, cvar, dtdm): the RANSAC line's ``slope``, ``intercept``,
        ``r2_inliers``, ``r2_all`` and ``n_inliers``; the least-squares ``slope_ols`` and
        ``r2_ols`` (squared Pearson r) on all subjects; ``n_subjects``; ``x`` (subject), ``y``
        and ``inlier`` (relation, subject).
    """
    subjects = [s for s in errors["subject"].values if s in set(deviation["subject"].values)]
    if len(subjects) < 3:
        raise InputError("relations", "subject", f"{len(subjects)} subjects have both "
                         "behavioural errors and betas; a line needs at least 3")
    x = deviation.sel(subject=subjects).values
    fits, ys = [], []
    for kind in ("tdm", "cvar", "dtdm"):
        y = errors[f"{kind}_error"].sel(subject=subjects).values
        fits.append(ransac_line(x, y, seed=int(seed), max_trials=max_trials,
                                residual_threshold=residual_threshold))
        ys.append(y)
    out = xr.Dataset(
        {key: ("relation", [float(f[key]) for f in fits])
         for key in ("slope", "intercept", "r2_inliers", "r2_all")},
        coords={"relation": ["tdm", "cvar", "dtdm"], "subject": subjects},
    )
    out["n_inliers"] = ("relation", [int(f["n_inliers"]) for f in fits])
    # the least-squares line on every subject, beside RANSAC's (its R² is the squared Pearson r)
    ols = [sps.linregress(x, y) for y in ys]
    out["slope_ols"] = ("relation", [float(o.slope) for o in ols])
    out["r2_ols"] = ("relation", [float(o.rvalue ** 2) for o in ols])
    out["n_subjects"] = len(subjects)
    out["x"] = ("subject", x)
    out["y"] = (("relation", "subject"), np.array(ys))
    out["inlier"] = (("relation", "subject"), np.array([f["inlier"].values for f in fits]))
    out.attrs.update(x="mean beta deviation (global, lift bins)", y="behavioural error",
                     method="RANSACRegressor(LinearRegression())", seed=int(seed))
    return out


def roi_set_relation(condition_deviation: xr.DataArray, *, seed: int,
                     max_trials: int = 1000) -> xr.Dataset:
    """Sensorimotor (y) against global (x) deviations over every subject, condition and bin."""
    x = condition_deviation.sel(roi_set="global").values.ravel()
    y = condition_deviation.sel(roi_set="sensorimotor").values.ravel()
    fit = ransac_line(x, y, seed=int(seed), max_trials=max_trials)
    return xr.Dataset({"slope": float(fit["slope"]), "intercept": float(fit["intercept"]),
                       "r2_inliers": float(fit["r2_inliers"]), "r2_all": float(fit["r2_all"])})


def beta_relations(errors: xr.Dataset, betas: xr.Dataset, *, seed: int, max_trials: int = 1000,
                   residual_threshold: float | None = None) -> xr.Dataset:
    """The error relations of the global ROI set and the sensorimotor-vs-global relation.

    Parameters
    ----------
    errors : xarray.Dataset
        ``tdm_error``, ``cvar_error``, ``dtdm_error`` over ``subject``.
    betas : xarray.Dataset
        ``mean_beta_deviation`` (roi_set, subject) and ``condition_deviation`` (roi_set,
        subject, condition, fir_bin), from :func:`motorloop.dtdm.betas.beta_distance_comparison`.

    Returns
    -------
    xarray.Dataset
        :func:`error_relations`, with the line of :func:`roi_set_relation` as ``roi_set_slope``,
        ``roi_set_intercept``, ``roi_set_r2_inliers`` and ``roi_set_r2_all``.
    """
    rel = error_relations(errors, betas["mean_beta_deviation"].sel(roi_set="global", drop=True),
                          seed=seed, max_trials=max_trials,
                          residual_threshold=residual_threshold)
    sets = roi_set_relation(betas["condition_deviation"], seed=seed, max_trials=max_trials)
    return rel.assign({f"roi_set_{k}": v for k, v in sets.data_vars.items()})
