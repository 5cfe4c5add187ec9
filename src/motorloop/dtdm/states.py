"""P3 behaviour: lift states per trial, exclusions, state and distance distributions, W_i and W_e.

Pure functions on xarray objects; the steps (:mod:`motorloop.steps.dtdm`) read and write the
artifacts around them. Choices the paper leaves open are made here, each stated where it is
made:

- Distances are taken *within a subject*, between every pair of its samples across runs and
  blocks: ideal = pre/post vs pre/post (each unordered pair of distinct samples once), error =
  pre/post vs rot (all pairs). Pooled distributions are the union of the subjects'
  within-subject distances, so between-subject differences never count as error.
- A subject enters the per-subject analyses when it has at least ``min_trials`` valid pre/post
  and rotation trials; the others are reported, counted and left out (never silently).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence

import numpy as np
import xarray as xr

from motorloop.analysis.weibull import (
    WeibullParams,
    cvar_error,
    dtdm_error,
    fit_weibull,
    pairwise_distances,
    tdm_error,
    weibull_mean,
)
from motorloop.dtdm.conditions import ConditionDesign
from motorloop.dtdm.intervals import state_ad_intervals, weibull_intervals
from motorloop.errors import InputError
from motorloop.preprocess.kinematics import LiftCriteria, lift_states
from motorloop.stats.rank_tests import (
    anderson_darling,
    anderson_darling_resampled,
    weibull_goodness_of_fit,
)

__all__ = [
    "STATE_COMPARISONS",
    "distance_histograms",
    "error_distributions",
    "fit_distances",
    "included_subjects",
    "state_distribution_tests",
    "state_histograms",
    "state_samples",
    "states_and_exclusions",
    "subject_error_distributions",
    "subject_state_distances",
    "subsample",
    "trial_states",
]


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


def states_and_exclusions(lift: xr.Dataset, criteria: LiftCriteria, design: ConditionDesign,
                          grasp: str, min_prepost: int, min_rot: int,
                          source: str = "lift kinematics") -> tuple[xr.Dataset, xr.Dataset]:
    """:func:`trial_states`, and which subjects the per-subject analyses leave out, and why.

    Returns
    -------
    states : xarray.Dataset
        As :func:`trial_states` returns it.
    counts : xarray.Dataset
        The counts of :func:`trial_states`, with ``excluded_because`` (:func:`included_subjects`;
        "" for a subject that enters) and ``included``.
    """
    states, counts = trial_states(lift, criteria, design, grasp, source=source)
    reasons = included_subjects(counts, min_prepost, min_rot)
    counts["excluded_because"] = reasons
    counts["included"] = reasons == ""
    return states, counts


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


#: The state comparisons of paper Fig 4: name, first and second sample of :func:`state_samples`
STATE_COMPARISONS = (("prepost_vs_rot", "prepost", "rot"), ("pre_vs_post", "pre", "post"))


def _checked(source, call, *args, **kwargs):
    """Run a statistics call whose ValueError means the data cannot support it."""
    try:
        return call(*args, **kwargs)
    except InputError:
        raise
    except ValueError as exc:
        raise InputError(source, call.__name__, str(exc)) from exc


def state_distribution_tests(states: xr.Dataset, design: ConditionDesign, histogram_bins: int,
                             n_resamples: int, n_repeats: int, seed_of: Callable[[str], int],
                             source: str = "lift states", n_boot: int = 200,
                             confidence_level: float = 0.95) -> xr.Dataset:
    """State histograms per condition and Anderson-Darling tests of the state distributions.

    The tests: pre/post against rotation and pre against post (permutation p), and pre/post
    resampled to the rotation's size against rotation, ``n_repeats`` times.

    Parameters
    ----------
    states : xarray.Dataset
        From :func:`trial_states`.
    design : ConditionDesign
    histogram_bins : int
        Bins of the state histograms (:func:`state_histograms`).
    n_resamples : int
        Permutations of each Anderson-Darling test.
    n_repeats : int
        Repeats of the resampled test.
    seed_of : callable
        Name -> seed of that named random stream (``resampled_histograms``, one per comparison
        of :data:`STATE_COMPARISONS`, ``resampled_ad``, ``ad_interval``).
    source : str
        Named in error messages (the file).
    n_boot, confidence_level : int, float
        Subject resamples and level of the A² intervals
        (:func:`motorloop.dtdm.intervals.state_ad_intervals`).

    Returns
    -------
    xarray.Dataset
        The histograms, with ``ad_statistic``, ``ad_p``, ``ad_ci`` (comparison, bound),
        ``ad_n`` (comparison, sample), ``resampled_statistic`` (repeat) and its medians
        ``resampled_statistic_median`` and ``resampled_p_median``.
    """
    hist = state_histograms(states, design, histogram_bins, seed_of("resampled_histograms"))
    samples = state_samples(states)
    tests = {name: _checked(source, anderson_darling, {a: samples[a], b: samples[b]},
                            n_resamples=n_resamples, seed=seed_of(name))
             for name, a, b in STATE_COMPARISONS}
    resampled = _checked(source, anderson_darling_resampled, samples["prepost"],
                         samples["rot"], n_repeats=n_repeats, seed=seed_of("resampled_ad"))
    valid = _valid_states(states)
    by_subject = [state_samples(valid.isel(trial=valid["subject"].values == s))
                  for s in np.unique(valid["subject"].values)]
    ad_ci = (_checked(source, state_ad_intervals, by_subject, STATE_COMPARISONS, n_boot=n_boot,
                      confidence_level=confidence_level, seed=seed_of("ad_interval"))
             if len(by_subject) >= 2 else  # no subjects to resample
             xr.DataArray(np.full((len(STATE_COMPARISONS), 2), np.nan), dims=("comparison", "bound"),
                          coords={"comparison": [c[0] for c in STATE_COMPARISONS],
                                  "bound": ["low", "high"]}))
    out = hist.assign(
        ad_statistic=("comparison", [float(t["statistic"]) for t in tests.values()]),
        ad_p=("comparison", [float(t["p"]) for t in tests.values()]),
        ad_n=(("comparison", "sample"), [t["n"].values for t in tests.values()]),
        resampled_statistic=("repeat", resampled["statistic"].values),
        resampled_statistic_median=resampled["statistic_median"],
        resampled_p_median=resampled["p_tabulated_median"],
    ).assign_coords(comparison=list(tests), sample=["first", "second"])
    out["ad_ci"] = ad_ci.sel(comparison=list(tests))
    out.attrs.update(ad_method="k-sample Anderson-Darling (midrank), permutation p",
                     resampled_method=resampled.attrs["method"])
    return out


def subject_state_distances(states: xr.Dataset, subject: str) -> tuple[np.ndarray, np.ndarray]:
    """One subject's ideal (pre/post vs pre/post) and error (pre/post vs rot) state distances."""
    valid = _valid_states(states)
    mine = valid["subject"].values == subject
    x, g = valid["state_deg"].values[mine], valid["group"].values[mine]
    prepost, rot = x[g != "rot"], x[g == "rot"]
    return pairwise_distances(prepost), pairwise_distances(prepost, rot)


def fit_distances(d: np.ndarray, what: str) -> WeibullParams:
    """Weibull fit of the distances ``d``; a fit the data cannot support is an InputError
    naming ``what`` (e.g. ``"sub-01 ideal distances"``)."""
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
        wi = fit_distances(ideal, f"{key} ideal distances")
        we = fit_distances(error, f"{key} error distances")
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
                    distances="within subject: ideal = pre/post vs pre/post, "
                              "error = pre/post vs rot")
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




def error_distributions(states: xr.Dataset, subjects: Sequence[str], *, cvar_alpha: float,
                        histogram_bins: int, n_mc_samples: int, n_resamples: int,
                        max_test_samples: int, seed_of: Callable[[str], int],
                        n_boot: int = 200, confidence_level: float = 0.95) -> xr.Dataset:
    """Distance distributions, their Weibull fits and errors, and the tests of the pooled ones.

    The pooled ideal and error distances are each subsampled to at most ``max_test_samples``
    (the tests' cost grows with the sample), then each gets an Anderson-Darling goodness of fit
    to its Weibull, and the two are compared with a k-sample Anderson-Darling test.

    Parameters
    ----------
    states : xarray.Dataset
        From :func:`trial_states`.
    subjects : sequence of str
        The included subjects (:func:`included_subjects`).
    cvar_alpha : float
        CVaR tail probability.
    histogram_bins : int
        Bins of the distance histograms (:func:`distance_histograms`).
    n_mc_samples : int
        Monte Carlo samples of each goodness of fit.
    n_resamples : int
        Permutations of the error vs ideal test.
    max_test_samples : int
        Most distances per tested set.
    seed_of : callable
        Name -> seed of that named random stream (``distance_subsample``, ``gof_ideal``,
        ``gof_error``, ``distance_ad``, ``weibull_interval``).
    n_boot, confidence_level : int, float
        Subject resamples and level of the pooled Weibull intervals
        (:func:`motorloop.dtdm.intervals.weibull_intervals`).

    Returns
    -------
    xarray.Dataset
        The fits of :func:`subject_error_distributions` and histograms of
        :func:`distance_histograms`, with ``gof_statistic``, ``gof_p``, ``gof_n`` and
        ``gof_shape`` (distribution), ``distance_ad_statistic`` and ``distance_ad_p``, and
        ``pooled_weibull_ci`` (distribution, parameter, bound).
    """
    fits, distances = subject_error_distributions(states, subjects, cvar_alpha)
    hist = distance_histograms(distances, histogram_bins)
    rng = np.random.default_rng(seed_of("distance_subsample"))
    ideal, error = (subsample(d, max_test_samples, rng) for d in distances["pooled"])
    tests = [_checked("distances", weibull_goodness_of_fit, d, n_mc_samples=n_mc_samples,
                      seed=seed_of(f"gof_{k}"))
             for k, d in (("ideal", ideal), ("error", error))]
    ad = _checked("distances", anderson_darling, {"error": error, "ideal": ideal},
                  n_resamples=n_resamples, seed=seed_of("distance_ad"))
    out = xr.merge([fits, hist], combine_attrs="override").assign(
        gof_statistic=("distribution", [float(t["statistic"]) for t in tests]),
        gof_p=("distribution", [float(t["p"]) for t in tests]),
        gof_n=("distribution", [int(t["n"]) for t in tests]),
        gof_shape=("distribution", [float(t["shape"]) for t in tests]),
        distance_ad_statistic=float(ad["statistic"]), distance_ad_p=float(ad["p"]),
    )
    if len(subjects) >= 2:
        out["pooled_weibull_ci"] = weibull_intervals(
            distances, subjects, n_boot=n_boot, confidence_level=confidence_level,
            seed=seed_of("weibull_interval"))
    out.attrs.update(fits.attrs, test_samples=f"at most {max_test_samples} distances per set, "
                     "drawn without replacement (seeded)")
    return out
