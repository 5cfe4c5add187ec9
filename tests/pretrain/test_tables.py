"""P1's tables as functions of the comparisons (motorloop.pretrain.tables): known answers,
scipy and statsmodels as references, and one table computed by hand."""

from itertools import combinations, product

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from scipy import stats
from statsmodels.stats.multitest import multipletests

from motorloop.errors import InputError
from motorloop.pretrain.tables import (
    across_subject_means,
    dr_table,
    dsa_co_tables,
    family_table,
    reverse_table,
    table3,
    table4,
    within_subject_means,
)

BOOTSTRAP = {"n_boot": 100, "confidence_level": 0.9, "seed": 0}
STATISTICS = {"alpha": 0.05, "near_alpha_se": 2.0}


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


def test_the_baseline_averages_each_session_over_the_same_monkeys_other_sessions():
    pairs = _pairs([("C_1", "C_2", "C", "C", 1.0), ("C_1", "C_3", "C", "C", 3.0),
                    ("C_2", "C_3", "C", "C", 5.0), ("M_2", "M_1", "M", "M", 4.0),
                    ("C_1", "M_1", "C", "M", 100.0)])  # across monkeys: left out
    means = within_subject_means(pairs)
    assert list(means) == ["C", "M"]
    assert means["C"].to_dict() == {"C_1": 2.0, "C_2": 3.0, "C_3": 4.0}
    assert means["M"].to_dict() == {"M_1": 4.0, "M_2": 4.0}
    # the mean over sessions is the mean over the pairs
    assert means["C"].mean() == pytest.approx(3.0)


# monkeys C and M, three sessions each: every within-monkey pair, and cross pairs (left out)
SESSIONS = ["C_1", "C_2", "C_3", "M_1", "M_2", "M_3"]
WITHIN = {("C_1", "C_2"): 7.0, ("C_1", "C_3"): 7.4, ("C_2", "C_3"): 7.8,
          ("M_1", "M_2"): 7.1, ("M_1", "M_3"): 7.3, ("M_2", "M_3"): 7.5}
BASELINE = {"C_1": 7.2, "C_2": 7.4, "C_3": 7.6, "M_1": 7.2, "M_2": 7.3, "M_3": 7.4}
PAIRS = _pairs([(a, b, a[0], b[0], v) for (a, b), v in WITHIN.items()]
               + [(c, m, "C", "M", 5.0) for c in SESSIONS[:3] for m in SESSIONS[3:]])


def _table3(comparisons, rows, bootstrap=BOOTSTRAP, pairs=PAIRS):
    return table3(pairs, comparisons, rows, bootstrap, STATISTICS, pairs_file="pairs.nc",
                  model_files=[f"{m}.nc" for m in rows])


def test_table3_names_the_file_of_a_row_without_every_session():
    comparisons = {"sr_dense": _comparison("sr_dense", np.arange(6.0), SESSIONS),
                   "co_single": _comparison("co_single", [1, 2, 3], SESSIONS[:3])}
    with pytest.raises(InputError) as err:
        _table3(comparisons, ["sr_dense", "co_single"])
    assert str(err.value) == "co_single.nc: session: no comparison with every session of monkey M"


def test_table3_refuses_a_monkey_with_one_session():
    pairs = _pairs([("C_1", "C_2", "C", "C", 7.0), ("C_1", "M_1", "C", "M", 5.0)])
    with pytest.raises(InputError, match=r"^pairs\.nc: subject_a: monkey M has one session: "
                                         r"Table 3's baseline .* at least two sessions"):
        _table3({"sr_dense": _comparison("sr_dense", [1, 2, 3], ["C_1", "C_2", "M_1"])},
                ["sr_dense"], pairs=pairs)


def test_table3_compares_each_model_with_its_monkeys_own_baseline():
    # constructed per-session values: each model is the baseline plus a known offset
    offsets = {"sr_dense": 0.3, "co_single": -1.0}
    comparisons = {m: _comparison(m, [BASELINE[s] + d for s in SESSIONS], SESSIONS)
                   for m, d in offsets.items()}
    table = _table3(comparisons, list(offsets))
    assert table["monkey"].values.tolist() == ["C", "M"]
    assert table["model"].values.tolist() == ["monkey", "sr_dense", "co_single"]
    assert table["mean"].sel(model="monkey").values.tolist() == pytest.approx([7.4, 7.3])
    for model, offset in offsets.items():
        assert table["delta"].sel(model=model).values.tolist() == pytest.approx([offset] * 2)
        assert table["mean"].sel(model=model).values.tolist() == pytest.approx(
            [7.4 + offset, 7.3 + offset])
    assert table["n_sessions"].values.tolist() == [3, 3]
    assert table.attrs["reference_row"] == "monkey"


def _noisy_comparisons(seed=3):
    rng = np.random.default_rng(seed)
    rows = ["sr_dense", "sr_sparse", "co_multi", "co_single"]
    return rows, {m: _comparison(m, [BASELINE[s] + 0.1 * k + rng.normal(0, 0.3)
                                     for s in SESSIONS], SESSIONS)
                  for k, m in enumerate(rows)}


def test_table3_friedman_and_holm_equal_scipy_and_statsmodels():
    rows, comparisons = _noisy_comparisons()
    table = _table3(comparisons, rows)
    for monkey in ("C", "M"):
        mine = [s for s in SESSIONS if s[0] == monkey]
        block = [[BASELINE[s] for s in mine]] + [
            comparisons[m]["score"].sel(session=mine).values for m in rows]
        reference = stats.friedmanchisquare(*block)
        row = table.sel(monkey=monkey)
        assert float(row["friedman_chi2"]) == pytest.approx(reference.statistic)
        assert float(row["friedman_p_chi2"]) == pytest.approx(reference.pvalue)
        reject, adjusted, _, _ = multipletests(row["p"].sel(model=rows).values, alpha=0.05,
                                               method="holm")
        np.testing.assert_allclose(row["p_holm"].sel(model=rows), adjusted)
        np.testing.assert_array_equal(row["reject_holm"].sel(model=rows), reject)
        assert np.isnan(float(row["p_holm"].sel(model="monkey")))


def _exact_bootstrap(x):
    """Every resample of three sessions, equally likely: the exact bootstrap means."""
    return np.array([np.mean(x[list(idx)]) for idx in product(range(len(x)), repeat=len(x))])


def _hand_friedman(block):
    """Friedman chi2 from the rank sums (no ties) and the Iman-Davenport F."""
    k, n = block.shape
    ranks = np.argsort(np.argsort(block, axis=0), axis=0) + 1.0
    chi2 = 12 / (n * k * (k + 1)) * np.sum(ranks.sum(axis=1) ** 2) - 3 * n * (k + 1)
    return chi2, (n - 1) * chi2 / (n * (k - 1) - chi2)


def _hand_holm(p):
    order = np.argsort(p)
    adjusted = np.minimum(1, np.maximum.accumulate(p[order] * (len(p) - np.arange(len(p)))))
    return adjusted[np.argsort(order)]


def test_table3_end_to_end_equals_a_table_computed_by_hand():
    # per-session AUCs of monkey C (the baseline 7.2, 7.4, 7.6 from WITHIN) and M
    auc = {"sr_dense": [7.5, 7.3, 7.9, 7.0, 7.5, 7.6], "sr_sparse": [7.0, 7.6, 7.1, 6.9, 7.0, 7.8],
           "co_single": [6.1, 6.5, 6.2, 5.9, 6.0, 6.3]}
    rows = list(auc)
    n_boot = 20_000
    table = _table3({m: _comparison(m, v, SESSIONS) for m, v in auc.items()}, rows,
                    bootstrap={"n_boot": n_boot, "confidence_level": 0.95, "seed": 0})
    for monkey, cut in (("C", slice(0, 3)), ("M", slice(3, 6))):
        base = np.array([BASELINE[s] for s in SESSIONS[cut]])
        block = np.stack([base] + [np.array(auc[m])[cut] for m in rows])
        row = table.sel(monkey=monkey)
        np.testing.assert_allclose(row["mean"], block.mean(axis=1))
        diff = block - base
        np.testing.assert_allclose(row["delta"], diff.mean(axis=1), atol=1e-12)
        # three sessions: each extreme resample (one session drawn thrice) has chance 1/27,
        # above 2.5 %, so the 95 % percentile interval runs from the least to the largest value
        np.testing.assert_allclose(row["ci_low"], block.min(axis=1))
        np.testing.assert_allclose(row["ci_high"], block.max(axis=1))
        np.testing.assert_allclose(row["delta_ci_low"][1:], diff.min(axis=1)[1:])
        np.testing.assert_allclose(row["delta_ci_high"][1:], diff.max(axis=1)[1:])
        for k, model in enumerate(rows, start=1):
            boot = _exact_bootstrap(diff[k])
            exact = min(1.0, 2 * np.mean(boot * np.sign(diff[k].mean()) <= 0))
            p, se = float(row["p"].sel(model=model)), float(row["p_mc_se"].sel(model=model))
            assert se == pytest.approx(np.sqrt(max(p, 2 / n_boot) * (2 - max(p, 2 / n_boot))
                                               / n_boot))
            assert abs(p - exact) <= 4 * se
        p = row["p"].sel(model=rows).values
        np.testing.assert_allclose(row["p_holm"].sel(model=rows), _hand_holm(p))
        chi2, f = _hand_friedman(block)
        assert float(row["friedman_chi2"]) == pytest.approx(chi2)
        assert float(row["friedman_f_id"]) == pytest.approx(f)
        assert float(row["friedman_p_chi2"]) == pytest.approx(stats.chi2.sf(chi2, 3))
        assert float(row["friedman_p_f_id"]) == pytest.approx(stats.f.sf(f, 3, 6))
        np.testing.assert_array_equal(row["near_alpha"],
                                      np.abs(row["p"] - 0.05) < 2 * row["p_mc_se"])


def test_table4_averages_each_seeds_sessions_and_cuts_rows_to_the_fewest_seeds():
    comparisons = {
        "a0": _comparison("a0", [0.1, 0.3], ["I_1", "I_2"]), "a1": _comparison("a1", [0.4],
                                                                                ["I_1"]),
        "a2": _comparison("a2", [9.0], ["I_1"]),  # a third seed: cut
        "s0": _comparison("s0", [0.5], ["I_1"]), "s1": _comparison("s1", [0.7], ["I_1"])}
    table = table4(comparisons, {"sr_dense": ["a0", "a1", "a2"], "scratch": ["s0", "s1"]},
                   BOOTSTRAP, STATISTICS)
    assert int(table["n_seeds"]) == 2
    assert float(table["mean"].sel(row="sr_dense")) == pytest.approx((0.2 + 0.4) / 2)
    assert float(table["mean"].sel(row="scratch")) == pytest.approx(0.6)
    # the best (lowest DSA) row is the reference
    assert table.attrs["reference_row"] == "sr_dense"
    assert float(table["delta"].sel(row="scratch")) == pytest.approx(0.6 - 0.3)
    assert float(table["delta"].sel(row="sr_dense")) == 0.0


def _seeded(rows: dict[str, list[float]]):
    comparisons, names = {}, {}
    for row, scores in rows.items():
        names[row] = [f"{row}_s{k}" for k in range(len(scores))]
        comparisons.update({n: _comparison(n, [v], ["I_1"]) for n, v in zip(names[row], scores)})
    return comparisons, names


def test_table4_measures_every_row_from_the_best_with_holm_over_the_others():
    rng = np.random.default_rng(0)
    means = {"sr_dense": 0.058, "sr_moderate": 0.055, "sr_sparse": 0.071, "scratch": 0.101}
    comparisons, names = _seeded({r: list(m + rng.normal(0, 0.004, 6)) for r, m in means.items()})
    table = table4(comparisons, names, {"n_boot": 2000, "confidence_level": 0.95, "seed": 0},
                   STATISTICS)
    seeds = {r: [float(comparisons[n]["score"][0]) for n in names[r]] for r in names}
    best = min(seeds, key=lambda r: np.mean(seeds[r]))
    assert table.attrs["reference_row"] == best == "sr_moderate"
    others = [r for r in names if r != best]
    for row in others:
        assert float(table["delta"].sel(row=row)) == pytest.approx(
            np.mean(seeds[row]) - np.mean(seeds[best]))
    reject, adjusted, _, _ = multipletests(table["p"].sel(row=others).values, method="holm")
    np.testing.assert_allclose(table["p_holm"].sel(row=others), adjusted)
    np.testing.assert_array_equal(table["reject_holm"].sel(row=others), reject)
    assert np.isnan(float(table["p_holm"].sel(row=best)))
    reference = stats.kruskal(*seeds.values())
    assert float(table["kruskal_h"]) == pytest.approx(reference.statistic)
    assert {"p_mc_se", "near_alpha", "near_alpha_holm"} <= set(table.data_vars)


DSA_MODELS = {"sr_dense": ("SR", 0.03), "sr_moderate": ("SR", 0.045), "sr_sparse": ("SR", 0.05),
              "co_single": ("CO", 0.08), "co_multi": ("CO", 0.07),
              "co_from_dr_single": ("DR", 0.076), "co_from_dr_multi": ("DR", 0.088)}


def _dsa_comparisons(noise=0.0, seed=0):
    # every model type: a session effect shared by all, plus the model's offset
    rng = np.random.default_rng(seed)
    session = dict(zip(SESSIONS, [0.0, 0.004, -0.003, 0.002, -0.001, 0.005], strict=True))
    return {m: _comparison(m, [session[s] + offset + rng.normal(0, noise) for s in SESSIONS],
                           SESSIONS, family)
            for m, (family, offset) in DSA_MODELS.items()}


def test_the_dsa_table_has_each_model_types_mean_and_friedman_per_monkey():
    comparisons = _dsa_comparisons(noise=0.002)
    types, _ = dsa_co_tables(comparisons, list(DSA_MODELS), BOOTSTRAP, STATISTICS,
                             [f"{m}.nc" for m in DSA_MODELS])
    assert types["monkey"].values.tolist() == ["C", "M"]
    assert types["model"].values.tolist() == list(DSA_MODELS)
    assert types["family"].values.tolist() == [f for f, _ in DSA_MODELS.values()]
    for monkey in ("C", "M"):
        mine = [s for s in SESSIONS if s[0] == monkey]
        block = [comparisons[m]["score"].sel(session=mine).values for m in DSA_MODELS]
        row = types.sel(monkey=monkey)
        np.testing.assert_allclose(row["mean"], [np.mean(b) for b in block])
        reference = stats.friedmanchisquare(*block)
        assert float(row["friedman_chi2"]) == pytest.approx(reference.statistic)
        assert float(row["friedman_p_chi2"]) == pytest.approx(reference.pvalue)
        assert int(row["n_sessions"]) == 3
    assert (types["ci_low"] <= types["mean"]).all() and (types["mean"] <= types["ci_high"]).all()


def test_the_dsa_pairs_hold_every_pair_with_known_offsets_and_holm_per_monkey():
    types, pairs = dsa_co_tables(_dsa_comparisons(), list(DSA_MODELS), BOOTSTRAP, STATISTICS,
                                 [f"{m}.nc" for m in DSA_MODELS])
    expected = list(combinations(DSA_MODELS, 2))
    assert pairs.sizes["pair"] == 21
    assert list(zip(pairs["model_a"].values, pairs["model_b"].values)) == expected
    for monkey in ("C", "M"):
        row = pairs.sel(monkey=monkey)
        np.testing.assert_allclose(row["delta"], [DSA_MODELS[a][1] - DSA_MODELS[b][1]
                                                  for a, b in expected], atol=1e-12)
        reject, adjusted, _, _ = multipletests(row["p"].values, alpha=0.05, method="holm")
        np.testing.assert_allclose(row["p_holm"], adjusted)
        np.testing.assert_array_equal(row["reject_holm"], reject)
    assert pairs["p_holm_min"].values.tolist() == pytest.approx([21 * 2 / BOOTSTRAP["n_boot"]] * 2)


def test_the_dsa_table_names_the_file_of_a_model_without_every_session():
    comparisons = _dsa_comparisons()
    comparisons["co_multi"] = _comparison("co_multi", [0.1] * 5, SESSIONS[:5], "CO")
    with pytest.raises(InputError, match=r"^co_multi\.nc: session: no comparison with every "
                                         r"session of monkey M$"):
        dsa_co_tables(comparisons, list(DSA_MODELS), BOOTSTRAP, STATISTICS,
                      [f"{m}.nc" for m in DSA_MODELS])


TWO_EACH = ["C_1", "C_2", "M_1", "M_2"]


def _by_method(scores: dict, family: dict | None = None):
    """``{method: {model: comparison}}`` from ``{(method, model): scores}`` over TWO_EACH."""
    out = {"dsa": {}, "cca": {}}
    for (method, model), values in scores.items():
        out[method][model] = _comparison(model, values, TWO_EACH[:len(values)],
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
    # TWO_EACH[:3]: two of monkey C, one of monkey M
    c = table.sel({"model": "co_from_dr_single", "monkey": "C", "method": "cca"})
    m = table.sel({"model": "co_from_dr_single", "monkey": "M", "method": "dsa"})
    assert float(c["mean"]) == 5.0 and float(c["sd"]) == pytest.approx(np.sqrt(2.0))
    assert float(m["mean"]) == 0.5 and np.isnan(float(m["sd"])) and int(m["n_sessions"]) == 1
    assert str(c["role"].values) == "reverse"
