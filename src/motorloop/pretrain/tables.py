"""P1's tables from the model-vs-monkey comparisons (:func:`.similarity.model_vs_sessions`):
Table 3 (CC-AUC on the CO recordings against the Monkey row), Table 4 (DSA on the RTT recording
against scratch), the family, DR and reverse-transfer tables.

Each takes the comparisons by model name (each a Dataset over ``session`` with ``score`` and
``subject``) and returns the table as a Dataset; the statistics are those of
:mod:`motorloop.stats`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
import xarray as xr

from motorloop.errors import InputError
from motorloop.stats.bootstrap import p_text, paired_bootstrap, unpaired_bootstrap
from motorloop.stats.rank_tests import friedman, holm, kruskal_wallis

Comparisons = Mapping[str, xr.Dataset]
# the two similarity measures of the family, DR and reverse-transfer tables, in their order
METHODS = ("dsa", "cca")


def across_subject_means(pairs: pd.DataFrame) -> dict[str, pd.Series]:
    """Per subject: each of its sessions' mean score against the other subjects' sessions.

    ``pairs`` has one row per session pair (columns ``a``, ``b``, ``subject_a``, ``subject_b``,
    ``score``), as ``compare_session_pairs`` writes it; this is the Monkey row of P1 Table 3.
    """
    across = pairs[pairs.subject_a != pairs.subject_b]
    means = {}
    for subject in sorted(set(across.subject_a) | set(across.subject_b)):
        mine = across[(across.subject_a == subject) | (across.subject_b == subject)]
        session = np.where(mine.subject_a == subject, mine.a, mine.b)
        means[subject] = mine.groupby(session)["score"].mean()
    return means


def table3_block(subject: str, sessions: Sequence[str], monkey_row: pd.Series,
                 comparisons: Comparisons, rows: Sequence[str], bootstrap: dict) -> xr.Dataset:
    """Table 3 for one monkey: paired bootstrap against the Monkey row, Holm, Friedman.

    Parameters
    ----------
    subject : str
        The monkey.
    sessions : sequence of str
        Its sessions, the blocks of the paired tests.
    monkey_row : pandas.Series
        The Monkey row's score per session (:func:`across_subject_means`).
    comparisons : mapping
        Model name -> its comparison, with a score for each of ``sessions``.
    rows : sequence of str
        The model rows, after the Monkey row.
    bootstrap : dict
        Keyword arguments of :func:`motorloop.stats.bootstrap.paired_bootstrap`.

    Returns
    -------
    xarray.Dataset
        Over ``monkey`` (one) and ``model`` (``monkey``, then ``rows``): the bootstrap summary
        with ``delta`` to the Monkey row and raw ``p``; ``p_holm`` and ``reject_holm`` over the
        model rows, ``p_holm_min``, ``p_text``, ``p_holm_text``; ``friedman_*`` over all rows;
        ``n_sessions``.
    """
    values = xr.DataArray(
        np.stack([monkey_row.loc[sessions].to_numpy()]
                 + [comparisons[m]["score"].sel(session=sessions).values for m in rows]),
        dims=("model", "session"), coords={"model": ["monkey", *rows], "session": sessions})
    table = paired_bootstrap(values, values.sel(model="monkey", drop=True), dim="session",
                             **bootstrap)
    corrected = holm(table["p"].sel(model=list(rows)), dim="model")
    table["p_holm"] = corrected["p_holm"].reindex(model=table.model)
    table["reject_holm"] = corrected["reject"].reindex(model=table.model, fill_value=False)
    # Holm multiplies the smallest raw p by the number of rows m, so a raw p < p_min leaves an
    # adjusted p < m * p_min: that is the resolution of p_holm
    table["p_holm_min"] = min(1.0, len(rows) * float(table["p_min"]))
    table["p_text"] = p_text(table["p"], float(table["p_min"]))
    table["p_holm_text"] = p_text(table["p_holm"], float(table["p_holm_min"]))
    test = friedman(values, treatment_dim="model", block_dim="session")
    for name in ("chi2", "p_chi2", "f_id", "p_f_id"):
        table[f"friedman_{name}"] = test[name]
    table["n_sessions"] = len(sessions)
    return table.drop_vars("session", errors="ignore").expand_dims(monkey=[subject])


def table3(pairs: pd.DataFrame, comparisons: Comparisons, rows: Sequence[str], bootstrap: dict,
           pairs_file, model_files: Sequence) -> xr.Dataset:
    """Table 3: CCA-AUC model vs monkey per session, bootstrap CIs, Delta to the Monkey row
    (paired over sessions) with raw and Holm p, Friedman (Iman-Davenport) over all rows.

    Parameters
    ----------
    pairs : pandas.DataFrame
        The monkeys' session pairs (:func:`across_subject_means`).
    comparisons : mapping
        Model name -> its comparison with the CO sessions.
    rows : sequence of str
        The model rows, after the Monkey row.
    bootstrap : dict
        Keyword arguments of :func:`motorloop.stats.bootstrap.paired_bootstrap`.
    pairs_file, model_files : path-like
        The files of ``pairs`` and of the rows' comparisons (in the order of ``rows``), named by
        errors.

    Raises
    ------
    InputError
        If a row has no comparison with one of a monkey's sessions, or there are fewer than two
        monkeys.
    """
    blocks = []
    for subject, monkey_row in across_subject_means(pairs).items():
        sessions = sorted(monkey_row.index)
        missing = [m for m in rows
                   if not set(sessions) <= set(comparisons[m]["session"].values)]
        if missing:
            raise InputError(model_files[list(rows).index(missing[0])], "session",
                             f"no comparison with every session of monkey {subject}")
        blocks.append(table3_block(subject, sessions, monkey_row, comparisons, rows, bootstrap))
    if not blocks:
        raise InputError(pairs_file, "subject_a", "Table 3 needs sessions of at least two "
                         "monkeys")
    table = xr.concat(blocks, dim="monkey")
    table.attrs.update(score="CC-AUC (CC1..CC10)", reference_row="monkey",
                       p="raw two-sided paired bootstrap p; p_holm over the model rows; "
                       "p = 0 means p < p_min (p_holm < p_holm_min), as p_text and p_holm_text "
                       "print it")
    return table


def _seed_scores(comparisons: Comparisons, names: Sequence[str]) -> np.ndarray:
    # one score per seed: the mean over the recorded sessions of the task (P1: one RTT session)
    return np.array([float(comparisons[n]["score"].mean()) for n in names])


def table4(comparisons: Comparisons, rows: Mapping[str, Sequence[str]],
           bootstrap: dict) -> xr.Dataset:
    """Table 4: RTT DSA per row (mean over seeds, bootstrap CI), Delta to scratch (unpaired),
    Kruskal-Wallis across the rows.

    Parameters
    ----------
    comparisons : mapping
        Model name -> its comparison with the RTT recording.
    rows : mapping
        Row name (one of them ``scratch``, the reference) -> its models, one per seed; rows
        with more seeds than the others are cut to the fewest.
    bootstrap : dict
        Keyword arguments of :func:`motorloop.stats.bootstrap.unpaired_bootstrap`.
    """
    scores = {row: _seed_scores(comparisons, names) for row, names in rows.items()}
    n_seeds = min(len(v) for v in scores.values())
    values = xr.DataArray(np.stack([scores[r][:n_seeds] for r in rows]), dims=("row", "seed"),
                          coords={"row": list(rows)})
    table = unpaired_bootstrap(values, values.sel(row="scratch", drop=True), dim="seed",
                               **bootstrap)
    test = kruskal_wallis(scores)
    table["p_text"] = p_text(table["p"], float(table["p_min"]))
    table["kruskal_h"], table["kruskal_p"] = test["h"], test["p"]
    table["n_seeds"] = n_seeds
    table.attrs.update(score="DSA angular score vs the RTT recording (lower = more similar)",
                       reference_row="scratch",
                       p="two-sided unpaired bootstrap p; p = 0 means p < p_min, as p_text "
                       "prints it")
    return table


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
        groups: dict[str, list] = {}
        for ds in comparisons[method].values():
            groups.setdefault(ds.attrs["family"], []).extend(ds["score"].values.tolist())
        test = kruskal_wallis(groups)
        parts.append(xr.Dataset(
            {"mean": ("family", [np.mean(groups[f]) for f in test["group"].values]),
             "n": ("family", test["n"].values), "kruskal_h": test["h"],
             "kruskal_p": test["p"]},
            coords={"family": test["group"].values}).expand_dims(method=[method]))
    return xr.concat(parts, dim="method")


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
