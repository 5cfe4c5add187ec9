"""The P1 stage on the tiny profile: every output of the results contract, tables that hold what
the paper reports, activity in the recordings' schema, and reruns limited to what changed."""

import re

import pandas as pd
import pytest
import torch
import yaml

from motorloop.io.artifacts import read_artifact
from motorloop.pretrain.registry import model_specs, table3_models, training_groups
from tests.conftest import ROOT
from tests.workflow.conftest import snakemake

pytestmark = pytest.mark.workflow
P1 = "results/p1_pretrain"


@pytest.fixture(scope="module")
def p1_tiny():
    config = yaml.safe_load((ROOT / "config.yaml").read_text())["pretrain"]
    tiny = yaml.safe_load((ROOT / "profiles/tiny.yaml").read_text())["pretrain"]

    def merge(base, over):
        for key, value in over.items():
            base[key] = merge(base[key], value) if isinstance(value, dict) and isinstance(
                base.get(key), dict) else value
        return base
    return merge(config, tiny)


def test_every_model_is_trained_evaluated_and_logged(tiny_run, p1_tiny):
    for name, spec in model_specs(p1_tiny).items():
        state = torch.load(tiny_run / P1 / "models" / f"{name}.pt", weights_only=True)
        assert state["meta"]["name"] == name
        assert state["batch"] == p1_tiny["training"]["tasks"][spec.task]["n_batches"]
        curves = read_artifact(tiny_run / P1 / "models" / f"{name}_curves.nc")
        assert curves.sizes["batch"] == state["batch"]
        behaviour = read_artifact(tiny_run / P1 / "behaviour" / f"{name}.nc")
        assert (behaviour["endpoint_error"] >= 0).all()
        assert (tiny_run / "results/logs/train_model" / f"{name}.log").stat().st_size
    for n in range(3, 8):
        assert (tiny_run / P1 / "figures" / f"fig{n}.png").is_file()


def test_model_activity_has_the_recordings_time_grid(tiny_run):
    model = read_artifact(tiny_run / P1 / "activity/sr_dense.nc",
                          dims={"rates": ("condition", "time", "unit")})
    session = read_artifact(tiny_run / "results/neural/sessions/C_co_1.nc",
                            dims={"rates": ("condition", "time", "unit")})
    assert model.sizes["condition"] == session.sizes["condition"]
    assert model["time"].values == pytest.approx(session["time"].values)
    dr = read_artifact(tiny_run / P1 / "activity/dr_multi_sr_dense.nc")
    recorded = read_artifact(tiny_run / "results/neural/sessions/C_dr.nc")
    assert dr["rates"].shape[:2] == recorded["rates"].shape[:2]


def test_table3_has_every_row_for_both_monkeys_with_raw_and_holm_p(tiny_run, p1_tiny):
    table = pd.read_csv(tiny_run / P1 / "tables/table3.csv")
    assert set(table.monkey) == {"C", "M"}
    assert list(table[table.monkey == "C"].model) == ["monkey", *table3_models(p1_tiny)]
    models = table[table.model != "monkey"]
    assert models.p.between(0, 1).all() and (models.p_holm >= models.p - 1e-12).all()
    assert (table.ci_low <= table["mean"]).all() and (table["mean"] <= table.ci_high).all()
    assert table.groupby("monkey").friedman_chi2.nunique().eq(1).all()
    # each monkey's own cross-session baseline, so the monkey rows differ
    assert table[table.model == "monkey"]["mean"].nunique() == 2
    assert models.p_mc_se.gt(0).all() and {"near_alpha", "near_alpha_holm"} <= set(table)
    # like with like: every model row trained for the tiny profile's one budget
    grid = p1_tiny["training"]["tasks"]["grid"]
    assert set(models.batches) == {grid["n_batches"]}
    assert set(models.trials_per_batch) == {grid["batch_size"]}
    assert models.endpoint_error_cm.gt(0).all()
    assert table[table.model == "monkey"].batches.isna().all()


def test_dsa_on_centre_out_has_every_model_type_and_every_pair(tiny_run):
    types = pd.read_csv(tiny_run / P1 / "tables/dsa_co.csv")
    models = ["sr_dense", "sr_moderate", "sr_sparse", "co_single", "co_multi",
              "co_from_dr_single", "co_from_dr_multi"]
    assert set(types.monkey) == {"C", "M"}
    assert all(list(types[types.monkey == m].model) == models for m in ("C", "M"))
    assert types.groupby("monkey").friedman_chi2.nunique().eq(1).all()
    pairs = pd.read_csv(tiny_run / P1 / "tables/dsa_co_pairs.csv")
    assert len(pairs) == 2 * 21 and pairs.p.between(0, 1).all()
    assert (pairs.p_holm >= pairs.p - 1e-12).all()


def test_table4_and_the_family_dr_and_reverse_transfer_tables(tiny_run):
    table4 = pd.read_csv(tiny_run / P1 / "tables/table4.csv")
    assert list(table4.row) == ["sr_dense", "sr_moderate", "sr_sparse", "scratch"]
    assert (table4.n_seeds == 2).all() and table4.kruskal_p.between(0, 1).all()
    best = table4.loc[table4["mean"].idxmin()]
    assert best.delta == 0 and pd.isna(best.p_holm)
    others = table4[table4.row != best.row]
    assert (others.delta > 0).all() and others.p_holm.between(0, 1).all()
    assert table4.batches.nunique() == 1 and table4.trials_per_batch.nunique() == 1
    families = pd.read_csv(tiny_run / P1 / "tables/families.csv")
    assert set(families.family) == {"SR", "CO", "DR"} and set(families.method) == {"dsa", "cca"}
    family_pairs = pd.read_csv(tiny_run / P1 / "tables/families_pairs.csv")
    assert len(family_pairs) == 3 * 2 and family_pairs.p_holm.between(0, 1).all()
    assert (family_pairs.p_holm >= family_pairs.p).all()
    dr = pd.read_csv(tiny_run / P1 / "tables/dr_dsa.csv")
    assert set(dr.model) == {f"dr_{v}_{start}" for v in ("single", "multi")
                             for start in ("sr_dense", "sr_moderate", "sr_sparse", "scratch")}
    reverse = pd.read_csv(tiny_run / P1 / "tables/reverse_transfer.csv")
    assert set(reverse.model) == {"co_from_dr_single", "co_from_dr_multi", "co_tuned", "sr_dense"}
    assert set(reverse.monkey) == {"C", "M"} and set(reverse.method) == {"dsa", "cca"}
    assert len(reverse) == 4 * 2 * 2 and (reverse.n_sessions > 0).all()


def test_changing_the_rtt_task_retrains_only_the_rtt_models(repo_copy, tiny_run, p1_tiny):
    result = snakemake(repo_copy, tiny_run, "-n", "--config", "pretrain={tasks: {rtt: {speed_m_s: 0.3}}}")
    rtt = {name for name in model_specs(p1_tiny) if name.startswith("rtt_")}
    # a group trains as one job, and a group holds one task's models: the groups of the RTT
    # models, and no other, train again
    groups = {g for g, members in training_groups(p1_tiny).items() if rtt & set(members)}
    assert all(set(training_groups(p1_tiny)[g]) <= rtt for g in groups)
    assert set(re.findall(r"wildcards: group=(\w+)", result.stdout)) == groups
    assert set(re.findall(r"wildcards: model=(\w+)", result.stdout)) == rtt
    assert re.search(rf"^train_model\s+{len(rtt)}$", result.stdout, re.M)
