"""P1's condition sets and samplers (motorloop.pretrain.conditions): sizes, layouts, seeds."""

import numpy as np
import pytest
import yaml
from tests.conftest import ROOT

from motorloop.errors import InputError
from motorloop.pretrain.conditions import (
    NO_DELAY_S,
    co_conditions,
    dr_conditions,
    evaluation_conditions,
    joint_grid_conditions,
    layout_error,
    training_sampler,
    trial_timing,
)
from motorloop.pretrain.registry import model_specs

DT = 0.01


@pytest.fixture
def p1():
    p1 = yaml.safe_load((ROOT / "config.yaml").read_text())["pretrain"]
    p1["tasks"]["densities"] = {"dense": 35.0, "sparse": 50.0}
    return p1


def test_a_layout_error_names_the_config_key():
    with pytest.raises(InputError) as err, layout_error("pretrain.tasks.co_single"):
        raise ValueError("target 3 lies outside the workspace")
    assert str(err.value) == "config: pretrain.tasks.co_single: target 3 lies outside the workspace"


def test_a_layout_error_passes_an_input_error_and_other_errors_unchanged():
    original = InputError("some.nc", "rates", "too few units")
    with pytest.raises(InputError) as err, layout_error("pretrain.tasks.co_single"):
        raise original
    assert err.value is original
    with pytest.raises(KeyError), layout_error("pretrain.tasks.co_single"):
        raise KeyError("radii_m")


def test_centre_out_has_one_condition_per_centre_radius_and_direction(p1):
    single = co_conditions(p1["tasks"]["co_single"])
    assert len(single) == 8 and single.kind == "single"
    np.testing.assert_allclose(np.linalg.norm(single.targets[:, 0] - single.start, axis=-1),
                               0.12, atol=1e-9)
    multi = co_conditions(p1["tasks"]["co_multi"], "pretrain.tasks.co_multi")
    assert len(multi) == 4 * 3 * 8
    np.testing.assert_allclose(multi.durations, p1["tasks"]["co_multi"]["reach_s"])


def test_double_reach_pairs_every_two_distinct_targets_of_a_ring(p1):
    single = dr_conditions(p1["tasks"]["dr_single"], "pretrain.tasks.dr_single")
    assert len(single) == 6 * 5 and single.kind == "double"  # 60 deg: 6 targets, 30 pairs
    assert single.targets.shape == (30, 2, 2)
    layout = {**p1["tasks"]["dr_single"], "radii_m": [0.6]}
    with pytest.raises(InputError, match=r"^config: pretrain\.tasks\.dr_multi: .*outside"):
        dr_conditions(layout, "pretrain.tasks.dr_multi")


def test_a_sparser_joint_grid_has_fewer_reaches(p1):
    dense = joint_grid_conditions(p1["tasks"], "dense", DT)
    sparse = joint_grid_conditions(p1["tasks"], "sparse", DT)
    assert 0 < len(sparse) < len(dense)
    # every pair of grid points at every speed: the labels end in the speed
    speeds = p1["tasks"]["speeds_m_s"]
    assert len(dense) % len(speeds) == 0
    assert {label.rsplit("@", 1)[1] for label in dense.labels} == {f"{s:g}" for s in speeds}
    distance = np.linalg.norm(dense.targets[:, 0] - dense.start, axis=-1)
    low, high = p1["tasks"]["distance_range_m"]
    assert np.all((distance >= low) & (distance <= high))


def test_trial_timing_takes_the_block_or_an_override(p1):
    block = p1["tasks"]["timing"]
    timing = trial_timing(block, DT)
    assert (timing.target_on_s, timing.delay_s, timing.hold_s, timing.gap_s) == (
        tuple(block["target_on_s"]), tuple(block["delay_s"]), block["hold_s"], 0.0)
    no_delay = trial_timing(block, DT, delay=NO_DELAY_S, gap_s=0.2)
    assert no_delay.delay_s == (0.0, 0.0) and no_delay.gap_s == 0.2 and no_delay.dt == DT


def test_a_sampler_without_batch_size_gives_every_condition_once_in_order(p1):
    spec = model_specs(p1)["co_multi"]
    sample = training_sampler(spec, p1["tasks"], {"batch_size": None}, DT)
    batch = sample(np.random.default_rng(0))
    assert batch.condition.tolist() == list(range(4 * 3 * 8))
    assert batch.catch.sum() == round(p1["tasks"]["catch_fraction"] * batch.n_trials)


def test_a_sampler_draws_its_batch_size_the_same_for_the_same_stream(p1):
    spec = model_specs(p1)["co_single"]
    sample = training_sampler(spec, p1["tasks"], {"batch_size": 20}, DT)
    a, b = sample(np.random.default_rng(3)), sample(np.random.default_rng(3))
    assert a.n_trials == 20 and np.array_equal(a.condition, b.condition)
    assert np.array_equal(a.task_input, b.task_input)
    assert a.catch.sum() == 2  # catch_fraction 0.1 of 20 trials


def test_double_reach_training_has_no_catch_trials(p1):
    spec = model_specs(p1)["dr_single_scratch"]
    batch = training_sampler(spec, p1["tasks"], {"batch_size": 40}, DT)(
        np.random.default_rng(0))
    assert batch.n_trials == 40 and not batch.catch.any()
    assert batch.task_input.shape[-1] == spec.n_task_inputs


def test_rtt_training_draws_fresh_sequences_without_a_delay(p1):
    spec = model_specs(p1)["rtt_scratch_s0"]
    sample = training_sampler(spec, p1["tasks"], {"batch_size": 5}, DT)
    a, b = sample(np.random.default_rng(0)), sample(np.random.default_rng(1))
    assert a.n_trials == 5 and a.targets.shape[1] == p1["tasks"]["rtt"]["n_targets"]
    assert not np.allclose(a.targets, b.targets)
    # no delay: GO comes at target onset
    assert np.array_equal(a.go_step, a.target_on_step)
    one = training_sampler(spec, p1["tasks"], {"batch_size": None}, DT)(
        np.random.default_rng(0))
    assert one.n_trials == 1


@pytest.mark.parametrize("name", ["grid", "cartesian", "random", "co", "dr", "rtt"])
def test_every_test_set_is_the_same_for_the_same_seed(name, p1):
    args = (name, p1["tasks"], p1["evaluation"], DT)
    (a, timing), (b, _) = (evaluation_conditions(*args, 5, p1["evaluation"]["timing"])
                           for _ in range(2))
    assert len(a) > 0 and np.array_equal(a.targets, b.targets) and a.labels == b.labels
    assert timing.target_on_s == tuple(p1["evaluation"]["timing"]["target_on_s"])


def test_the_random_test_sets_follow_the_seed_and_the_fixed_ones_do_not(p1):
    def targets(name, seed):
        return evaluation_conditions(name, p1["tasks"], p1["evaluation"], DT, seed,
                                     p1["tasks"]["timing"])[0].targets

    for name in ("random", "rtt"):
        assert not np.allclose(targets(name, 0), targets(name, 1)), name
    for name in ("grid", "cartesian", "co", "dr"):
        assert np.array_equal(targets(name, 0), targets(name, 1)), name


def test_the_test_sets_have_their_configured_sizes(p1):
    evaluation, tasks = p1["evaluation"], p1["tasks"]

    def size(name):
        return len(evaluation_conditions(name, tasks, evaluation, DT, 0, tasks["timing"])[0])

    assert size("random") == evaluation["n_random"]
    assert size("rtt") == evaluation["rtt_sequences"]
    assert size("co") == tasks["co_single"]["n_directions"]
    dr = evaluation["dr_conditions"]
    assert size("dr") == dr["n_directions"] * len(dr["separations_deg"])
    assert size("grid") == len(joint_grid_conditions(tasks, "dense", DT))


def test_the_rtt_test_set_has_no_delay_and_the_rtt_gap(p1):
    _, timing = evaluation_conditions("rtt", p1["tasks"], p1["evaluation"], DT, 0,
                                      p1["evaluation"]["timing"])
    assert timing.delay_s == (0.0, 0.0) and timing.gap_s == p1["tasks"]["rtt"]["gap_s"]
    assert timing.hold_s == p1["evaluation"]["timing"]["hold_s"]


def test_an_unknown_test_set_and_a_bad_dr_layout_are_refused(p1):
    with pytest.raises(ValueError, match="unknown test set 'spiral'"):
        evaluation_conditions("spiral", p1["tasks"], p1["evaluation"], DT, 0,
                              p1["tasks"]["timing"])
    evaluation = {**p1["evaluation"],
                  "dr_conditions": {**p1["evaluation"]["dr_conditions"], "radius_m": 0.6}}
    with pytest.raises(InputError, match=r"^config: pretrain\.evaluation\.dr_conditions: "):
        evaluation_conditions("dr", p1["tasks"], evaluation, DT, 0, p1["tasks"]["timing"])
