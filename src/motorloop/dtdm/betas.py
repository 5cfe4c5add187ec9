"""P3 betas: validation, ROI sets, treelet features, PCA curves, lift bins, beta distances.

Pure functions on xarray objects; the steps (:mod:`motorloop.steps.dtdm`) read and write the
artifacts around them. Choices the paper leaves open are made here, each stated where it is
made:

- Distances between beta vectors are taken within a subject, as the behavioural ones
  (:mod:`motorloop.dtdm.states`): ideal = pre/post vs pre/post, error = pre/post vs rot.
- Each FIR bin gets its own treelet basis, fitted to the beta vectors of all subjects, runs and
  conditions of that bin (global = all ROIs, sensorimotor = the ROIs of the configured
  structures); distances are L2 in the K-feature space.
- W_i^b and W_e^b are fitted per subject and FIR bin; the mean beta deviation of a subject is
  mean(W_e^b) - mean(W_i^b) averaged over the lift bins. The paper's t-tests compare W_i^b and
  W_e^b means across subjects (paired t, ideal minus error, so t < 0 when the error distances
  are larger), with each subject's means averaged over the pre-lift or lift bins.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import xarray as xr
from scipy import stats as sps

from motorloop.analysis.hrf import fir_bin_responses, select_lift_bins
from motorloop.analysis.pca import fit_pca, n_components_for_variance
from motorloop.analysis.weibull import pairwise_distances, weibull_mean
from motorloop.dtdm.conditions import ConditionDesign
from motorloop.dtdm.states import fit_distances
from motorloop.errors import InputError
from motorloop.preprocess.treelets import TreeletTransform

__all__ = [
    "BETA_DIMS",
    "beta_distance_comparison",
    "beta_distance_weibulls",
    "beta_features",
    "beta_ttests",
    "check_betas",
    "lift_bin_selection",
    "pca_variance_curves",
    "roi_sets",
    "treelet_features",
]

BETA_DIMS = ("subject", "run", "condition", "fir_bin", "roi")


def check_betas(betas: xr.DataArray, design: ConditionDesign, n_fir_bins: int,
                source: str = "betas") -> xr.DataArray:
    """Validate the beta array and return it with the conditions in the design's order.

    Raises
    ------
    InputError
        For wrong dims, a condition of the design missing from the betas (or one the design does
        not know), a FIR bin count other than ``n_fir_bins``, or NaN/infinite betas (naming the
        first such cell).
    """
    if set(betas.dims) != set(BETA_DIMS):
        raise InputError(source, "beta", f"dims {betas.dims}, expected {BETA_DIMS}")
    betas = betas.transpose(*BETA_DIMS)
    have = [str(c) for c in betas["condition"].values]
    missing = [c for c in design.names if c not in have]
    unknown = [c for c in have if c not in design.names]
    if missing or unknown:
        raise InputError(source, "condition", f"missing {missing or 'none'}, not in the config's "
                         f"dtdm.conditions {unknown or 'none'}")
    if betas.sizes["fir_bin"] != n_fir_bins:
        raise InputError(source, "fir_bin", f"{betas.sizes['fir_bin']} bins, the config "
                         f"(dtdm.betas.n_fir_bins) says {n_fir_bins}")
    bad = ~np.isfinite(betas.values)
    if bad.any():
        first = np.unravel_index(int(np.flatnonzero(bad)[0]), bad.shape)
        where = ", ".join(f"{d}={betas[d].values[i]}" for d, i in zip(BETA_DIMS, first))
        raise InputError(source, "beta", f"{int(bad.sum())} NaN or infinite values (first at "
                         f"{where}); a missing ROI or image cannot be analysed")
    return betas.sel(condition=list(design.names)).astype(float)


def roi_sets(rois: Sequence[str], structures: Sequence[str],
             source: str = "betas") -> tuple[dict[str, list[str]], list[str]]:
    """Global (all ROIs) and sensorimotor (ROIs ``"<structure> L"`` / ``"<structure> R"``) sets.

    Returns
    -------
    sets : dict
        ``{"global": [...], "sensorimotor": [...]}`` ROI labels in the data's order.
    missing : list of str
        Configured structures with no ROI in the data (the caller logs them).
    """
    rois = [str(r) for r in rois]
    structure_of = {r: r.rsplit(" ", 1)[0] if r.endswith((" L", " R")) else r for r in rois}
    wanted = set(structures)
    sensorimotor = [r for r in rois if structure_of[r] in wanted]
    if len(sensorimotor) < 2:
        raise InputError(source, "roi", f"{len(sensorimotor)} ROI(s) of the sensorimotor "
                         "structures (dtdm.betas.sensorimotor_structures); labels must read "
                         "'<structure> L' or '<structure> R'")
    found = {structure_of[r] for r in sensorimotor}
    return {"global": rois, "sensorimotor": sensorimotor}, [s for s in structures
                                                            if s not in found]


def treelet_features(betas: xr.DataArray, sets: Mapping[str, Sequence[str]],
                     n_features: int) -> xr.Dataset:
    """K treelet features of the beta vectors, one basis per ROI set and FIR bin.

    Returns
    -------
    xarray.Dataset
        ``features`` (roi_set, subject, run, condition, fir_bin, feature) and
        ``explained_variance_ratio`` (roi_set, fir_bin, feature) of the selected basis vectors.
    """
    dims = BETA_DIMS[:-1]
    shape = tuple(betas.sizes[d] for d in dims)
    features = np.empty((len(sets),) + shape + (int(n_features),))
    ratio = np.empty((len(sets), betas.sizes["fir_bin"], int(n_features)))
    for i, (name, rois) in enumerate(sets.items()):
        if len(rois) < n_features:
            raise InputError("betas", "roi", f"{name} set has {len(rois)} ROIs, fewer than the "
                             f"{n_features} treelet features (dtdm.betas.n_features)")
        x = betas.sel(roi=list(rois))
        for b in range(betas.sizes["fir_bin"]):
            flat = x.isel(fir_bin=b).values.reshape(-1, len(rois))
            try:
                model = TreeletTransform(n_components=int(n_features)).fit(flat)
            except ValueError as exc:
                raise InputError("betas", f"{name} ROIs, fir_bin {b}", str(exc)) from exc
            features[i, :, :, :, b] = model.transform(flat).reshape(shape[:3] + (-1,))
            ratio[i, b] = model.explained_variance_ratio_
    coords = {d: betas[d].values for d in dims}
    return xr.Dataset(
        {
            "features": (("roi_set",) + dims + ("feature",), features),
            "explained_variance_ratio": (("roi_set", "fir_bin", "feature"), ratio),
            "n_rois": ("roi_set", [len(r) for r in sets.values()]),
        },
        coords={"roi_set": list(sets), **coords, "feature": np.arange(1, int(n_features) + 1)},
        attrs={"basis": "treelet transform, full tree, K highest-variance vectors, per ROI set "
                        "and FIR bin"},
    )


def pca_variance_curves(betas: xr.DataArray, fraction: float = 0.5) -> xr.Dataset:
    """Cumulative explained variance of the beta vectors' PCA per FIR bin (paper Fig 2).

    The samples of a bin are all subjects, runs and conditions; the features are the ROIs.
    """
    curves, needed = [], []
    for b in range(betas.sizes["fir_bin"]):
        flat = betas.isel(fir_bin=b).values.reshape(-1, betas.sizes["roi"])
        ratio = fit_pca(flat).explained_variance_ratio
        curves.append(np.cumsum(ratio))
        needed.append(n_components_for_variance(ratio, fraction))
    width = max(c.size for c in curves)
    padded = np.full((len(curves), width), np.nan)
    for i, c in enumerate(curves):
        padded[i, : c.size] = c
    return xr.Dataset(
        {"cumulative_explained_variance": (("fir_bin", "pc"), padded),
         "n_pcs_for_fraction": ("fir_bin", needed)},
        coords={"fir_bin": betas["fir_bin"].values, "pc": np.arange(1, width + 1)},
        attrs={"fraction": float(fraction)},
    )


def beta_features(betas: xr.DataArray, design: ConditionDesign, *, n_fir_bins: int,
                  structures: Sequence[str], n_features: int, pca_fraction: float,
                  source: str = "betas") -> tuple[xr.Dataset, list[str]]:
    """Validated betas -> treelet features of both ROI sets and the global PCA variance curves.

    Parameters
    ----------
    betas : xarray.DataArray
        Over :data:`BETA_DIMS` (:func:`check_betas` validates them).
    design : ConditionDesign
    n_fir_bins : int
        FIR bins the betas must have.
    structures : sequence of str
        The sensorimotor structures (:func:`roi_sets`).
    n_features : int
        Treelet features per ROI set and FIR bin.
    pca_fraction : float
        Variance fraction whose PC count is reported per FIR bin.
    source : str
        Named in error messages (the file).

    Returns
    -------
    features : xarray.Dataset
        :func:`treelet_features` and :func:`pca_variance_curves` (of the global set) in one.
    missing : list of str
        Configured structures with no ROI in the betas (the caller logs them).
    """
    betas = check_betas(betas, design, n_fir_bins, source=source)
    sets, missing = roi_sets(betas["roi"].values, structures, source=source)
    features = treelet_features(betas, sets, n_features)
    pca = pca_variance_curves(betas.sel(roi=sets["global"]), pca_fraction)
    out = xr.merge([features, pca], combine_attrs="drop")
    out.attrs.update(fraction=float(pca_fraction), basis=features.attrs["basis"],
                     sensorimotor_rois="; ".join(sets["sensorimotor"]))
    return out, missing


def lift_bin_selection(n_bins: int, bin_width_s: float, pre_lift_onset_bin: int,
                       lift_onset_bin: int, hrf_params: Sequence[float], microtime: int,
                       threshold: float, pre_lift_bins: Sequence[int]) -> xr.Dataset:
    """Lift bins from two canonical HRFs read as a gamma mixture, and the pre-lift bins."""
    responses = fir_bin_responses(n_bins, bin_width_s, pre_lift_onset_bin, lift_onset_bin,
                                  hrf_params, microtime)
    lift = select_lift_bins(responses, threshold)
    if lift.size == 0:
        raise InputError("config", "dtdm.betas.lift_threshold",
                         f"no FIR bin has P(lift | bin) > {threshold}")
    pre = np.asarray(pre_lift_bins, dtype=int)
    if np.any((pre < 0) | (pre >= n_bins)) or np.intersect1d(pre, lift).size:
        raise InputError("config", "dtdm.betas.pre_lift_bins",
                         f"{pre.tolist()} must be bins of 0..{n_bins - 1} outside the lift bins "
                         f"{lift.tolist()}")
    bins = responses["fir_bin"].values
    out = responses.assign(is_lift_bin=("fir_bin", np.isin(bins, lift)),
                           is_pre_lift_bin=("fir_bin", np.isin(bins, pre)),
                           lift_margin=responses["p_lift"] - float(threshold))
    out["lift_margin"].attrs["description"] = "P(lift | bin) minus the lift threshold"
    out.attrs["lift_threshold"] = float(threshold)
    return out


def _within_subject_distances(f: np.ndarray, cond_idx: Sequence[int], other_idx=None):
    """L2 distances among (or between) the vectors of some conditions; f is (run, cond, K)."""
    a = f[:, list(cond_idx)].reshape(-1, f.shape[-1])
    if other_idx is None:
        return pairwise_distances(a)
    return pairwise_distances(a, f[:, list(other_idx)].reshape(-1, f.shape[-1]))


def beta_distance_weibulls(features: xr.Dataset, design: ConditionDesign) -> xr.Dataset:
    """Weibulls of the beta-vector distances per FIR bin: per condition, W_i^b and W_e^b.

    Parameters
    ----------
    features : xarray.Dataset
        From :func:`treelet_features`.
    design : ConditionDesign

    Returns
    -------
    xarray.Dataset
        Global ROI set: ``condition_shape``/``condition_scale``/``condition_mean``
        (condition, fir_bin): each condition against all others, pooled over subjects;
        ``pooled_shape``/``pooled_scale``/``pooled_mean`` (distribution, fir_bin).
        Every ROI set: ``subject_mean`` (roi_set, subject, distribution, fir_bin) of the
        per-subject W_i^b / W_e^b fits, ``deviation`` = error - ideal mean (roi_set, subject,
        fir_bin), and ``condition_deviation`` (roi_set, subject, condition, fir_bin): mean
        distance of a condition's vectors to the other conditions' vectors.
    """
    f_all = features["features"]
    names = list(f_all["condition"].values)
    pp = [names.index(c) for c in design.prepost]
    rot = [names.index(c) for c in design.rotation]
    sets, subjects = list(f_all["roi_set"].values), list(f_all["subject"].values)
    n_bins, n_cond = f_all.sizes["fir_bin"], len(names)
    subject_mean = np.empty((len(sets), len(subjects), 2, n_bins))
    cond_dev = np.empty((len(sets), len(subjects), n_cond, n_bins))
    cond_fit = np.empty((3, n_cond, n_bins))
    pooled_fit = np.empty((3, 2, n_bins))
    for si, roi_set in enumerate(sets):
        values = f_all.sel(roi_set=roi_set).values  # subject, run, condition, fir_bin, feature
        for b in range(n_bins):
            per_condition = [[] for _ in names]
            pooled = ([], [])
            for j, subject in enumerate(subjects):
                f = values[j, :, :, b]
                ideal, error = _within_subject_distances(f, pp), _within_subject_distances(
                    f, pp, rot)
                where = f"subject {subject}, ROI set {roi_set}, fir_bin {b}"
                subject_mean[si, j, :, b] = [
                    weibull_mean(fit_distances(ideal, f"{where}: ideal")),
                    weibull_mean(fit_distances(error, f"{where}: error"))]
                pooled[0].append(ideal)
                pooled[1].append(error)
                for c in range(n_cond):
                    d = _within_subject_distances(f, [c], [k for k in range(n_cond) if k != c])
                    cond_dev[si, j, c, b] = d.mean()
                    per_condition[c].append(d)
            if roi_set != "global":
                continue
            for c in range(n_cond):
                w = fit_distances(np.concatenate(per_condition[c]),
                                  f"{names[c]} vs others, fir_bin {b}")
                cond_fit[:, c, b] = w.shape, w.scale, weibull_mean(w)
            for k in (0, 1):
                w = fit_distances(np.concatenate(pooled[k]), f"pooled, fir_bin {b}")
                pooled_fit[:, k, b] = w.shape, w.scale, weibull_mean(w)
    dims_c, dims_p = ("condition", "fir_bin"), ("distribution", "fir_bin")
    return xr.Dataset(
        {
            "condition_shape": (dims_c, cond_fit[0]), "condition_scale": (dims_c, cond_fit[1]),
            "condition_mean": (dims_c, cond_fit[2]),
            "pooled_shape": (dims_p, pooled_fit[0]), "pooled_scale": (dims_p, pooled_fit[1]),
            "pooled_mean": (dims_p, pooled_fit[2]),
            "subject_mean": (("roi_set", "subject", "distribution", "fir_bin"), subject_mean),
            "deviation": (("roi_set", "subject", "fir_bin"),
                          subject_mean[:, :, 1] - subject_mean[:, :, 0]),
            "condition_deviation": (("roi_set", "subject", "condition", "fir_bin"), cond_dev),
            "group": ("condition", [design.group_of(c) for c in names]),
        },
        coords={"roi_set": sets, "subject": subjects, "condition": names,
                "distribution": ["ideal", "error"], "fir_bin": f_all["fir_bin"].values},
        attrs={"distance": "L2 between treelet features, within subject",
               "ideal": "pre/post vs pre/post", "error": "pre/post vs rot"},
    )


def beta_ttests(subject_mean: xr.DataArray, bins: xr.Dataset) -> xr.Dataset:
    """Paired t-tests across subjects of W_i^b vs W_e^b means, pre-lift bins and lift bins.

    ``t`` is ideal minus error (negative when the error distances are larger, as in the paper).
    """
    rows = {}
    for name, mask in (("pre_lift", bins["is_pre_lift_bin"]), ("lift", bins["is_lift_bin"])):
        chosen = bins["fir_bin"].values[mask.values]
        m = subject_mean.sel(fir_bin=chosen).mean("fir_bin")
        ideal, error = m.sel(distribution="ideal").values, m.sel(distribution="error").values
        if ideal.size < 2:
            raise InputError("betas", "subject", "a paired t-test needs at least 2 subjects")
        res = sps.ttest_rel(ideal, error)
        rows[name] = (float(res.statistic), float(res.pvalue), ideal.size - 1,
                      " ".join(map(str, chosen)))
    return xr.Dataset(
        {"t": ("bin_set", [r[0] for r in rows.values()]),
         "p": ("bin_set", [r[1] for r in rows.values()]),
         "df": ("bin_set", [r[2] for r in rows.values()]),
         "bins": ("bin_set", [r[3] for r in rows.values()])},
        coords={"bin_set": list(rows)},
        attrs={"test": "paired t (scipy.stats.ttest_rel) across subjects, ideal minus error, "
                       "of each subject's W_i^b and W_e^b means averaged over the bins"},
    )


def beta_distance_comparison(features: xr.Dataset, design: ConditionDesign,
                             bins: xr.Dataset) -> xr.Dataset:
    """Beta-distance Weibulls, the t-tests of the global set and each subject's mean deviation.

    Parameters
    ----------
    features : xarray.Dataset
        From :func:`treelet_features`.
    design : ConditionDesign
    bins : xarray.Dataset
        From :func:`lift_bin_selection`.

    Returns
    -------
    xarray.Dataset
        :func:`beta_distance_weibulls`, the bins (without their HRF time axis), the t-tests of
        :func:`beta_ttests` as ``t_statistic``, ``t_p``, ``t_df``, ``t_bins`` (bin_set), and
        ``mean_beta_deviation`` (roi_set, subject): the deviation averaged over the lift bins.
    """
    lift = bins["fir_bin"].values[bins["is_lift_bin"].values]
    weibulls = beta_distance_weibulls(features, design)
    tests = beta_ttests(weibulls["subject_mean"].sel(roi_set="global"), bins)
    out = xr.merge([weibulls, bins.drop_vars("time"),
                    tests.rename({"t": "t_statistic", "p": "t_p", "df": "t_df", "bins": "t_bins"})],
                   combine_attrs="drop")
    out["mean_beta_deviation"] = weibulls["deviation"].sel(fir_bin=lift).mean("fir_bin")
    out.attrs.update(weibulls.attrs, lift_bins=" ".join(map(str, lift)),
                     t_test=tests.attrs["test"],
                     lift_threshold=float(bins.attrs.get("lift_threshold", np.nan)))
    return out
