"""What a µSim controller's training evaluations say beside the controller it kept.

SAC training evaluates the deterministic controller on the training speeds every
``musim.sac.eval_every`` rounds (``eval_mse`` in the training curves). One evaluation swings
widely from the next (the delayed controller's between 16 and 340 cm²), so the kept
controller's number alone does not say how well training went: the tables put the median of
every evaluation and the mean of the last ``k`` beside it, and call a controller one that
*solved the task* when more than half of its last ``k`` evaluations beat the hand held still
at its start (the stage's trivial baseline). The last ``k`` rather than every evaluation: the
early ones come before any learning, and the question is where training ended, which is the
controller that ``keep: last`` keeps.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import xarray as xr

from motorloop.errors import InputError
from motorloop.validation import check_integer

__all__ = ["EVALUATION_COLUMNS", "evaluation_summary", "solved_sentence"]

# the columns evaluation_summary gives, in table order
EVALUATION_COLUMNS = ("kept_round", "eval_mse_kept", "eval_mse_median", "eval_mse_last_k",
                      "eval_last_k", "eval_n", "eval_below_hold_still", "solved")


def evaluation_summary(curves: xr.Dataset, last_k: int, hold_still: float, path) -> dict:
    """The run's deterministic evaluations on the training speeds, beside the kept one.

    Parameters
    ----------
    curves : xarray.Dataset
        Training curves over ``round`` (``eval_mse``, NaN in rounds without an evaluation) with
        the attribute ``kept_round`` (1-based), as :func:`motorloop.train.sac.train` writes them.
    last_k : int
        How many of the last evaluations to summarise (fewer if the run has fewer).
    hold_still : float
        MSE (cm²) of the hand held still at its start on the training speeds.
    path : path
        The curves file, named in errors.

    Returns
    -------
    dict
        :data:`EVALUATION_COLUMNS`: ``kept_round``; ``eval_mse_kept`` (cm², NaN if the kept
        round was not evaluated); ``eval_mse_median`` over every evaluation;
        ``eval_mse_last_k``, the mean of the last ``eval_last_k`` of them; ``eval_n``
        evaluations in all; ``eval_below_hold_still``, the fraction of the last
        ``eval_last_k`` below ``hold_still``; ``solved``, whether that fraction exceeds 1/2.
        Without evaluations (``eval_every: 0``) the evaluation columns are NaN and ``solved``
        is None: nothing says.

    Raises
    ------
    InputError
        Naming ``path``, if the curves lack ``eval_mse`` or ``kept_round``, or the kept round
        is not one of theirs.
    """
    check_integer(last_k, "musim.evaluations.last_k", 1)
    if "eval_mse" not in curves or "round" not in curves["eval_mse"].dims:
        raise InputError(path, "eval_mse", "no evaluation curve over round (written by "
                         "train_musim)")
    n_rounds = curves.sizes["round"]
    try:
        kept = int(curves.attrs["kept_round"])
    except (KeyError, TypeError, ValueError):
        raise InputError(path, "kept_round", "no kept round recorded (written by train_musim)"
                         ) from None
    if not 1 <= kept <= n_rounds:
        raise InputError(path, "kept_round", f"{kept} is not one of the {n_rounds} rounds")
    values = np.asarray(curves["eval_mse"].values, dtype=float)
    evaluated = values[np.isfinite(values)]
    row = {"kept_round": kept, "eval_mse_kept": float(values[kept - 1]),
           "eval_n": int(evaluated.size)}
    if evaluated.size == 0:
        row.update(eval_mse_median=math.nan, eval_mse_last_k=math.nan, eval_last_k=0,
                   eval_below_hold_still=math.nan, solved=None)
    else:
        last = evaluated[-last_k:]
        below = float(np.mean(last < hold_still))
        row.update(eval_mse_median=float(np.median(evaluated)),
                   eval_mse_last_k=float(last.mean()), eval_last_k=int(last.size),
                   eval_below_hold_still=below, solved=bool(below > 0.5))
    return {key: row[key] for key in EVALUATION_COLUMNS}


def solved_sentence(name: str, row: pd.Series | dict, hold_still: float) -> str:
    """One line of reStructuredText: whether controller ``name`` solved the task, and why.

    ``row`` holds :func:`evaluation_summary`'s values.
    """
    if row["solved"] is None or (isinstance(row["solved"], float) and math.isnan(row["solved"])):
        return (f"*{name}*: **not known**: its training made no evaluation "
                f"(musim.sac.eval_every 0).")
    k = int(row["eval_last_k"])
    n_below = int(round(float(row["eval_below_hold_still"]) * k))
    verdict = "yes" if bool(row["solved"]) else "no"
    kept = ("not evaluated" if math.isnan(float(row["eval_mse_kept"]))
            else f"{float(row['eval_mse_kept']):.3g} cm²")
    return (f"*{name}*: **{verdict}**: its MSE on the training speeds was below holding still "
            f"({hold_still:.3g} cm²) in {n_below} of its last {k} evaluations during training "
            f"(median of all {int(row['eval_n'])}: {float(row['eval_mse_median']):.3g} cm²; "
            f"mean of the last {k}: {float(row['eval_mse_last_k']):.3g} cm²; kept: round "
            f"{int(row['kept_round'])}, {kept}).")
