"""The cross-paradigm stage of the tiny run: P1 and P2 models on the same recordings."""

import json

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from motorloop.cli import main
from motorloop.cross_paradigm.table import COLUMNS

pytestmark = pytest.mark.workflow


@pytest.fixture(scope="module")
def table(tiny_run):
    """The table at full precision (table.nc; the CSV rounds to 6 digits)."""
    ds = xr.load_dataset(tiny_run / "results/cross_paradigm/table.nc", engine="h5netcdf")
    return ds.to_dataframe()


def test_table_has_its_columns_references_and_both_papers_on_one_recording(tiny_run, table):
    csv = pd.read_csv(tiny_run / "results/cross_paradigm/table.csv", index_col="row")
    assert list(csv.columns) == list(COLUMNS) == list(table.columns)
    for recording, rows in table.groupby("recording"):
        assert (rows.family == "ceiling").sum() == 1, recording
        assert (rows.family == "untrained").sum() == 2, recording
    co = table[table.task == "co"]
    for recording, rows in co.groupby("recording"):
        assert {"P1", "P2"} <= set(rows.paper), recording
    assert {"SR pretrained", "CO scratch", "DR", "µSim"} <= set(co.family)
    assert {"µSim", "ηµSim", "open-loop RNN"} <= set(table[table.task == "cycling"].family)
    models = table[~table.family.isin(["ceiling"])]
    assert models.task_performance.notna().all() and (models.task_metric != "").all()
    assert np.isfinite(table[["cca_auc", "dsa", "procrustes", "lra_r2"]].to_numpy()).all()


def test_family_summary_and_pairs_are_written(tiny_run, table):
    families = pd.read_csv(tiny_run / "results/cross_paradigm/families.csv")
    sr = families[(families.family == "SR pretrained") & (families.metric == "cca_auc")].iloc[0]
    per_recording = table[table.family == "SR pretrained"].groupby("recording").cca_auc.mean()
    assert sr["mean"] == pytest.approx(per_recording.mean())
    assert sr.ci_low <= sr["mean"] <= sr.ci_high
    pairs = pd.read_csv(tiny_run / "results/cross_paradigm/family_pairs.csv")
    assert {"ceiling", "untrained"}.isdisjoint(set(pairs.family_a) | set(pairs.family_b))
    assert ((pairs.p_holm >= pairs.p) & (pairs.p_holm <= 1)).all()


def test_score_command_reproduces_the_tables_row_of_a_model(tiny_run, repo_copy, table,
                                                          capsys, tmp_path):
    # the run's directory as the command reads it: its config, schema and results
    for name, source in (("config.yaml", repo_copy), ("workflow", repo_copy),
                         ("results", tiny_run)):
        (tmp_path / name).symlink_to(source / name)
    activity = tiny_run / "results/p1_pretrain/activity/sr_dense.nc"
    assert main(["score", str(activity), "--directory", str(tmp_path), "--configfile",
                 str(repo_copy / "profiles/tiny.yaml")]) == 0
    rows = pd.DataFrame(json.loads(capsys.readouterr().out)["rows"]).set_index("recording")
    mine = table[table.model == "sr_dense"].set_index("recording")
    assert sorted(rows.index) == sorted(mine.index)
    for metric in ("cca_auc", "dsa", "procrustes", "lra_r2"):
        np.testing.assert_allclose(rows.loc[mine.index, metric], mine[metric], rtol=1e-9,
                                   err_msg=metric)
