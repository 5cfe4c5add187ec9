"""P1's controllers and what they do (motorloop.pretrain.controllers, .evaluation): built from a
spec and seed, started from a parent, trained to a checkpoint, loaded back, evaluated."""

import copy

import numpy as np
import pytest
import torch
import yaml
from tests.conftest import ROOT

from motorloop.errors import InputError
from motorloop.pretrain.conditions import evaluation_conditions
from motorloop.pretrain.controllers import (
    check_pretrained,
    checkpoint_meta,
    load_model,
    load_parent,
    group_options,
    new_controller,
    training_member,
)
from motorloop.pretrain.evaluation import behaviour_on_test_sets, recorded_task_activity
from motorloop.pretrain.registry import model_specs, task_settings
from motorloop.train.supervised import save_checkpoint, train_group


@pytest.fixture
def p1():
    p1 = yaml.safe_load((ROOT / "config.yaml").read_text())["pretrain"]
    p1["model"]["n_units"] = 12
    p1["tasks"]["densities"] = {"dense": 35.0}
    p1["evaluation"].update(n_random=5, rtt_sequences=3)
    return p1


def _state(controller):
    return {k: v.clone() for k, v in controller.model_state_dict().items()}


def _equal(a: dict, b: dict, prefix="") -> bool:
    names = [k for k in a if k.startswith(prefix)]
    return bool(names) and all(torch.equal(a[k], b[k]) for k in names)


def _train(p1, name, n_batches, path, controller=None, seed=7):
    """Train model ``name`` for ``n_batches`` of 4 trials (a group of one, resuming from
    ``path``'s running group checkpoint) and write its model file ``path``; its curves."""
    spec = model_specs(p1)[name]
    training = copy.deepcopy(p1["training"])
    training["tasks"][spec.task] = {"n_batches": n_batches, "batch_size": 4}
    tasks = task_settings(spec, p1["tasks"])
    controller = controller or new_controller(spec, p1["model"], seed)
    member = training_member(spec, controller, tasks, training, p1["model"]["dt_s"], seed,
                             checkpoint_meta(spec, p1["model"], tasks))
    options, loss_options = group_options(training, n_batches, spec.trainable)
    trained = train_group([member], options, loss_options,
                          checkpoint=path.with_suffix(".group.pt"))[name]
    save_checkpoint(path, trained.checkpoint)
    return trained.curves


def test_a_controller_is_its_seeds_and_has_its_specs_shape(p1):
    specs = model_specs(p1)
    a, b = (new_controller(specs["sr_dense"], p1["model"], 3) for _ in range(2))
    other = new_controller(specs["sr_dense"], p1["model"], 4)
    assert _equal(_state(a), _state(b))
    assert not torch.equal(a.rnn.w_rec, other.rnn.w_rec)
    assert tuple(a.rnn.w_rec.shape) == (12, 12)
    dr = new_controller(specs["dr_single_sr_dense"], p1["model"], 3)
    assert dr.task_net.hidden.weight.shape[1] == 6 == specs["dr_single_sr_dense"].n_task_inputs
    assert a.task_net.hidden.weight.shape[1] == 4


def test_nothing_to_train_leaves_the_fresh_model_as_the_checkpoint(p1, tmp_path):
    spec = model_specs(p1)["sr_dense"]
    fresh = new_controller(spec, p1["model"], 7)
    curves = _train(p1, "sr_dense", 0, tmp_path / "m.pt")
    assert curves.sizes["batch"] == 0
    saved = torch.load(tmp_path / "m.pt", weights_only=True)
    assert saved["batch"] == 0 and saved["meta"]["name"] == "sr_dense"
    loaded = load_model(tmp_path / "m.pt", spec, p1["model"], 7)
    assert _equal(_state(loaded), _state(fresh)) and not loaded.training


def test_training_resumes_its_checkpoint_to_the_same_model(p1, tmp_path):
    straight = _train(p1, "co_single", 3, tmp_path / "straight.pt")
    _train(p1, "co_single", 2, tmp_path / "resumed.pt")
    resumed = _train(p1, "co_single", 3, tmp_path / "resumed.pt")
    assert resumed["loss"].values.tolist() == straight["loss"].values.tolist()
    a, b = (torch.load(tmp_path / f, weights_only=True) for f in ("straight.pt", "resumed.pt"))
    assert a["batch"] == b["batch"] == 3 and _equal(a["model"], b["model"])


def test_a_child_with_another_task_net_keeps_its_own(p1, tmp_path):
    specs = model_specs(p1)
    _train(p1, "sr_dense", 1, tmp_path / "sr.pt")
    parent = torch.load(tmp_path / "sr.pt", weights_only=True)["model"]
    dr = new_controller(specs["dr_single_sr_dense"], p1["model"], 1)
    fresh = _state(dr)
    load_parent(dr, tmp_path / "sr.pt", specs["dr_single_sr_dense"])
    assert _equal(_state(dr), parent, "rnn.")
    assert _equal(_state(dr), fresh, "task_net.")  # 6 inputs: the parent's 4-input net won't fit
    co = new_controller(specs["co_tuned"], p1["model"], 1)
    load_parent(co, tmp_path / "sr.pt", specs["co_tuned"])
    assert _equal(_state(co), parent, "task_net.") and _equal(_state(co), parent, "rnn.")


def test_a_parent_of_another_size_is_refused_naming_its_file(p1, tmp_path):
    _train(p1, "sr_dense", 0, tmp_path / "sr.pt")
    spec = model_specs({**p1, "model": {**p1["model"], "n_units": 16}})["co_tuned"]
    with pytest.raises(InputError, match=r"sr\.pt: model: .*rnn\..* has shape"):
        load_parent(new_controller(spec, p1["model"] | {"n_units": 16}, 0), tmp_path / "sr.pt",
                    spec)


def test_a_committed_checkpoint_of_another_seed_is_refused(p1, tmp_path):
    spec = model_specs(p1)["sr_dense"]
    _train(p1, "sr_dense", 0, tmp_path / "sr.pt")
    controller = new_controller(spec, p1["model"], 7)
    tasks = task_settings(spec, p1["tasks"])
    meta = checkpoint_meta(spec, p1["model"], tasks)
    assert set(meta) == {"model", "task", "seed", "name"}
    assert check_pretrained(tmp_path / "sr.pt", controller, meta)["batch"] == 0
    with pytest.raises(InputError, match=r"sr\.pt: meta\.seed: the checkpoint was trained with "
                                         r"0, this run has 5"):
        check_pretrained(tmp_path / "sr.pt", controller, {**meta, "seed": 5})
    with pytest.raises(InputError, match=r"sr\.pt: meta\.task: "):
        check_pretrained(tmp_path / "sr.pt", controller, {**meta, "task": {}})


def test_a_model_file_of_another_shape_is_refused_naming_it(p1, tmp_path):
    specs = model_specs(p1)
    _train(p1, "dr_single_scratch", 0, tmp_path / "dr.pt")
    with pytest.raises(InputError, match=r"dr\.pt: model: .*task_net.* has shape"):
        load_model(tmp_path / "dr.pt", specs["co_single"], p1["model"], 0)


def test_the_behaviour_labels_each_condition_with_its_test_set(p1):
    spec = model_specs(p1)["co_single"]
    controller = new_controller(spec, p1["model"], 0).eval()
    ds = behaviour_on_test_sets(controller, spec, {"co": 1, "random": 2}, p1["tasks"],
                                p1["evaluation"], p1["model"]["dt_s"])
    sets = ds["test_set"].values.tolist()
    assert sets == ["co"] * 8 + ["random"] * 5
    assert (ds.attrs["model"], ds.attrs["family"], ds.attrs["task"]) == ("co_single", "CO",
                                                                           "co_single")
    assert np.isfinite(ds["endpoint_error"].values).all()


def test_the_activity_is_on_the_recordings_grid_and_labelled_as_a_session(p1):
    spec = model_specs(p1)["co_tuned"]
    evaluation = p1["evaluation"]
    controller = new_controller(spec, p1["model"], 0).eval()
    ds = recorded_task_activity(controller, spec, p1["tasks"], evaluation,
                                p1["model"]["dt_s"], 3)
    low, high = evaluation["windows_s"]["co"]
    step = evaluation["step_s"]
    np.testing.assert_allclose(ds["time"].values,
                               low + step / 2 + step * np.arange(round((high - low) / step)))
    assert ds["rates"].dims == ("condition", "time", "unit") and ds.sizes["unit"] == 12
    assert ds.sizes["condition"] == 8
    assert {k: ds.attrs[k] for k in ("model", "task", "session", "subject")} == {
        "model": "co_tuned", "task": "co", "session": "co_tuned", "subject": "model"}


def test_rtt_activity_starts_at_the_first_target_and_ends_with_the_shortest_sequence(p1):
    spec = model_specs(p1)["rtt_scratch_s0"]
    evaluation, dt = p1["evaluation"], p1["model"]["dt_s"]
    ds = recorded_task_activity(new_controller(spec, p1["model"], 0).eval(), spec, p1["tasks"],
                                evaluation, dt, 3)
    conditions, timing = evaluation_conditions("rtt", p1["tasks"], evaluation, dt, 3,
                                               evaluation["timing"])
    shortest = float(conditions.durations.sum(1).min()) + timing.hold_s
    assert ds["time"].attrs["align_event"] == "go_cue_time"
    assert ds["time"].values[0] == pytest.approx(evaluation["step_s"] / 2)
    assert ds["time"].values[-1] < shortest and ds.sizes["condition"] == 3
