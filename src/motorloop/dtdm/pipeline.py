"""The P3 pipeline (Mitchell et al. 2021): from lift traces and FIR betas to the DTDM relation.

Pure functions on xarray objects; the workflow steps (:mod:`motorloop.steps.dtdm`) read and write
the artifacts around them. Choices the paper leaves open are made here, each stated where it is
made:

- Conditions: per block of ``block_trials`` trials, each condition is a range of
  ``trial_in_block`` (pre 2-4, 5-7, 8-10; rotation 11; post 12-14, 15-17, 18-20). Trials outside
  every condition (trial 1 of each block) are not analysed, and counted. "pre/post" pools every
  pre and post condition; "rot" pools the rotation condition(s).
- Distances (behaviour and betas) are taken *within a subject*, between every pair of its
  samples across runs and blocks: ideal = pre/post vs pre/post (each unordered pair of distinct
  samples once), error = pre/post vs rot (all pairs). Pooled distributions are the union of the
  subjects' within-subject distances, so between-subject differences never count as error.
- A subject enters the per-subject analyses when it has at least ``min_trials`` valid pre/post
  and rotation trials; the others are reported, counted and left out (never silently).
- Betas: each FIR bin gets its own treelet basis, fitted to the beta vectors of all subjects,
  runs and conditions of that bin (global = all ROIs, sensorimotor = the ROIs of the configured
  structures); distances are L2 in the K-feature space.
- Beta Weibulls: W_i^b and W_e^b are fitted per subject and FIR bin; the mean beta deviation of a
  subject is mean(W_e^b) - mean(W_i^b) averaged over the lift bins. The paper's t-tests compare
  W_i^b and W_e^b means across subjects (paired t, ideal minus error, so t < 0 when the error
  distances are larger), with each subject's means averaged over the pre-lift or lift bins.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence

import numpy as np
import xarray as xr
from scipy import stats as sps

from motorloop.analysis.hrf import fir_bin_responses, select_lift_bins
from motorloop.analysis.weibull import (
    WeibullParams,
    cvar_error,
    dtdm_error,
    fit_weibull,
    pairwise_distances,
    tdm_error,
    weibull_mean,
)
from motorloop.errors import InputError
from motorloop.preprocess.kinematics import LiftCriteria, lift_states

__all__ = [
    "BETA_DIMS",
    "PAPER_VALUES",
    "ConditionDesign",
    "beta_distance_weibulls",
    "beta_ttests",
    "check_betas",
    "distance_histograms",
    "error_relations",
    "included_subjects",
    "lift_bin_selection",
    "pca_variance_curves",
    "roi_set_relation",
    "roi_sets",
    "state_histograms",
    "state_samples",
    "subject_error_distributions",
    "subject_state_distances",
    "subsample",
    "summary_table",
    "treelet_features",
    "trial_states",
]

BETA_DIMS = ("subject", "run", "condition", "fir_bin", "roi")
GROUPS = ("pre", "rot", "post")

#: The paper's reported values (P3 §3.1, §3.3, Fig 2 and 7), printed next to ours in stats.csv.
PAPER_VALUES = {
    ("states_prepost_vs_rot", "A2"): 89.21431,
    ("distances_error_vs_ideal", "A2"): 60.66115,
    ("weibull_ideal", "shape"): 1.062,
    ("weibull_ideal", "scale"): 2.047,
    ("weibull_ideal", "gof_A2"): 1.184024,
    ("weibull_error", "shape"): 1.504,
    ("weibull_error", "scale"): 4.947,
    ("weibull_error", "gof_A2"): 1.72791,
    ("beta_ttest_pre_lift", "t"): -1.572965,
    ("beta_ttest_lift", "t"): -8.73572,
    ("tdm_vs_beta_deviation", "r2_all"): 0.44,
    ("cvar_vs_beta_deviation", "r2_all"): 0.46,
    ("dtdm_vs_beta_deviation", "r2_all"): 0.55,
    ("pca_global", "n_pcs_min"): 30,
    ("pca_global", "n_pcs_max"): 40,
}


# --------------------------------------------------------------------------- conditions


@dataclasses.dataclass(frozen=True)
class ConditionDesign:
    """The conditions of one block: name, group (pre, rot, post) and trial_in_block range.

    Build it with :meth:`from_config` from ``{name: {group, trials: [first, last]}}``.
    """

    names: tuple[str, ...]
    groups: tuple[str, ...]
    first: tuple[int, ...]
    last: tuple[int, ...]
    block_trials: int

    @classmethod
    def from_config(cls, conditions: Mapping, block_trials: int) -> ConditionDesign:
        """Validate a config mapping: known groups, ranges inside the block, no overlaps."""
        if int(block_trials) != block_trials or block_trials < 2:
            raise ValueError(f"block_trials must be an integer >= 2, got {block_trials}")
        names, groups, first, last = [], [], [], []
        taken = np.zeros(int(block_trials) + 1, dtype=bool)
        for name, spec in conditions.items():
            group = spec["group"]
            lo, hi = (int(v) for v in spec["trials"])
            if group not in GROUPS:
                raise ValueError(f"condition {name}: group must be one of {GROUPS}, got {group!r}")
            if not 1 <= lo <= hi <= block_trials:
                raise ValueError(f"condition {name}: trials [{lo}, {hi}] must lie in "
                                 f"1..{block_trials}")
            if taken[lo:hi + 1].any():
                raise ValueError(f"condition {name}: trials [{lo}, {hi}] overlap another "
                                 "condition")
            taken[lo:hi + 1] = True
            names.append(str(name))
            groups.append(group)
            first.append(lo)
            last.append(hi)
        design = cls(tuple(names), tuple(groups), tuple(first), tuple(last), int(block_trials))
        if not design.rotation or not design.prepost:
            raise ValueError("conditions: need at least one rot and one pre or post condition")
        return design

    @property
    def rotation(self) -> tuple[str, ...]:
        return tuple(n for n, g in zip(self.names, self.groups) if g == "rot")

    @property
    def prepost(self) -> tuple[str, ...]:
        return tuple(n for n, g in zip(self.names, self.groups) if g != "rot")

    def group_of(self, name: str) -> str:
        return self.groups[self.names.index(name)]

    def label_trials(self, trial_in_block) -> np.ndarray:
        """Condition name of each trial ("" for a trial outside every condition)."""
        tib = np.asarray(trial_in_block)
        labels = np.full(tib.shape, "", dtype=object)
        for name, lo, hi in zip(self.names, self.first, self.last):
            labels[(tib >= lo) & (tib <= hi)] = name
        return labels.astype(str)


# --------------------------------------------------------------------------- behaviour


def trial_states(lift: xr.Dataset, criteria: LiftCriteria, design: ConditionDesign,
                 grasp: str = "unconstrained", source: str = "lift kinematics"):
    """Lift state of every trial, its condition, and the per-subject counts of what was excluded.

    Parameters
    ----------
    lift : xarray.Dataset
        Ingested traces (``motorloop.io.tables.read_lift_table``): ``height_mm`` and ``roll_deg``
        (trial, sample) padded with NaN, ``n_samples`` and the per-trial ``subject``, ``run``,
        ``block``, ``trial_number``, ``trial_in_block``, ``grasp``.
    criteria : LiftCriteria
        Filter, lift and error settings.
    design : ConditionDesign
    grasp : str
        Grasp type analysed (the paper: unconstrained); other trials are counted and skipped.
    source : str
        Named in error messages (the file).

    Returns
    -------
    states : xarray.Dataset
        Dim ``trial`` (the analysed grasp's trials): ``subject``, ``run``, ``block``,
        ``trial_number``, ``trial_in_block``, ``condition`` ("" outside), ``group``, ``lifted``,
        ``state_deg`` (NaN without a lift), ``error``, ``onset_time`` and ``valid`` (lifted and
        in a condition).
    counts : xarray.Dataset
        Dim ``subject``: ``n_trials``, ``n_other_grasp``, ``n_no_lift``, ``n_outside_conditions``,
        ``n_valid``, ``n_errors``, ``n_prepost``, ``n_rot``.
    """
    needed = ("height_mm", "roll_deg", "n_samples", "subject", "run", "block", "trial_number",
              "trial_in_block", "grasp")
    missing = [v for v in needed if v not in lift]
    if missing:
        raise InputError(source, "variables", f"missing {', '.join(missing)}")
    tib = lift["trial_in_block"].values
    outside_block = (tib < 1) | (tib > design.block_trials)
    if outside_block.any():
        i = int(np.flatnonzero(outside_block)[0])
        raise InputError(source, "trial_in_block", f"{tib[i]} outside 1..{design.block_trials} "
                         f"(subject {lift['subject'].values[i]}, run {lift['run'].values[i]})")
    all_subjects = np.unique(lift["subject"].values.astype(str))
    keep = lift["grasp"].values.astype(str) == grasp
    if not keep.any():
        raise InputError(source, "grasp", f"no trial has grasp {grasp!r} (have: "
                         f"{', '.join(map(str, np.unique(lift['grasp'].values)))})")
    sub = lift.isel(trial=np.flatnonzero(keep))
    n = sub["n_samples"].values.astype(int)
    names = [f"{s}/run{r}/trial{t}" for s, r, t in
             zip(sub["subject"].values, sub["run"].values, sub["trial_number"].values)]
    heights = [sub["height_mm"].values[i, : n[i]] for i in range(n.size)]
    rolls = [sub["roll_deg"].values[i, : n[i]] for i in range(n.size)]
    try:
        result = lift_states(heights, rolls, trial=names, criteria=criteria)
    except ValueError as exc:
        raise InputError(source, "trace", str(exc)) from exc
    condition = design.label_trials(sub["trial_in_block"].values)
    group = np.array([design.group_of(c) if c else "" for c in condition])
    lifted = result["lifted"].values
    states = xr.Dataset(
        {
            "subject": ("trial", sub["subject"].values.astype(str)),
            "run": ("trial", sub["run"].values),
            "block": ("trial", sub["block"].values),
            "trial_number": ("trial", sub["trial_number"].values),
            "trial_in_block": ("trial", sub["trial_in_block"].values),
            "condition": ("trial", condition),
            "group": ("trial", group),
            "lifted": ("trial", lifted),
            "state_deg": ("trial", result["state_deg"].values, {"units": "deg"}),
            "error": ("trial", result["error"].values),
            "onset_time": ("trial", result["onset_time"].values, {"units": "s"}),
            "valid": ("trial", lifted & (condition != "")),
        },
        coords={"trial": np.arange(n.size)},
        attrs={**dataclasses.asdict(criteria), "grasp": grasp,
               "conditions": " ".join(design.names)},
    )
    counts = _trial_counts(states, lift["subject"].values.astype(str), keep, all_subjects)
    return states, counts


def _trial_counts(states: xr.Dataset, subject_all, keep, subjects) -> xr.Dataset:
    s = states["subject"].values
    valid = states["valid"].values
    group = states["group"].values

    def per(mask):
        return [int(np.sum(mask & (s == name))) for name in subjects]

    return xr.Dataset(
        {
            "n_trials": ("subject", [int(np.sum(subject_all == name)) for name in subjects]),
            "n_other_grasp": ("subject", [int(np.sum((subject_all == name) & ~keep))
                                          for name in subjects]),
            "n_no_lift": ("subject", per(~states["lifted"].values)),
            "n_outside_conditions": ("subject", per(states["lifted"].values
                                                    & (states["condition"].values == ""))),
            "n_valid": ("subject", per(valid)),
            "n_errors": ("subject", per(valid & states["error"].values)),
            "n_prepost": ("subject", per(valid & (group != "rot"))),
            "n_rot": ("subject", per(valid & (group == "rot"))),
        },
        coords={"subject": list(subjects)},
    )


def included_subjects(counts: xr.Dataset, min_prepost: int, min_rot: int) -> xr.DataArray:
    """Which subjects have enough valid trials for their own W_i and W_e, and why not."""
    reasons = []
    for name in counts["subject"].values:
        c = counts.sel(subject=name)
        why = []
        if int(c["n_valid"]) == 0:
            why.append(f"no valid trials ({int(c['n_no_lift'])} of {int(c['n_trials'])} "
                       "without a detectable lift)")
        else:
            if int(c["n_prepost"]) < min_prepost:
                why.append(f"{int(c['n_prepost'])} valid pre/post trials (need {min_prepost})")
            if int(c["n_rot"]) < min_rot:
                why.append(f"{int(c['n_rot'])} valid rotation trials (need {min_rot})")
        reasons.append("; ".join(why))
    return xr.DataArray(np.array(reasons, dtype=str), dims="subject",
                        coords={"subject": counts["subject"].values}, name="excluded_because")


def _valid_states(states: xr.Dataset) -> xr.Dataset:
    return states.isel(trial=np.flatnonzero(states["valid"].values))


def state_histograms(states: xr.Dataset, design: ConditionDesign, n_bins: int,
                     seed) -> xr.Dataset:
    """Histograms of the valid states per condition, and of pre/post conditions resampled to the
    rotation sample size (uniformly, with replacement; paper Fig 4 second row).

    Returns
    -------
    xarray.Dataset
        ``count`` and ``resampled_count`` (condition, state_bin), ``edges`` (edge), ``n``
        (condition). For the rotation condition the resampled counts are its own counts.
    """
    valid = _valid_states(states)
    values = valid["state_deg"].values
    if values.size == 0:
        raise InputError("lift states", "state_deg", "no valid trial in any condition")
    edges = np.linspace(0.0, float(np.ceil(values.max())), int(n_bins) + 1)
    n_rot = int(np.isin(valid["condition"].values, design.rotation).sum())
    rng = np.random.default_rng(seed)
    counts, resampled, sizes = [], [], []
    for name in design.names:
        x = values[valid["condition"].values == name]
        sizes.append(x.size)
        counts.append(np.histogram(x, edges)[0])
        if name in design.rotation or x.size == 0 or n_rot == 0:
            resampled.append(counts[-1])
        else:
            resampled.append(np.histogram(rng.choice(x, n_rot, replace=True), edges)[0])
    return xr.Dataset(
        {
            "count": (("condition", "state_bin"), np.array(counts)),
            "resampled_count": (("condition", "state_bin"), np.array(resampled)),
            "edges": ("edge", edges, {"units": "deg"}),
            "n": ("condition", sizes),
            "group": ("condition", list(design.groups)),
        },
        coords={"condition": list(design.names)},
        attrs={"n_rotation": n_rot},
    )


def state_samples(states: xr.Dataset) -> dict[str, np.ndarray]:
    """Valid states pooled by group: ``prepost``, ``rot``, ``pre`` and ``post``."""
    valid = _valid_states(states)
    x, g = valid["state_deg"].values, valid["group"].values
    return {"prepost": x[g != "rot"], "rot": x[g == "rot"], "pre": x[g == "pre"],
            "post": x[g == "post"]}


def subject_state_distances(states: xr.Dataset, subject: str) -> tuple[np.ndarray, np.ndarray]:
    """One subject's ideal (pre/post vs pre/post) and error (pre/post vs rot) state distances."""
    valid = _valid_states(states)
    mine = valid["subject"].values == subject
    x, g = valid["state_deg"].values[mine], valid["group"].values[mine]
    prepost, rot = x[g != "rot"], x[g == "rot"]
    return pairwise_distances(prepost), pairwise_distances(prepost, rot)


def _fit(d: np.ndarray, what: str) -> WeibullParams:
    try:
        return fit_weibull(d, name=what)
    except ValueError as exc:
        raise InputError("Weibull fit", what, str(exc).removeprefix(f"{what}: ")) from exc


def subject_error_distributions(states: xr.Dataset, subjects: Sequence[str],
                                alpha: float) -> tuple[xr.Dataset, dict]:
    """W_i and W_e per subject and pooled, with the DTDM, TDM and CVaR errors.

    Parameters
    ----------
    states : xarray.Dataset
        From :func:`trial_states`.
    subjects : sequence of str
        The included subjects (see :func:`included_subjects`).
    alpha : float
        CVaR tail probability.

    Returns
    -------
    fits : xarray.Dataset
        ``shape``, ``scale``, ``mean``, ``n_distances`` over (subject, distribution) and
        ``dtdm_error``, ``tdm_error``, ``cvar_error`` over subject; the pooled fits as
        ``pooled_shape``, ``pooled_scale``, ``pooled_mean``, ``pooled_n_distances``
        (distribution) and the pooled errors as ``pooled_dtdm_error`` etc.
    distances : dict
        ``{subject: (ideal, error)}`` and ``"pooled": (ideal, error)`` arrays.
    """
    if not len(subjects):
        raise InputError("lift states", "subjects", "no subject has enough valid trials for "
                         "its W_i and W_e")
    distances = {s: subject_state_distances(states, s) for s in subjects}
    distances["pooled"] = tuple(np.concatenate([distances[s][k] for s in subjects])
                                for k in (0, 1))
    rows = {}
    for key, (ideal, error) in distances.items():
        wi, we = _fit(ideal, f"{key} ideal distances"), _fit(error, f"{key} error distances")
        rows[key] = dict(shape=[wi.shape, we.shape], scale=[wi.scale, we.scale],
                         mean=[weibull_mean(wi), weibull_mean(we)],
                         n_distances=[ideal.size, error.size], dtdm_error=dtdm_error(wi, we),
                         tdm_error=tdm_error(wi, we), cvar_error=cvar_error(wi, we, alpha))
    names = list(subjects)
    ds = xr.Dataset(coords={"subject": names, "distribution": ["ideal", "error"]})
    for key in ("shape", "scale", "mean", "n_distances"):
        ds[key] = (("subject", "distribution"), np.array([rows[s][key] for s in names]))
        ds[f"pooled_{key}"] = ("distribution", np.array(rows["pooled"][key]))
    for key in ("dtdm_error", "tdm_error", "cvar_error"):
        ds[key] = ("subject", np.array([rows[s][key] for s in names]))
        ds[f"pooled_{key}"] = rows["pooled"][key]
    ds.attrs.update(alpha=float(alpha), kl_direction="KL(W_i || W_e)",
                    distances="within subject: ideal = pre/post vs pre/post, error = pre/post vs rot")
    return ds, distances


def distance_histograms(distances: Mapping, n_bins: int) -> xr.Dataset:
    """Density histograms of the ideal and error distances, pooled and per subject, on one grid."""
    top = max(float(np.max(d)) for pair in distances.values() for d in pair)
    edges = np.linspace(0.0, top, int(n_bins) + 1)
    keys = [k for k in distances if k != "pooled"]

    def hist(pair):
        return [np.histogram(d, edges, density=True)[0] for d in pair]

    return xr.Dataset(
        {
            "density": (("subject", "distribution", "distance_bin"),
                        np.array([hist(distances[k]) for k in keys])),
            "pooled_density": (("distribution", "distance_bin"), np.array(hist(
                distances["pooled"]))),
            "distance_edges": ("distance_edge", edges),
        },
        coords={"subject": keys, "distribution": ["ideal", "error"]},
    )


def subsample(x: np.ndarray, max_samples: int, rng: np.random.Generator) -> np.ndarray:
    """At most ``max_samples`` values drawn without replacement (all of them when fewer)."""
    x = np.asarray(x)
    if x.size <= max_samples:
        return x
    return rng.choice(x, size=int(max_samples), replace=False)


# --------------------------------------------------------------------------- betas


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
    from motorloop.preprocess.treelets import TreeletTransform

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
    from motorloop.analysis.pca import fit_pca, n_components_for_variance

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
    return responses.assign(is_lift_bin=("fir_bin", np.isin(bins, lift)),
                            is_pre_lift_bin=("fir_bin", np.isin(bins, pre)))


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
                subject_mean[si, j, :, b] = [weibull_mean(_fit(ideal, f"{where}: ideal")),
                                             weibull_mean(_fit(error, f"{where}: error"))]
                pooled[0].append(ideal)
                pooled[1].append(error)
                for c in range(n_cond):
                    d = _within_subject_distances(f, [c], [k for k in range(n_cond) if k != c])
                    cond_dev[si, j, c, b] = d.mean()
                    per_condition[c].append(d)
            if roi_set != "global":
                continue
            for c in range(n_cond):
                w = _fit(np.concatenate(per_condition[c]), f"{names[c]} vs others, fir_bin {b}")
                cond_fit[:, c, b] = w.shape, w.scale, weibull_mean(w)
            for k in (0, 1):
                w = _fit(np.concatenate(pooled[k]), f"pooled, fir_bin {b}")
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


# --------------------------------------------------------------------------- relations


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
    from motorloop.stats.regression import ransac_line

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
    from motorloop.stats.regression import ransac_line

    x = condition_deviation.sel(roi_set="global").values.ravel()
    y = condition_deviation.sel(roi_set="sensorimotor").values.ravel()
    fit = ransac_line(x, y, seed=int(seed), max_trials=max_trials)
    return xr.Dataset({"slope": float(fit["slope"]), "intercept": float(fit["intercept"]),
                       "r2_inliers": float(fit["r2_inliers"]), "r2_all": float(fit["r2_all"])})


# --------------------------------------------------------------------------- table


def summary_table(rows: Sequence[tuple[str, str, float]]) -> xr.Dataset:
    """Tidy statistics table: one row per (result, quantity), with the paper's value beside."""
    return xr.Dataset(
        {
            "result": ("row", [r[0] for r in rows]),
            "quantity": ("row", [r[1] for r in rows]),
            "value": ("row", np.array([float(r[2]) for r in rows])),
            "paper_value": ("row", np.array([PAPER_VALUES.get((r[0], r[1]), np.nan)
                                             for r in rows])),
        },
        coords={"row": np.arange(len(rows))},
    )
