"""P1's tables as functions of the comparisons (motorloop.pretrain.tables): known answers."""

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from motorloop.errors import InputError
from motorloop.pretrain.tables import (
    across_subject_means,
    dr_table,
    family_table,
    reverse_table,
    table3,
    table4,
)

BOOTSTRAP = {"n_boot": 100, "confidence_level": 0.9, "seed": 0}


def _comparison(model, scores, sessions, family="SR"):
    ds = xr.Dataset({"score": ("session", list(scores)),
                     "subject": ("session", [s[0] for s in sessions])},
                    coords={"session": list(sessions)})
    ds.attrs.update(model=model, family=family)
    return ds


def _pairs(rows):
    return pd.DataFrame(rows, columns=["a", "b", "subject_a", "subject_b", "score"])


def test_the_monkey_row_averages_each_session_over_the_other_monkeys_sessions():
    pairs = _pairs([("C_1", "M_1", "C", "M", 1.0), ("C_1", "M_2", "C", "M", 3.0),
                    ("C_2", "M_1", "C", "M", 5.0), ("C_2", "M_2", "C", "M", 7.0),
                    ("C_1", "C_2", "C", "C", 100.0),  # within a monkey: left out
                    ("M_1", "M_2", "M", "M", 100.0)])
    means = across_subject_means(pairs)
    assert list(means) == ["C", "M"]
    assert means["C"].to_dict() == {"C_1": 2.0, "C_2": 6.0}
    assert means["M"].to_dict() == {"M_1": 3.0, "M_2": 5.0}


def test_the_monkey_row_takes_a_session_on_either_side_of_a_pair():
    pairs = _pairs([("M_1", "C_1", "M", "C", 2.0), ("C_1", "M_2", "C", "M", 4.0)])
    means = across_subject_means(pairs)
    assert means["C"].to_dict() == {"C_1": 3.0}
    assert means["M"].to_dict() == {"M_1": 2.0, "M_2": 4.0}


SESSIONS = ["C_1", "C_2", "M_1", "M_2"]
PAIRS = _pairs([(c, m, "C", "M", 4.0 + i) for i, (c, m) in enumerate(
    [("C_1", "M_1"), ("C_1", "M_2"), ("C_2", "M_1"), ("C_2", "M_2")])])


def test_table3_names_the_file_of_a_row_without_every_session():
    comparisons = {"sr_dense": _comparison("sr_dense", [1, 2, 3, 4], SESSIONS),
                   "co_single": _comparison("co_single", [1, 2], SESSIONS[:2])}
    with pytest.raises(InputError) as err:
        table3(PAIRS, comparisons, ["sr_dense", "co_single"], BOOTSTRAP,
               pairs_file="pairs.nc", model_files=["sr.nc", "co.nc"])
    assert str(err.value) == "co.nc: session: no comparison with every session of monkey M"


def test_table3_needs_two_monkeys():
    within = _pairs([("C_1", "C_2", "C", "C", 1.0)])
    with pytest.raises(InputError, match=r"^pairs\.nc: subject_a: Table 3 needs sessions of "
                                         r"at least two monkeys$"):
        table3(within, {"sr_dense": _comparison("sr_dense", [1, 2], SESSIONS[:2])},
               ["sr_dense"], BOOTSTRAP, pairs_file="pairs.nc", model_files=["sr.nc"])


def test_table3_has_a_block_per_monkey_with_the_monkey_row_first():
    comparisons = {m: _comparison(m, np.arange(4.0) + k, SESSIONS)
                   for k, m in enumerate(["sr_dense", "co_single"])}
    table = table3(PAIRS, comparisons, ["sr_dense", "co_single"], BOOTSTRAP,
                   pairs_file="pairs.nc", model_files=["sr.nc", "co.nc"])
    assert table["monkey"].values.tolist() == ["C", "M"]
    assert table["model"].values.tolist() == ["monkey", "sr_dense", "co_single"]
    # C's Monkey row: C_1 (4 + 5) / 2, C_2 (6 + 7) / 2; sr_dense scores 0 and 1 there
    assert float(table["mean"].sel(monkey="C", model="monkey")) == pytest.approx(5.5)
    assert float(table["delta"].sel(monkey="C", model="sr_dense")) == pytest.approx(0.5 - 5.5)
    assert table["n_sessions"].values.tolist() == [2, 2]
    assert table.attrs["reference_row"] == "monkey"


def test_table4_averages_each_seeds_sessions_and_cuts_rows_to_the_fewest_seeds():
    comparisons = {
        "a0": _comparison("a0", [0.1, 0.3], ["I_1", "I_2"]), "a1": _comparison("a1", [0.4],
                                                                                ["I_1"]),
        "a2": _comparison("a2", [9.0], ["I_1"]),  # a third seed: cut
        "s0": _comparison("s0", [0.5], ["I_1"]), "s1": _comparison("s1", [0.7], ["I_1"])}
    table = table4(comparisons, {"sr_dense": ["a0", "a1", "a2"], "scratch": ["s0", "s1"]},
                   BOOTSTRAP)
    assert int(table["n_seeds"]) == 2
    assert float(table["mean"].sel(row="sr_dense")) == pytest.approx((0.2 + 0.4) / 2)
    assert float(table["mean"].sel(row="scratch")) == pytest.approx(0.6)
    assert float(table["delta"].sel(row="sr_dense")) == pytest.approx(0.3 - 0.6)
    assert float(table["delta"].sel(row="scratch")) == 0.0
    assert table.attrs["reference_row"] == "scratch"


def _by_method(scores: dict, family: dict | None = None):
    """``{method: {model: comparison}}`` from ``{(method, model): scores}`` over SESSIONS."""
    out = {"dsa": {}, "cca": {}}
    for (method, model), values in scores.items():
        out[method][model] = _comparison(model, values, SESSIONS[:len(values)],
                                         (family or {}).get(model, "SR"))
    return out


def test_the_family_table_pools_every_models_sessions_per_family():
    family = {"sr_a": "SR", "sr_b": "SR", "co": "CO"}
    comparisons = _by_method({("dsa", "sr_a"): [1.0, 2.0], ("dsa", "sr_b"): [3.0],
                              ("dsa", "co"): [10.0, 20.0],
                              ("cca", "sr_a"): [5.0, 7.0], ("cca", "co"): [1.0, 2.0, 3.0]},
                             family)
    table = family_table(comparisons)
    assert table["method"].values.tolist() == ["dsa", "cca"]
    dsa, cca = table.sel({"method": "dsa"}), table.sel({"method": "cca"})  # method: a .sel keyword
    assert float(dsa["mean"].sel(family="SR")) == pytest.approx(2.0)
    assert int(dsa["n"].sel(family="SR")) == 3 and int(dsa["n"].sel(family="CO")) == 2
    assert float(cca["mean"].sel(family="CO")) == pytest.approx(2.0)
    assert float(cca["mean"].sel(family="SR")) == pytest.approx(6.0)
    assert 0.0 <= float(dsa["kruskal_p"]) <= 1.0


def test_the_dr_table_holds_each_score_by_model_session_and_method():
    comparisons = _by_method({("dsa", "dr_a"): [0.1, 0.2], ("cca", "dr_a"): [5.0, 6.0],
                              ("dsa", "dr_b"): [0.3, 0.4], ("cca", "dr_b"): [7.0, 8.0]})
    table = dr_table(comparisons)
    assert set(table.dims) == {"model", "session", "method"}
    assert float(table["score"].sel({"model": "dr_b", "session": "C_2", "method": "cca"})) == 8.0
    assert float(table["score"].sel({"model": "dr_a", "session": "C_1", "method": "dsa"})) == 0.1


def test_the_reverse_table_leaves_the_sd_of_a_single_session_empty():
    comparisons = _by_method({("dsa", "co_from_dr_single"): [0.1, 0.3, 0.5],
                              ("cca", "co_from_dr_single"): [4.0, 6.0, 8.0]})
    table = reverse_table(comparisons, {"reverse": ["co_from_dr_single"], "reference": []})
    # SESSIONS[:3]: two of monkey C, one of monkey M
    c = table.sel({"model": "co_from_dr_single", "monkey": "C", "method": "cca"})
    m = table.sel({"model": "co_from_dr_single", "monkey": "M", "method": "dsa"})
    assert float(c["mean"]) == 5.0 and float(c["sd"]) == pytest.approx(np.sqrt(2.0))
    assert float(m["mean"]) == 0.5 and np.isnan(float(m["sd"])) and int(m["n_sessions"]) == 1
    assert str(c["role"].values) == "reverse"
