"""The registry of P1 models: every parent is trained before its children, counts follow the config."""

import pytest
import yaml
from tests.conftest import ROOT

from motorloop.pretrain.registry import (
    behaviour_test_sets,
    dr_models,
    dsa_co_models,
    model_specs,
    reverse_transfer_models,
    rtt_models,
    size_models,
    table3_models,
    task_settings,
)


@pytest.fixture
def p1():
    return yaml.safe_load((ROOT / "config.yaml").read_text())["pretrain"]


def test_parents_come_before_their_children(p1):
    specs = model_specs(p1)
    names = list(specs)
    for name, spec in specs.items():
        if spec.parent is not None:
            assert names.index(spec.parent) < names.index(name)
            assert spec.trainable == "task_net"  # fine-tuning freezes the RNN (Table 2)
        else:
            assert spec.trainable == "all"


def test_model_counts_follow_densities_sizes_and_seeds(p1):
    p1 = {**p1, "n_seeds": 3, "sizes": [50, 100, 200]}
    specs = model_specs(p1)
    n_dens = len(p1["tasks"]["densities"])
    # SR per density + 2 sizes + CO single/multi/tuned + RTT (densities + scratch) x seeds
    # + DR single/multi (densities + scratch) + reverse transfer
    assert len(specs) == n_dens + 2 + 3 + (n_dens + 1) * 3 + 2 * (n_dens + 1) + 2
    assert [s.seed for s in specs.values() if s.name.startswith("rtt_scratch")] == [
        p1["seed"], p1["seed"] + 1, p1["seed"] + 2]
    assert size_models(p1) == ["sr_dense_n50", "sr_dense", "sr_dense_n200"]
    assert specs["sr_dense_n200"].n_units == 200


def test_table_rows_and_comparison_tasks(p1):
    specs = model_specs(p1)
    assert table3_models(p1) == ["sr_dense", "sr_moderate", "sr_sparse", "co_multi", "co_single"]
    assert {specs[m].comparison_task for m in table3_models(p1)} == {"co"}
    # the paper's seven model types, every one scored against the CO recordings
    assert dsa_co_models(p1) == ["sr_dense", "sr_moderate", "sr_sparse", "co_single", "co_multi",
                                 "co_from_dr_single", "co_from_dr_multi"]
    assert {specs[m].comparison_task for m in dsa_co_models(p1)} == {"co"}
    assert {specs[m].comparison_task for m in dr_models(p1)} == {"dr"}
    assert all(specs[m].n_task_inputs == 6 for m in dr_models(p1))
    rows = rtt_models(p1)
    assert set(rows) == {"sr_dense", "sr_moderate", "sr_sparse", "scratch"}
    assert all(specs[m].comparison_task == "rtt" for names in rows.values() for m in names)
    assert specs["co_from_dr_single"].parent == "dr_single_scratch"
    assert specs["co_from_dr_multi"].parent == "dr_multi_scratch"
    reverse = reverse_transfer_models()
    assert {specs[m].comparison_task for group in reverse.values() for m in group} == {"co"}
    assert all(specs[m].trainable == "task_net" for m in reverse["reverse"])
    assert behaviour_test_sets(specs["sr_sparse"]) == ["grid", "cartesian", "random", "co"]
    # DR models are scored on the layout they were trained on; their activity on the recorded one
    assert behaviour_test_sets(specs["dr_multi_sr_dense"]) == ["dr_multi"]
    assert behaviour_test_sets(specs["dr_single_scratch"]) == ["dr_single"]
    assert [specs[f"dr_single_sr_{d}"].parent for d in p1["tasks"]["densities"]] == [
        f"sr_{d}" for d in p1["tasks"]["densities"]]


def test_task_settings_hold_only_what_the_model_reads(p1):
    specs = model_specs(p1)
    grid = task_settings(specs["sr_moderate"], p1["tasks"])
    assert grid["densities"] == {"moderate": p1["tasks"]["densities"]["moderate"]}
    assert "rtt" not in grid and "co_single" not in grid
    assert set(task_settings(specs["rtt_scratch_s0"], p1["tasks"])) == {"rtt", "timing"}
    assert set(task_settings(specs["co_multi"], p1["tasks"])) == {"co_multi", "catch_fraction",
                                                                    "timing"}


def test_a_config_without_the_dense_reference_is_refused(p1):
    p1["tasks"]["densities"] = {"sparse": 25.0}
    with pytest.raises(ValueError, match="dense"):
        model_specs(p1)


def test_evaluation_settings_follow_the_test_sets(p1):
    from motorloop.pretrain.registry import evaluation_settings

    specs = model_specs(p1)
    sr = evaluation_settings(specs["sr_dense"], p1["tasks"])
    assert {"co_single", "timing", "speeds_m_s"} <= set(sr) and "rtt" not in sr
    assert set(evaluation_settings(specs["rtt_sr_dense_s0"], p1["tasks"])) == {"rtt", "timing"}
    assert set(evaluation_settings(specs["dr_multi_sr_dense"], p1["tasks"])) == {"timing",
                                                                                 "dr_multi"}
