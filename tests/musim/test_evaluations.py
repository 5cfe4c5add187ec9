"""The training evaluations reported beside the kept µSim controller: the kept one, the median,
the last k, and whether the controller solved the task (more than half of the last k below
holding still)."""

import math

import numpy as np
import pytest
import xarray as xr

from motorloop.errors import InputError
from motorloop.musim.evaluations import EVALUATION_COLUMNS, evaluation_summary, solved_sentence

NAN = math.nan


def _curves(eval_mse, kept_round):
    """Training curves as train() writes them: NaN in the rounds without an evaluation."""
    ds = xr.Dataset({"eval_mse": ("round", np.asarray(eval_mse, dtype=float))},
                    coords={"round": np.arange(len(eval_mse))})
    if kept_round is not None:
        ds.attrs["kept_round"] = kept_round
    return ds


# evaluations every 2 rounds: 40, 10, 30, 20, 5 at rounds 2, 4, 6, 8, 10
EVERY_OTHER = [NAN, 40.0, NAN, 10.0, NAN, 30.0, NAN, 20.0, NAN, 5.0]


def test_the_summary_gives_the_kept_evaluation_the_median_and_the_last_k():
    summary = evaluation_summary(_curves(EVERY_OTHER, 10), 3, 25.0, "c.nc")
    assert list(summary) == list(EVALUATION_COLUMNS)  # the tables' column order
    assert summary["kept_round"] == 10 and summary["eval_mse_kept"] == 5.0
    assert summary["eval_n"] == 5
    assert summary["eval_mse_median"] == 20.0                   # of 40, 10, 30, 20, 5
    assert summary["eval_last_k"] == 3
    assert summary["eval_mse_last_k"] == pytest.approx(55 / 3)  # 30, 20, 5
    assert summary["eval_below_hold_still"] == pytest.approx(2 / 3)
    assert summary["solved"] is True


def test_a_controller_kept_at_its_best_evaluation_is_still_judged_on_the_last_ones():
    # the best evaluation (10 at round 4) is kept, but the last 3 are mostly above holding still
    summary = evaluation_summary(_curves(EVERY_OTHER, 4), 3, 22.0, "c.nc")
    assert summary["eval_mse_kept"] == 10.0
    assert summary["eval_below_hold_still"] == pytest.approx(2 / 3)  # 20 and 5 of 30, 20, 5
    summary = evaluation_summary(_curves(EVERY_OTHER, 4), 3, 15.0, "c.nc")
    assert summary["eval_below_hold_still"] == pytest.approx(1 / 3)  # only 5
    assert summary["solved"] is False


def test_half_below_holding_still_is_not_most():
    summary = evaluation_summary(_curves(EVERY_OTHER, 10), 2, 10.0, "c.nc")  # 20, 5
    assert summary["eval_below_hold_still"] == 0.5 and summary["solved"] is False


def test_fewer_evaluations_than_k_summarise_all_of_them():
    summary = evaluation_summary(_curves(EVERY_OTHER, 10), 8, 25.0, "c.nc")
    assert summary["eval_last_k"] == 5
    assert summary["eval_mse_last_k"] == pytest.approx(21.0)
    assert summary["eval_below_hold_still"] == pytest.approx(3 / 5)


def test_a_kept_round_without_an_evaluation_is_nan_and_a_run_without_any_says_nothing():
    assert math.isnan(evaluation_summary(_curves(EVERY_OTHER, 9), 3, 25.0, "c.nc")
                      ["eval_mse_kept"])
    summary = evaluation_summary(_curves([NAN] * 4, 4), 3, 25.0, "c.nc")
    assert summary["eval_n"] == 0 and summary["solved"] is None
    assert all(math.isnan(summary[k]) for k in ("eval_mse_median", "eval_mse_last_k",
                                                 "eval_below_hold_still"))


@pytest.mark.parametrize("curves, field, message", [
    (_curves(EVERY_OTHER, None), "kept_round", "no kept round recorded"),
    (_curves(EVERY_OTHER, 11), "kept_round", "11 is not one of the 10 rounds"),
    (_curves(EVERY_OTHER, 0), "kept_round", "0 is not one of the 10 rounds"),
    (xr.Dataset({"wall_s": ("round", [1.0])}, attrs={"kept_round": 1}), "eval_mse",
     "no evaluation curve"),
])
def test_curves_without_what_the_summary_needs_name_the_file_and_field(curves, field, message):
    with pytest.raises(InputError, match=rf"^m_curves.nc: {field}: {message}"):
        evaluation_summary(curves, 3, 25.0, "m_curves.nc")


def test_the_sentence_says_yes_or_no_with_the_counts_it_was_decided_on():
    solved = solved_sentence("musim", evaluation_summary(_curves(EVERY_OTHER, 10), 3, 25.0,
                                                         "c.nc"), 25.0)
    assert solved.startswith("*musim*: **yes**: ")
    assert "below holding still (25 cm²) in 2 of its last 3 evaluations" in solved
    assert "median of all 5: 20 cm²" in solved and "kept: round 10, 5 cm²" in solved
    failed = solved_sentence("musim_delay", evaluation_summary(_curves(EVERY_OTHER, 4), 3, 4.0,
                                                               "c.nc"), 4.0)
    assert failed.startswith("*musim_delay*: **no**: ") and "in 0 of its last 3" in failed
    unknown = solved_sentence("x", evaluation_summary(_curves([NAN] * 3, 3), 3, 4.0, "c.nc"),
                              4.0)
    assert "**not known**" in unknown
