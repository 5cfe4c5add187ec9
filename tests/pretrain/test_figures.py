"""P1 Fig. 4's CC-AUC bars carry Table 3's bootstrap CIs and its activity panel the activity
statistics table's rows (motorloop.pretrain.figures.fig4_data)."""

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from motorloop.pretrain.figures import fig4_data, plot_fig4
from motorloop.figures.style import layout_problems
from motorloop.pretrain.tables import activity_table, table3_block

SESSIONS = {"C": ["C_co_1", "C_co_2", "C_co_3"], "M": ["M_co_1", "M_co_2", "M_co_3", "M_co_4"]}
BOOTSTRAP = {"n_boot": 500, "confidence_level": 0.9, "seed": 3}
STATISTICS = {"alpha": 0.05, "near_alpha_se": 2.0}


def _comparisons(rng):
    names = [s for sessions in SESSIONS.values() for s in sessions]
    subjects = [s[0] for s in names]
    return {model: xr.Dataset(
        {"score": ("session", rng.uniform(2.0, 5.0, len(names))), "subject": ("session", subjects),
         "canonical_correlation": (("session", "cc"), rng.uniform(0, 1, (len(names), 4)))},
        coords={"session": names, "cc": np.arange(1, 5)}) for model in ("sr_dense", "co_single")}


def _behaviour(n_cond=4, n_step=5):
    path = (("condition", "step", "xy"), np.zeros((n_cond, n_step, 2)))
    return xr.Dataset({"hand_pos": path, "reference_pos": path, "hand_vel": path,
                       "reference_vel": path,
                       "targets": (("condition", "reach", "xy"), np.ones((n_cond, 1, 2))),
                       "start": (("condition", "xy"), np.zeros((n_cond, 2))),
                       "test_set": ("condition", ["co"] * n_cond)})


def _activity_and_jpca(rng, n_cond=4):
    time = np.linspace(-0.2, 0.3, 6)
    activity = xr.Dataset({"rates": (("condition", "time", "unit"),
                                     rng.uniform(0, 1, (n_cond, time.size, 5)))},
                          coords={"time": time})
    jpca = xr.Dataset({"projection": (("plane", "condition", "time", "plane_axis"),
                                      rng.normal(size=(1, n_cond, 3, 2))),
                       "variance_captured": ("plane", [0.3])},
                      coords={"time": time[:3], "plane_axis": ["x", "y"]})
    return activity, jpca


def _activity_stats(seed):
    """The activity table (make_activity_stats's code) of the two models, the CO sessions and an
    RTT session that the panel must leave out."""
    rng = np.random.default_rng(seed)
    rates = lambda: (("condition", "time", "unit"), rng.normal(size=(4, 12, 10)).cumsum(1))
    models = {m: xr.Dataset({"rates": rates(), "unit_mean": ("unit", np.zeros(10))},
                            attrs={"model": m, "family": m[:2].upper(), "task": "co",
                                   "subject": "model"}) for m in ("co_single", "sr_dense")}
    sessions = {s: xr.Dataset({"rates": rates()}, attrs={"session": s, "subject": s[0],
                                                         "task": "co"})
                for names in SESSIONS.values() for s in names}
    sessions["M_rtt"] = xr.Dataset({"rates": rates()},
                                   attrs={"session": "M_rtt", "subject": "M", "task": "rtt"})
    options = {"silent_relative_sd": 0.01, "saturation_level": 0.9,
               "saturated_time_fraction": 0.5}
    return activity_table({**models, **sessions}, options, n_pcs=3)


def _table3_and_inputs(seed, reverse=False):
    """Comparisons, monkey rows, a Table 3 built by make_table3's code (monkeys and rows reversed
    when ``reverse``, to differ from the figure's order), and SR Dense's activity and jPCA."""
    rng = np.random.default_rng(seed)
    comparisons = _comparisons(rng)
    monkey_row = {s: pd.Series(rng.uniform(3.0, 4.0, len(names)), index=names)
                  for s, names in SESSIONS.items()}
    order = (lambda items: list(items)[::-1]) if reverse else list

    def values(subject, sessions):
        rows = [monkey_row[subject].to_numpy()] + [
            comparisons[m]["score"].sel(session=sessions).values for m in order(comparisons)]
        return xr.DataArray(np.stack(rows), dims=("model", "session"),
                            coords={"model": ["monkey", *order(comparisons)],
                                    "session": sessions})
    table3 = xr.concat([table3_block(subject, values(subject, sessions), BOOTSTRAP, STATISTICS)
                        for subject, sessions in order(SESSIONS.items())], dim="monkey")
    monkey = {s: row.to_numpy() for s, row in monkey_row.items()}
    return comparisons, monkey, table3, *_activity_and_jpca(rng)


def test_fig4_auc_bars_are_table_3s_rows():
    comparisons, monkey, table3, activity, jpca = _table3_and_inputs(0, reverse=True)

    data = fig4_data(_behaviour(), activity, jpca, comparisons, monkey, table3,
                     _activity_stats(0))

    for subject in SESSIONS:
        for ours, theirs in (("auc_mean", "mean"), ("auc_ci_low", "ci_low"),
                             ("auc_ci_high", "ci_high")):
            np.testing.assert_array_equal(
                data[ours].sel(subject=subject).values,
                table3[theirs].sel(monkey=subject, model=["monkey", *comparisons]).values)
    # the bars' means are the means of the AUCs the figure shows beside them
    np.testing.assert_allclose(data["auc_mean"].sel(subject="C", table_row="sr_dense"),
                               comparisons["sr_dense"]["score"].values[:3].mean())
    assert data["auc_ci_low"].attrs["confidence_level"] == 0.9
    assert layout_problems(plot_fig4(data)) == []


def test_fig4_names_a_row_missing_from_table_3():
    comparisons, monkey, table3, activity, jpca = _table3_and_inputs(1)

    with pytest.raises(ValueError, match="table3: no row 'co_single'"):
        fig4_data(_behaviour(), activity, jpca, comparisons, monkey,
                  table3.drop_sel(model="co_single"), _activity_stats(1))


def test_fig4_activity_panel_shows_the_table_3_models_and_the_co_sessions():
    comparisons, monkey, table3, activity, jpca = _table3_and_inputs(2)
    stats = _activity_stats(2)

    data = fig4_data(_behaviour(), activity, jpca, comparisons, monkey, table3, stats)

    co_sessions = [s for names in SESSIONS.values() for s in names]
    assert list(data.stats_source.values) == [*comparisons, *co_sessions]
    np.testing.assert_array_equal(data["stats_is_model"].values,
                                  [True] * len(comparisons) + [False] * len(co_sessions))
    for var in ("roughness", "top3_variance"):
        np.testing.assert_array_equal(data[f"stats_{var}"].values,
                                      stats[var].sel(source=data.stats_source.values).values)
    assert layout_problems(plot_fig4(data)) == []


def test_fig4_names_a_model_missing_from_the_activity_table():
    comparisons, monkey, table3, activity, jpca = _table3_and_inputs(3)

    with pytest.raises(ValueError, match="activity_stats: no row 'sr_dense'"):
        fig4_data(_behaviour(), activity, jpca, comparisons, monkey, table3,
                  _activity_stats(3).drop_sel(source="sr_dense"))
