"""The cross-paradigm table (one row per model and recording) and what is read off it: each
family's mean over recordings with a bootstrap CI, and family pairs with Holm's correction."""

from __future__ import annotations

from itertools import combinations

import numpy as np
import pandas as pd
import scipy.stats
import xarray as xr

from motorloop.cross_paradigm.scores import METRICS
from motorloop.stats.bootstrap import bootstrap_mean
from motorloop.stats.rank_tests import holm

COLUMNS = ("recording", "subject", "task", "model", "family", "paper", "task_metric",
           "task_performance", *METRICS)
# rows that are references, not models: drawn as lines, left out of the family pairs
REFERENCE_FAMILIES = ("ceiling", "untrained")


def cross_paradigm_table(rows: list[dict]) -> pd.DataFrame:
    """Rows (dicts with :data:`COLUMNS`) as a table sorted by recording, reference rows first.

    Raises
    ------
    ValueError
        On a missing column, a duplicated (recording, model) or a recording without a ceiling.
    """
    table = pd.DataFrame(rows)
    missing = [c for c in COLUMNS if c not in table]
    if missing:
        raise ValueError(f"cross-paradigm rows: missing column {missing[0]!r}")
    duplicated = table.duplicated(["recording", "model"])
    if duplicated.any():
        row = table[duplicated].iloc[0]
        raise ValueError(f"cross-paradigm rows: {row.model!r} twice on {row.recording!r}")
    ceilings = set(table.loc[table.family == "ceiling", "recording"])
    if set(table.recording) - ceilings:
        raise ValueError(f"cross-paradigm rows: no ceiling for "
                         f"{sorted(set(table.recording) - ceilings)[0]!r}")
    order = {family: i for i, family in enumerate(REFERENCE_FAMILIES)}
    table = table.assign(_order=table.family.map(order).fillna(len(order)))
    table = table.sort_values(["recording", "_order", "family", "model"], kind="stable")
    return table.drop(columns="_order").reset_index(drop=True)[list(COLUMNS)]


def _family_means(table: pd.DataFrame, metric: str) -> pd.DataFrame:
    """Recording x family: the mean of the family's models on the recording (NaN: absent).

    Each untrained network is its own column (named by its model), so that architectures are
    not averaged together."""
    group = table.family.where(table.family != "untrained", table.model)
    return table.assign(group=group).pivot_table(index="recording", columns="group",
                                                 values=metric, aggfunc="mean")


def family_summary(table: pd.DataFrame, *, n_boot: int, confidence_level: float,
                   seed: int) -> pd.DataFrame:
    """Each family's mean over the recordings of a task it was scored on, with a percentile
    bootstrap CI over those recordings (:func:`motorloop.stats.bootstrap.bootstrap_mean`); a
    family on a single recording has no CI (NaN). The ceiling is a family of its own and each
    untrained network is one, named by its model.

    Returns
    -------
    pandas.DataFrame
        Columns ``task``, ``family``, ``metric``, ``n_recordings``, ``mean``, ``ci_low``,
        ``ci_high``.
    """
    out = []
    for task, rows in table.groupby("task", sort=True):
        for metric in METRICS:
            means = _family_means(rows, metric)
            for family in means.columns:
                values = means[family].dropna()
                row = {"task": task, "family": family, "metric": metric,
                       "n_recordings": values.size, "mean": float(values.mean()),
                       "ci_low": np.nan, "ci_high": np.nan}
                if values.size >= 2:
                    ci = bootstrap_mean(xr.DataArray(values.values, dims="recording"),
                                        dim="recording", n_boot=n_boot,
                                        confidence_level=confidence_level, seed=seed)
                    row.update(ci_low=float(ci["ci_low"]), ci_high=float(ci["ci_high"]))
                out.append(row)
    return pd.DataFrame(out)


def family_pairs(table: pd.DataFrame, *, alpha: float) -> pd.DataFrame:
    """Every pair of model families scored on the same recordings of a task (at least 2 in
    common), per metric: the mean paired difference over those recordings and the two-sided
    Wilcoxon signed-rank test (scipy) on the family means per recording, with Holm over the
    pairs of a task and metric. The ceiling and the untrained networks are references, not
    families.

    Returns
    -------
    pandas.DataFrame
        Columns ``task``, ``metric``, ``family_a``, ``family_b``, ``n_recordings``, ``delta``
        (a - b), ``p``, ``p_holm``, ``reject_holm``.
    """
    models = table[~table.family.isin(REFERENCE_FAMILIES)]
    out = []
    for task in sorted(models.task.unique()):
        for metric in METRICS:
            out.extend(_pairs(_family_means(models[models.task == task], metric), alpha,
                              task=task, metric=metric))
    return pd.DataFrame(out, columns=["task", "metric", "family_a", "family_b", "n_recordings",
                                      "delta", "p", "p_holm", "reject_holm"])


def _pairs(means: pd.DataFrame, alpha: float, **labels) -> list[dict]:
    """The Wilcoxon rows of every pair of columns of ``means`` with 2 or more common rows."""
    rows = []
    for a, b in combinations(sorted(means.columns), 2):
        both = means[[a, b]].dropna()
        if len(both) < 2:
            continue
        difference = both[a] - both[b]
        p = (1.0 if np.allclose(difference, 0) else
             float(scipy.stats.wilcoxon(both[a], both[b], alternative="two-sided").pvalue))
        rows.append({**labels, "family_a": a, "family_b": b, "n_recordings": len(both),
                     "delta": float(difference.mean()), "p": p})
    if rows:
        corrected = holm(xr.DataArray([r["p"] for r in rows], dims="pair"), dim="pair",
                         alpha=alpha)
        for row, p_holm, reject in zip(rows, corrected["p_holm"].values,
                                       corrected["reject"].values):
            row.update(p_holm=float(p_holm), reject_holm=bool(reject))
    return rows
