"""P1 activity statistics on the tiny run (issue 22): the table's contract, and a regression bound
on the roughness of the tiny run's networks against the tiny run's own recorded sessions.

The bound. Each model's roughness must stay below ``ROUGHNESS_BOUND`` times the median roughness
of the tiny run's recorded sessions of the model's comparison task (CO, RTT or DR). How it was
chosen (docs/measurements.md, "p1 activity roughness"): the tiny profile's sessions measured
0.0142 (CO median), 0.0198 (RTT) and 0.0138 (DR); its networks trained from scratch (20 units,
3 batches of 8 trials) measured at most 1.14 times that median (SR Dense; 0.92 untrained).
Issue 22's failure was 3.7 times (the default run's SR Dense, 0.036, against the built-in CO
session's 0.0098), and SR Dense after 50 batches at Adam lr 1e-3 (the config's step size)
21 times. A bound of 2.5 leaves the tiny run's scratch networks about 2.2 times headroom and
still fails on either. The tiny run's fine-tuned SR Dense models fail it today (up to 6.3
times), so the bound's test is a strict expected failure until issue 22 is fixed.
"""

import numpy as np
import pandas as pd
import pytest
import xarray as xr

pytestmark = pytest.mark.workflow
TABLE = "results/p1_pretrain/tables/activity_stats.csv"
ROUGHNESS_BOUND = 2.5
COLUMNS = {"source", "kind", "task", "group", "roughness", "top3_variance", "min", "max",
           "dynamic_range", "median_unit_range", "silent_fraction", "saturated_fraction",
           "n_units", "pc1_variance"}


@pytest.fixture(scope="module")
def table(tiny_run):
    return pd.read_csv(tiny_run / TABLE)


def test_activity_stats_has_every_model_and_every_recorded_session(tiny_run, table):
    models = sorted(p.stem for p in (tiny_run / "results/p1_pretrain/activity").glob("*.nc"))
    sessions = sorted(p.stem for p in (tiny_run / "results/neural/sessions").glob("*.nc")
                      if not p.stem.endswith("cycling"))

    assert COLUMNS <= set(table.columns)
    assert sorted(table.loc[table.kind == "model", "source"]) == models
    assert sorted(table.loc[table.kind == "session", "source"]) == sessions
    assert table.loc[table.kind == "session", "saturated_fraction"].isna().all()
    assert table.loc[table.kind == "model", "saturated_fraction"].between(0, 1).all()
    # the spectrum from the NetCDF table: the CSV keeps 6 significant digits
    exact = xr.load_dataset(tiny_run / TABLE.replace(".csv", ".nc"), engine="h5netcdf")
    spectrum = sum(exact[v].fillna(0) for v in exact.data_vars if v.startswith("pc"))
    assert (spectrum <= 1 + 1e-9).all() and (exact["top3_variance"] <= 1 + 1e-9).all()


# Issue 22 is open: the fine-tuned SR Dense models of the tiny run fail the bound (measured on a
# tiny run of 1cb5a6b: dr_single_sr_dense 0.0871 against the DR session's 0.0138, 6.3 times;
# rtt_sr_dense_s1 0.068 against 0.0198, 3.4 times). Strict: the fix that passes it must remove
# this mark.
@pytest.mark.xfail(strict=True, raises=AssertionError,
                   reason="issue 22: fine-tuned SR Dense networks are up to 6.3x rougher than "
                          "the tiny run's sessions")
def test_tiny_networks_are_not_much_rougher_than_the_recorded_sessions(table):
    sessions = table[table.kind == "session"].groupby("task")["roughness"].median()
    models = table[table.kind == "model"]

    ratio = models["roughness"].to_numpy() / sessions.loc[models["task"]].to_numpy()

    worst = models.iloc[int(np.argmax(ratio))]
    assert ratio.max() <= ROUGHNESS_BOUND, (
        f"{worst.source}: roughness {worst.roughness:.4g} is {ratio.max():.2f} times the median "
        f"of the {worst.task} sessions ({sessions[worst.task]:.4g}); bound {ROUGHNESS_BOUND}")

