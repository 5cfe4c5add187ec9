import numpy as np
import pandas as pd
import pytest
import scipy.stats

from motorloop.cross_paradigm.figures import figure_data, plot_figure
from motorloop.cross_paradigm.table import (COLUMNS, cross_paradigm_table, family_pairs,
                                            family_summary)
from motorloop.figures.style import layout_problems


def _row(recording, model, family, task="co", paper="P1", **scores):
    values = {"cca_auc": 5.0, "dsa": 0.2, "procrustes": 0.5, "lra_r2": 0.3, **scores}
    return {"recording": recording, "subject": recording[0], "task": task, "model": model,
            "family": family, "paper": paper, "task_metric": "endpoint_error_cm",
            "task_performance": 1.0, **values}


def _rows(n_recordings=6, seed=0):
    rng = np.random.default_rng(seed)
    rows = []
    for r in range(n_recordings):
        rec = f"C_co_{r}"
        rows.append(_row(rec, "split_halves", "ceiling", paper="recording", cca_auc=8.0))
        rows.append(_row(rec, "ei_rnn_untrained", "untrained", cca_auc=2.0))
        for k in range(2):  # SR beats CO on every recording by 1 + noise
            rows.append(_row(rec, f"sr_{k}", "SR pretrained", cca_auc=6 + rng.normal(0, .1)))
            rows.append(_row(rec, f"co_{k}", "CO scratch", cca_auc=5 + rng.normal(0, .1)))
    rows.append(_row("D_cycling", "split_halves", "ceiling", task="cycling", paper="recording"))
    rows.append(_row("D_cycling", "musim", "µSim", task="cycling", paper="P2", cca_auc=4.0))
    return rows


def test_table_has_the_columns_and_puts_references_first():
    table = cross_paradigm_table(_rows(2)[::-1])
    assert list(table.columns) == list(COLUMNS)
    first = table[table.recording == "C_co_0"].family.tolist()
    assert first[:2] == ["ceiling", "untrained"]
    assert sorted(table.recording.unique()) == ["C_co_0", "C_co_1", "D_cycling"]


def test_a_recording_without_ceiling_or_a_model_twice_is_refused():
    rows = [r for r in _rows(2) if not (r["recording"] == "C_co_1" and r["family"] == "ceiling")]
    with pytest.raises(ValueError, match=r"no ceiling for 'C_co_1'"):
        cross_paradigm_table(rows)
    with pytest.raises(ValueError, match=r"'sr_0' twice on 'C_co_0'"):
        cross_paradigm_table(_rows(2) + [_row("C_co_0", "sr_0", "SR pretrained")])


def test_family_means_are_over_recordings_of_the_mean_of_its_models():
    table = cross_paradigm_table(_rows())
    summary = family_summary(table, n_boot=500, confidence_level=0.95, seed=0)
    sr = summary[(summary.family == "SR pretrained") & (summary.metric == "cca_auc")].iloc[0]
    per_recording = table[table.family == "SR pretrained"].groupby("recording").cca_auc.mean()
    assert sr["mean"] == pytest.approx(per_recording.mean())
    assert sr["n_recordings"] == 6
    assert sr["ci_low"] <= sr["mean"] <= sr["ci_high"]
    assert per_recording.min() <= sr["ci_low"] and sr["ci_high"] <= per_recording.max()
    musim = summary[(summary.family == "µSim") & (summary.metric == "cca_auc")].iloc[0]
    assert musim["n_recordings"] == 1 and np.isnan(musim["ci_low"]) and musim.task == "cycling"
    # the ceiling per task; each untrained network on its own, by its model
    assert set(summary[summary.task == "co"].family) == {"ceiling", "ei_rnn_untrained",
                                                          "SR pretrained", "CO scratch"}


def test_family_pairs_are_wilcoxon_on_common_recordings_with_holm():
    table = cross_paradigm_table(_rows())
    pairs = family_pairs(table, alpha=0.05)
    cca = pairs[pairs.metric == "cca_auc"]
    # references are not families; µSim shares no recording with the E/I RNNs
    assert cca[["family_a", "family_b"]].values.tolist() == [["CO scratch", "SR pretrained"]]
    row = cca.iloc[0]
    means = table.pivot_table(index="recording", columns="family", values="cca_auc")
    means = means[["CO scratch", "SR pretrained"]].dropna()
    expected = scipy.stats.wilcoxon(means["CO scratch"], means["SR pretrained"]).pvalue
    assert row.p == pytest.approx(expected) and row.p == pytest.approx(2 / 2 ** 6)
    assert row.delta == pytest.approx((means["CO scratch"] - means["SR pretrained"]).mean())
    assert row.delta < 0 and row.p_holm == pytest.approx(row.p) and row.reject_holm
    # equal scores on every recording: no difference, p = 1 (dsa is 0.2 everywhere)
    assert pairs[pairs.metric == "dsa"].iloc[0].p == 1.0


def test_figure_data_and_a_readable_figure():
    table = cross_paradigm_table(_rows(3))
    data = figure_data(pd.DataFrame.to_xarray(table.rename_axis("row")))
    assert data.sizes["point"] == 3 * 4 + 1
    groups = dict(zip(zip(data.group_task.values, data.group_family.values),
                      data["family_mean"].sel(metric="cca_auc").values))
    sr = table[table.family == "SR pretrained"].cca_auc.mean()
    assert groups[("co", "SR pretrained")] == pytest.approx(sr)
    lines = dict(zip(data.line_model.values, data["reference"].sel(metric="cca_auc").values))
    assert lines["ei_rnn_untrained"] == 2.0
    fig = plot_figure(data)
    assert layout_problems(fig) == []
