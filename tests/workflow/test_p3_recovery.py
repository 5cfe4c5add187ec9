"""P3 parameter recovery (profiles/p3_recovery.yaml): the generator is configured from the
paper's distance Weibulls and rotation-state A², and the P3 stage recovers each within its
confidence interval.

This is recovery, not reproduction: it shows that the pipeline would find the paper's numbers
in data that have them, not that the built-in data have them.
"""

import subprocess

import numpy as np
import pandas as pd
import pytest
from tests.workflow.conftest import SNAKEMAKE

from motorloop.dtdm.summary import read_paper_values

pytestmark = pytest.mark.workflow

STATS = "results/p3_dtdm/tables/stats.csv"


@pytest.fixture(scope="module")
def recovery_stats(repo_copy, tmp_path_factory):
    workdir = tmp_path_factory.mktemp("p3_recovery")
    cmd = [*SNAKEMAKE, "--snakefile", str(repo_copy / "Snakefile"), "--directory", str(workdir),
           "--configfile", str(repo_copy / "profiles" / "p3_recovery.yaml"), "--cores", "2",
           STATS]
    result = subprocess.run(cmd, capture_output=True, text=True)
    assert result.returncode == 0, f"snakemake failed:\n{result.stdout}\n{result.stderr}"
    return pd.read_csv(workdir / STATS).set_index(["result", "quantity"])


def test_every_paper_value_has_a_within_ci_entry(recovery_stats):
    rows = recovery_stats.loc[recovery_stats["paper_value"].notna()]
    assert len(rows) == len(read_paper_values())
    assert {"ci_low", "ci_high", "within_ci"} <= set(recovery_stats.columns)
    known = rows["within_ci"].notna()
    # within_ci says whether the paper's value lies in the row's own interval
    inside = (rows["paper_value"] >= rows["ci_low"]) & (rows["paper_value"] <= rows["ci_high"])
    assert (rows.loc[known, "within_ci"].astype(bool) == inside[known]).all()


@pytest.mark.parametrize("result", ["weibull_ideal", "weibull_error"])
@pytest.mark.parametrize("quantity", ["shape", "scale"])
def test_the_papers_distance_weibulls_are_recovered_within_their_ci(recovery_stats, result,
                                                                     quantity):
    row = recovery_stats.loc[(result, quantity)]
    assert row["ci_low"] < row["value"] < row["ci_high"]
    assert row["within_ci"] == 1.0, (result, quantity, row.to_dict())
    # and the interval is narrow enough to mean something: within 15 % of the value
    assert row["ci_high"] - row["ci_low"] < 0.15 * row["value"]
    assert np.isclose(row["value"], row["paper_value"], rtol=0.1)


def test_the_papers_state_a2_is_recovered_within_its_ci(recovery_stats):
    # the generator offsets each subject's states so that the pooled A² is the paper's (the
    # within-subject distances, and so the Weibulls above, do not change)
    row = recovery_stats.loc[("states_prepost_vs_rot", "A2")]
    assert row["ci_low"] < row["value"] < row["ci_high"]
    assert row["within_ci"] == 1.0, row.to_dict()
    assert np.isclose(row["value"], row["paper_value"], rtol=0.25)
    # and the pre/post vs rotation difference is still significant, as in the paper (p < 0.01)
    assert recovery_stats.loc[("states_prepost_vs_rot", "p"), "value"] <= 0.01
