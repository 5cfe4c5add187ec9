"""P1's tables from the model-vs-monkey comparisons (:func:`.similarity.model_vs_sessions`):
Table 3 (CC-AUC on the CO recordings against the monkey's own cross-session baseline), Table 4
(DSA on the RTT recording against the best row), the DSA comparison of the seven model types on
the CO recordings, the family, DR and reverse-transfer tables.

Each takes the comparisons by model name (each a Dataset over ``session`` with ``score`` and
``subject``) and returns the table as a Dataset; the statistics are those of
:mod:`motorloop.stats`. The bootstrap tables carry, beside each raw and Holm p, its Monte-Carlo
standard error ``p_mc_se`` and the flags ``near_alpha`` and ``near_alpha_holm`` of decisions
that another bootstrap seed could flip (``statistics``: the config's ``pretrain.statistics``,
``alpha`` and ``near_alpha_se``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from itertools import combinations

import numpy as np
import pandas as pd
import scipy.stats
import xarray as xr

from motorloop.errors import InputError
from motorloop.stats.bootstrap import (bootstrap_mean, near_alpha, p_mc_se, p_text,
                                       paired_bootstrap, unpaired_bootstrap)
from motorloop.stats.rank_tests import friedman, holm, holm_near_alpha, kruskal_wallis

Comparisons = Mapping[str, xr.Dataset]
# the two similarity measures of the family, DR and reverse-transfer tables, in their order
METHODS = ("dsa", "cca")
_P_ATTR = ("raw two-sided bootstrap p; p_holm over {family}; p = 0 means p < p_min "
           "(p_holm < p_holm_min), as p_text and p_holm_text print it; p_mc_se its Monte-Carlo "
           "standard error; near_alpha (near_alpha_holm): the raw (Holm) decision at alpha "
           "changes within near_alpha_se standard errors")


def across_subject_means(pairs: pd.DataFrame) -> dict[str, pd.Series]:
    """Per subject: each of its sessions' mean score against the other subjects' sessions.

    ``pairs`` has one row per session pair (columns ``a``, ``b``, ``subject_a``, ``subject_b``,
    ``score``), as ``compare_session_pairs`` writes it; this is the cross-monkey alignment of
    the recorded sessions (``tabulate_monkey_alignment``).
    """
    across = pairs[pairs.subject_a != pairs.subject_b]
    means = {}
    for subject in sorted(set(across.subject_a) | set(across.subject_b)):
        mine = across[(across.subject_a == subject) | (across.subject_b == subject)]
        session = np.where(mine.subject_a == subject, mine.a, mine.b)
        means[subject] = mine.groupby(session)["score"].mean()
    return means


def within_subject_means(pairs: pd.DataFrame) -> dict[str, pd.Series]:
    """Per subject: each of its sessions' mean score against its other sessions.

    This is the Monkey row of P1 Table 3, the cross-session baseline within a monkey; the mean
    over a subject's sessions equals the mean over its session pairs.

    Parameters
    ----------
    pairs : pandas.DataFrame
        One row per session pair (columns ``a``, ``b``, ``subject_a``, ``subject_b``,
        ``score``), as ``compare_session_pairs`` writes it; pairs of two subjects are left out.

    Returns
    -------
    dict
        Subject -> the mean score of each of its sessions (index sorted), for every subject
        with at least two sessions.
    """
    within = pairs[pairs.subject_a == pairs.subject_b]
    sides = pd.concat([within[[side, "subject_a", "score"]].rename(columns={side: "session"})
                       for side in ("a", "b")])
    return {str(subject): group.groupby("session")["score"].mean()
            for subject, group in sides.groupby("subject_a")}


def _subjects(pairs: pd.DataFrame) -> list[str]:
    return sorted(set(pairs.subject_a) | set(pairs.subject_b))


def monkey_baseline(pairs: pd.DataFrame, pairs_file) -> dict[str, pd.Series]:
    """:func:`within_subject_means` for every monkey of ``pairs``; one without a second session
    (no within-monkey pair) is an error, not a row left out.

    Raises
    ------
    InputError
        Naming ``pairs_file`` and the first monkey with a single session.
    """
    means = within_subject_means(pairs)
    single = [s for s in _subjects(pairs) if s not in means]
    if single:
        raise InputError(pairs_file, "subject_a",
                         f"monkey {single[0]} has one session: Table 3's baseline (its "
                         "cross-session CC-AUC) needs at least two sessions per monkey")
    return means


def _session_scores(comparisons: Comparisons, models: Sequence[str], sessions: Sequence[str],
                    subject: str, model_files: Sequence) -> xr.DataArray:
    """The scores of ``models`` on ``sessions`` as (model, session); a model without a score
    for one of them is an error naming its file."""
    for name, path in zip(models, model_files, strict=True):
        if not set(sessions) <= set(comparisons[name]["session"].values):
            raise InputError(path, "session", f"no comparison with every session of monkey "
                             f"{subject}")
    return xr.DataArray(
        np.stack([comparisons[m]["score"].sel(session=list(sessions)).values for m in models]),
        dims=("model", "session"), coords={"model": list(models), "session": list(sessions)})


def add_p_columns(table: xr.Dataset, family: Sequence[str], dim: str,
                  statistics: dict) -> xr.Dataset:
    """Holm over the ``family`` entries of ``dim``, and the printed and Monte-Carlo columns.

    Parameters
    ----------
    table : xarray.Dataset
        A bootstrap table with ``p``, ``p_min`` and the attribute ``n_boot``
        (:func:`motorloop.stats.bootstrap.paired_bootstrap`, ``unpaired_bootstrap``).
    family : sequence of str
        The comparisons Holm corrects together (the other entries, e.g. the reference row, get
        a NaN ``p_holm``).
    dim : str
        The dimension of the comparisons.
    statistics : dict
        ``alpha`` (family-wise error rate) and ``near_alpha_se`` (standard errors).

    Returns
    -------
    xarray.Dataset
        ``table`` with ``p_holm``, ``reject_holm``, ``p_holm_min``, ``p_text``, ``p_holm_text``,
        ``p_mc_se``, ``near_alpha`` and ``near_alpha_holm``.
    """
    alpha, width = statistics["alpha"], statistics["near_alpha_se"]
    in_family = {dim: list(family)}
    corrected = holm(table["p"].sel(in_family), dim=dim, alpha=alpha)
    se = p_mc_se(table["p"], table.attrs["n_boot"])
    near = holm_near_alpha(table["p"].sel(in_family), se.sel(in_family), dim=dim, alpha=alpha,
                           width=width)
    table["p_holm"] = corrected["p_holm"].reindex({dim: table[dim]})
    table["reject_holm"] = corrected["reject"].reindex({dim: table[dim]}, fill_value=False)
    # Holm multiplies the smallest raw p by the family size m, so a raw p < p_min leaves an
    # adjusted p < m * p_min: that is the resolution of p_holm
    table["p_holm_min"] = min(1.0, len(family) * float(table["p_min"]))
    table["p_text"] = p_text(table["p"], float(table["p_min"]))
    table["p_holm_text"] = p_text(table["p_holm"], float(table["p_holm_min"]))
    table["p_mc_se"] = se
    table["near_alpha"] = near_alpha(table["p"], se, alpha, width)
    table["near_alpha_holm"] = near.reindex({dim: table[dim]}, fill_value=False)
    table.attrs.update(alpha=alpha, near_alpha_se=width)
    return table


def _add_friedman(table: xr.Dataset, values: xr.DataArray) -> xr.Dataset:
    test = friedman(values, treatment_dim="model", block_dim="session")
    for name in ("chi2", "p_chi2", "f_id", "p_f_id"):
        table[f"friedman_{name}"] = test[name]
    return table


def table3_block(subject: str, values: xr.DataArray, bootstrap: dict,
                 statistics: dict) -> xr.Dataset:
    """Table 3 for one monkey: paired bootstrap against the Monkey row, Holm, Friedman.

    Parameters
    ----------
    subject : str
        The monkey.
    values : xarray.DataArray
        CC-AUC over (``model``, ``session``): the Monkey row (``monkey``, each session's mean
        against the monkey's other sessions, :func:`within_subject_means`) first, then the
        model rows; its sessions are the blocks of the paired tests.
    bootstrap : dict
        Keyword arguments of :func:`motorloop.stats.bootstrap.paired_bootstrap`.
    statistics : dict
        ``alpha`` and ``near_alpha_se`` (:func:`add_p_columns`).

    Returns
    -------
    xarray.Dataset
        Over ``monkey`` (one) and ``model``: the bootstrap summary with ``delta`` to the
        Monkey row and raw ``p``; the columns of :func:`add_p_columns` with Holm over the model
        rows; ``friedman_*`` over all rows; ``n_sessions``.
    """
    table = paired_bootstrap(values, values.sel(model="monkey", drop=True), dim="session",
                             **bootstrap)
    table = add_p_columns(table, list(values.model.values[1:]), "model", statistics)
    table = _add_friedman(table, values)
    table["n_sessions"] = values.sizes["session"]
    return table.drop_vars("session", errors="ignore").expand_dims(monkey=[subject])


def table3(pairs: pd.DataFrame, comparisons: Comparisons, rows: Sequence[str], bootstrap: dict,
           statistics: dict, pairs_file, model_files: Sequence) -> xr.Dataset:
    """Table 3: CCA-AUC model vs monkey per session, bootstrap CIs, Delta to the Monkey row
    (the monkey's cross-session CC-AUC, paired over its sessions) with raw and Holm p,
    Friedman (Iman-Davenport) over all rows.

    Parameters
    ----------
    pairs : pandas.DataFrame
        The recorded sessions' pairs (:func:`within_subject_means`).
    comparisons : mapping
        Model name -> its comparison with the CO sessions.
    rows : sequence of str
        The model rows, after the Monkey row.
    bootstrap : dict
        Keyword arguments of :func:`motorloop.stats.bootstrap.paired_bootstrap`.
    statistics : dict
        ``alpha`` and ``near_alpha_se`` (:func:`add_p_columns`).
    pairs_file, model_files : path-like
        The files of ``pairs`` and of the rows' comparisons (in the order of ``rows``), named by
        errors.

    Raises
    ------
    InputError
        If a monkey has a single session (:func:`monkey_baseline`) or a row has no comparison
        with one of a monkey's sessions.
    """
    blocks = []
    for subject, baseline in monkey_baseline(pairs, pairs_file).items():
        models = _session_scores(comparisons, rows, list(baseline.index), subject, model_files)
        monkey = xr.DataArray(baseline.to_numpy()[None], dims=("model", "session"),
                              coords={"model": ["monkey"], "session": models.session})
        blocks.append(table3_block(subject, xr.concat([monkey, models], dim="model"),
                                   bootstrap, statistics))
    table = xr.concat(blocks, dim="monkey")
    table.attrs.update(score="CC-AUC (CC1..CC10)", reference_row="monkey",
                       baseline="each session's mean CC-AUC against the monkey's other sessions",
                       p=_P_ATTR.format(family="the model rows of each monkey"))
    return table


def dsa_co_tables(comparisons: Comparisons, models: Sequence[str], bootstrap: dict,
                  statistics: dict, model_files: Sequence) -> tuple[xr.Dataset, xr.Dataset]:
    """The DSA comparison of P1's model types on the CO recordings, per monkey.

    Parameters
    ----------
    comparisons : mapping
        Model name -> its DSA comparison with the CO sessions (attribute ``family``).
    models : sequence of str
        The model types, in the order of the table.
    bootstrap : dict
        Keyword arguments of :func:`motorloop.stats.bootstrap.unpaired_bootstrap`.
    statistics : dict
        ``alpha`` and ``near_alpha_se`` (:func:`add_p_columns`).
    model_files : sequence of path-like
        The comparisons' files, in the order of ``models``, named by errors.

    Returns
    -------
    types : xarray.Dataset
        Over ``monkey`` and ``model``: ``mean`` DSA over the monkey's sessions with its
        bootstrap CI, ``family``; per monkey ``friedman_*`` (models as treatments, sessions
        as blocks) and ``n_sessions``.
    pairs : xarray.Dataset
        Over ``monkey`` and ``pair`` (``model_a``, ``model_b``: every pair of model types):
        ``delta = mean(a) - mean(b)`` with its CI and raw ``p`` (unpaired bootstrap, as the
        paper's DSA comparisons), and :func:`add_p_columns` with Holm over all the pairs of
        a monkey.

    Raises
    ------
    InputError
        If a model has no score for one of a monkey's sessions.
    """
    types, pairs = [], []
    for subject in sorted({str(s) for m in models for s in comparisons[m]["subject"].values}):
        sessions = sorted({str(s) for m in models for s, who in
                           zip(comparisons[m]["session"].values, comparisons[m]["subject"].values)
                           if who == subject})
        values = _session_scores(comparisons, models, sessions, subject, model_files)
        summary = _add_friedman(bootstrap_mean(values, dim="session", **bootstrap), values)
        summary = summary.assign_coords(
            family=("model", [comparisons[m].attrs["family"] for m in models]))
        summary["n_sessions"] = len(sessions)
        types.append(summary.expand_dims(monkey=[subject]))
        pairs.append(_dsa_pairs(values, bootstrap, statistics).expand_dims(monkey=[subject]))
    score = "DSA angular score vs each CO session (lower = more similar)"
    types = xr.concat(types, dim="monkey").assign_attrs(score=score)
    pairs = xr.concat(pairs, dim="monkey").assign_attrs(
        score=score, delta="mean DSA of model_a - mean DSA of model_b",
        p=_P_ATTR.format(family="every pair of model types of each monkey"))
    return types, pairs


def _dsa_pairs(values: xr.DataArray, bootstrap: dict, statistics: dict) -> xr.Dataset:
    """Every pair of the model types of ``values`` (model, session): unpaired bootstrap of the
    difference of mean DSA, Holm over all the pairs."""
    a, b = map(list, zip(*combinations(values.model.values.tolist(), 2), strict=True))
    names = [f"{x} vs {y}" for x, y in zip(a, b, strict=True)]

    def side(models):
        return values.sel(model=models).rename(model="pair").assign_coords(pair=names)

    table = unpaired_bootstrap(side(a), side(b), dim="session", **bootstrap)
    table = table.assign_coords(model_a=("pair", a), model_b=("pair", b))
    return add_p_columns(table, names, "pair", statistics)


def _seed_scores(comparisons: Comparisons, names: Sequence[str]) -> np.ndarray:
    # one score per seed: the mean over the recorded sessions of the task (P1: one RTT session)
    return np.array([float(comparisons[n]["score"].mean()) for n in names])


def table4(comparisons: Comparisons, rows: Mapping[str, Sequence[str]], bootstrap: dict,
           statistics: dict) -> xr.Dataset:
    """Table 4: RTT DSA per row (mean over seeds, bootstrap CI), Delta to the best row
    (unpaired) with Holm over the other rows, Kruskal-Wallis across the rows.

    The best row is the one of lowest mean DSA, the paper's reference ("Pairwise Delta vs.
    Best"): it is chosen on the table's own statistic, so its deltas are all positive by
    construction and their p-values test how far each row lies above the best one.

    Parameters
    ----------
    comparisons : mapping
        Model name -> its comparison with the RTT recording.
    rows : mapping
        Row name -> its models, one per seed; rows with more seeds than the others are cut to
        the fewest.
    bootstrap : dict
        Keyword arguments of :func:`motorloop.stats.bootstrap.unpaired_bootstrap`.
    statistics : dict
        ``alpha`` and ``near_alpha_se`` (:func:`add_p_columns`).

    Returns
    -------
    xarray.Dataset
        Over ``row``: the bootstrap summary with ``delta`` to the best row, the columns of
        :func:`add_p_columns`, ``kruskal_h``, ``kruskal_p`` and ``n_seeds``; the attribute
        ``reference_row`` names the best row.
    """
    scores = {row: _seed_scores(comparisons, names) for row, names in rows.items()}
    n_seeds = min(len(v) for v in scores.values())
    values = xr.DataArray(np.stack([scores[r][:n_seeds] for r in rows]), dims=("row", "seed"),
                          coords={"row": list(rows)})
    best = str(values.row.values[int(np.argmin(values.mean("seed").values))])
    table = unpaired_bootstrap(values, values.sel(row=best, drop=True), dim="seed",
                               **bootstrap)
    table = add_p_columns(table, [r for r in rows if r != best], "row", statistics)
    test = kruskal_wallis(scores)
    table["kruskal_h"], table["kruskal_p"] = test["h"], test["p"]
    table["n_seeds"] = n_seeds
    table.attrs.update(score="DSA angular score vs the RTT recording (lower = more similar)",
                       reference_row=best, reference="the row of lowest mean DSA",
                       p=_P_ATTR.format(family="the rows other than the best"))
    return table


def with_training(table: xr.Dataset, dim: str, rows: Mapping[str, Sequence[str]],
                  curves: Mapping[str, xr.Dataset],
                  behaviours: Mapping[str, xr.Dataset]) -> xr.Dataset:
    """``table`` with each row's training budget and task performance beside its similarity.

    Parameters
    ----------
    table : xarray.Dataset
        A table over ``dim``.
    dim : str
        Its row dimension; a row not in ``rows`` (the Monkey row) gets NaN.
    rows : mapping
        Row -> the models it summarises (one, or one per seed).
    curves : mapping
        Model name -> its training curves (:func:`motorloop.train.supervised.train_group`).
    behaviours : mapping
        Model name -> its behaviour on its test sets, with ``test_set`` and ``endpoint_error``
        per condition; the attribute ``own_test_set`` names the test set of its own task.

    Returns
    -------
    xarray.Dataset
        ``table`` with ``batches`` (batches trained), ``trials_per_batch`` (median over them)
        and ``endpoint_error_cm`` (median endpoint error of the row's models on their own
        task's test set, noise-free).

    Raises
    ------
    ValueError
        If the models of one row trained for different budgets.
    """
    columns = {"batches": [], "trials_per_batch": [], "endpoint_error_cm": []}
    for row in table[dim].values:
        names = rows.get(str(row), [])
        if not names:
            for values in columns.values():
                values.append(np.nan)
            continue
        budgets = {(curves[n].sizes["batch"], float(np.median(curves[n]["n_trials"])))
                   for n in names}
        if len(budgets) > 1:
            raise ValueError(f"row {row}: its models {list(names)} trained for different "
                             f"budgets (batches, trials per batch) {sorted(budgets)}")
        (batches, trials), = budgets
        columns["batches"].append(batches)
        columns["trials_per_batch"].append(trials)
        columns["endpoint_error_cm"].append(own_endpoint_error_cm([behaviours[n] for n in names]))
    out = table.assign({name: (dim, values) for name, values in columns.items()})
    out["endpoint_error_cm"].attrs["description"] = (
        "median endpoint error (cm) of the row's models on their own task's test set")
    return out


def own_endpoint_error_cm(behaviours: Sequence[xr.Dataset]) -> float:
    """Median endpoint error (cm) of models on their own task's test set (attribute
    ``own_test_set``), noise-free reaches of :func:`~motorloop.pretrain.evaluation.
    behaviour_on_test_sets`."""
    errors = np.concatenate([
        b["endpoint_error"].values[b["test_set"].values == b.attrs["own_test_set"]]
        for b in behaviours])
    return 100 * float(np.median(errors))


def _family_scores(comparisons: Comparisons) -> dict[str, list[float]]:
    groups: dict[str, list] = {}
    for ds in comparisons.values():
        groups.setdefault(ds.attrs["family"], []).extend(ds["score"].values.tolist())
    return groups


def family_table(comparisons: Mapping[str, Comparisons]) -> xr.Dataset:
    """Model families on the CO recordings: mean DSA and CC-AUC per family over (model, session)
    scores, and Kruskal-Wallis across the families.

    Parameters
    ----------
    comparisons : mapping
        ``dsa`` and ``cca`` -> model name -> its comparison (attribute ``family``).

    Returns
    -------
    xarray.Dataset
        Over ``method`` and ``family``: ``mean``, ``n`` (scores); per method ``kruskal_h``,
        ``kruskal_p``.
    """
    parts = []
    for method in METHODS:
        groups = _family_scores(comparisons[method])
        test = kruskal_wallis(groups)
        parts.append(xr.Dataset(
            {"mean": ("family", [np.mean(groups[f]) for f in test["group"].values]),
             "n": ("family", test["n"].values), "kruskal_h": test["h"],
             "kruskal_p": test["p"]},
            coords={"family": test["group"].values}).expand_dims(method=[method]))
    return xr.concat(parts, dim="method")


def family_pairs(comparisons: Mapping[str, Comparisons], alpha: float) -> xr.Dataset:
    """Every pair of model families on the CO recordings, per method: the difference of their
    mean scores and the two-sided Mann-Whitney U test (scipy) on their (model, session) scores,
    the pairwise test that goes with Kruskal-Wallis, with Holm over the pairs of a method.

    Parameters
    ----------
    comparisons : mapping
        ``dsa`` and ``cca`` -> model name -> its comparison (attribute ``family``).
    alpha : float
        Holm's family-wise error rate.

    Returns
    -------
    xarray.Dataset
        Over ``method`` and ``pair`` (``family_a``, ``family_b``): ``delta`` (mean a - mean b),
        ``u``, ``p`` and ``p_holm``, ``reject_holm``.
    """
    parts = []
    for method in METHODS:
        groups = _family_scores(comparisons[method])
        pairs = list(combinations(sorted(groups), 2))
        tests = [scipy.stats.mannwhitneyu(groups[a], groups[b], alternative="two-sided")
                 for a, b in pairs]
        names = [f"{a}-{b}" for a, b in pairs]
        p = xr.DataArray([t.pvalue for t in tests], dims="pair", coords={"pair": names})
        corrected = holm(p, dim="pair", alpha=alpha)
        parts.append(xr.Dataset(
            {"family_a": ("pair", [a for a, _ in pairs]),
             "family_b": ("pair", [b for _, b in pairs]),
             "delta": ("pair", [np.mean(groups[a]) - np.mean(groups[b]) for a, b in pairs]),
             "u": ("pair", [t.statistic for t in tests]), "p": p,
             "p_holm": corrected["p_holm"], "reject_holm": corrected["reject"]},
            coords={"pair": names}).expand_dims(method=[method]))
    table = xr.concat(parts, dim="method")
    table.attrs.update(test="two-sided Mann-Whitney U (scipy.stats.mannwhitneyu) on the "
                            "(model, session) scores of two families", alpha=alpha,
                       p_holm="Holm over the family pairs of each method")
    return table


def dr_table(comparisons: Mapping[str, Comparisons]) -> xr.Dataset:
    """DR models against the DR recording: DSA score and CC-AUC per model and session.

    Parameters
    ----------
    comparisons : mapping
        ``dsa`` and ``cca`` -> model name -> its comparison.

    Returns
    -------
    xarray.Dataset
        ``score`` over ``model``, ``session`` and ``method``.
    """
    rows = []
    for method in METHODS:
        for name, ds in comparisons[method].items():
            for session in ds["session"].values:
                rows.append({"model": name, "session": str(session), "method": method,
                             "score": float(ds["score"].sel(session=session))})
    return xr.Dataset.from_dataframe(pd.DataFrame(rows).set_index(["model", "session", "method"]))


def reverse_table(comparisons: Mapping[str, Comparisons],
                  models: Mapping[str, Sequence[str]]) -> xr.Dataset:
    """Reverse transfer on the CO recordings (P1 §3.4): DSA score and CC-AUC of the DR RNNs
    tuned on centre-out and of the SR references, averaged over each monkey's sessions.

    Parameters
    ----------
    comparisons : mapping
        ``dsa`` and ``cca`` -> model name -> its comparison.
    models : mapping
        Role (``reverse``, ``reference``) -> its models.

    Returns
    -------
    xarray.Dataset
        Over ``model``, ``monkey`` and ``method``: ``role``, ``mean``, ``sd`` (NaN for one
        session) and ``n_sessions``.
    """
    roles = {name: role for role, names in models.items() for name in names}
    rows = []
    for method in METHODS:
        for name, ds in comparisons[method].items():
            for subject in sorted(set(ds["subject"].values.tolist())):
                scores = ds["score"].values[ds["subject"].values == subject]
                rows.append({"model": name, "monkey": subject, "method": method,
                             "role": roles[name], "mean": float(np.mean(scores)),
                             "sd": float(np.std(scores, ddof=1)) if scores.size > 1 else np.nan,
                             "n_sessions": int(scores.size)})
    return xr.Dataset.from_dataframe(pd.DataFrame(rows).set_index(["model", "monkey", "method"]))


def activity_table(activities: Mapping[str, xr.Dataset], options: Mapping,
                   n_pcs: int) -> xr.Dataset:
    """Activity statistics of every model and every recorded session (issue 22): does a
    model's activity look like the brain's before its CCA or DSA score is read?

    Parameters
    ----------
    activities : mapping
        Source (the file, named by errors) -> an activity artifact: a model's
        (``simulate_activity``: attributes ``model``, ``family``, ``task``; ``unit_mean``) or a
        recorded session's (``preprocess_session``: attributes ``session``, ``subject``,
        ``task``).
    options : mapping
        ``pretrain.activity_stats``: ``silent_relative_sd``, ``saturation_level``,
        ``saturated_time_fraction`` (:func:`motorloop.analysis.activity_stats.activity_stats`).
    n_pcs : int
        PCA spectrum columns ``pc1_variance`` ... (the CCA's PCs); NaN past a dataset's units.

    Returns
    -------
    xarray.Dataset
        Over ``source`` (model or session name): ``kind`` (model or session), ``task``,
        ``group`` (a model's family, a session's subject), ``roughness``, ``top3_variance``,
        ``pc<k>_variance``, ``min``, ``max``, ``dynamic_range``, ``median_unit_range``,
        ``silent_fraction``, ``saturated_fraction`` (NaN for recordings), ``n_units``.

    Raises
    ------
    InputError
        Naming the source whose activity cannot be summarised, or a name given twice.
    """
    from motorloop.analysis.activity_stats import activity_stats

    rows = {}
    for source, ds in activities.items():
        is_model = ds.attrs.get("subject") == "model"
        name = ds.attrs.get("model" if is_model else "session")
        if not name:
            raise InputError(source, "attrs", "no 'model' or 'session' attribute")
        if name in rows:
            raise InputError(source, "attrs", f"{name!r} appears twice")
        try:
            stats = activity_stats(ds["rates"], ds["unit_mean"] if "unit_mean" in ds else None,
                                   silent_relative_sd=options["silent_relative_sd"],
                                   saturation_level=options["saturation_level"],
                                   saturated_time_fraction=options["saturated_time_fraction"])
        except ValueError as exc:
            raise InputError(source, "rates", str(exc)) from exc
        spectrum = stats["explained_variance_ratio"].values
        row = {"kind": "model" if is_model else "session", "task": ds.attrs.get("task", ""),
               "group": ds.attrs.get("family" if is_model else "subject", "")}
        row.update({k: stats[k].item() for k in stats.data_vars if k != "explained_variance_ratio"})
        row.update({f"pc{k + 1}_variance": float(spectrum[k]) if k < spectrum.size else np.nan
                    for k in range(n_pcs)})
        rows[name] = row
    table = pd.DataFrame.from_dict(rows, orient="index")
    table.index.name = "source"
    return xr.Dataset.from_dataframe(table)
