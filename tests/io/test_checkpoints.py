"""The one checkpoint module: atomic writes of CPU tensors, reads that check the format."""

from collections import OrderedDict

import pytest
import torch
import yaml

from motorloop.io.checkpoints import STATE_DICT, load_checkpoint, save_checkpoint
from motorloop.models.controller import build_controller
from motorloop.pretrain.registry import model_specs
from motorloop.train import sac, supervised
from tests.conftest import ROOT

FORMAT = "motorloop-test-checkpoint-1"
COMMITTED = sorted((ROOT / "workflow/checkpoints").glob("**/*.pt"))


def _nested_state():
    return {"weights": torch.arange(6.0).reshape(2, 3),
            "optimizer": {"state": {0: {"step": torch.tensor(3.0), "exp_avg": torch.ones(3)}},
                          "param_groups": [{"lr": 1e-3, "params": [0]}]},
            "pair": (torch.zeros(2, dtype=torch.int64), 7), "curve": [0.5, 0.25], "name": "x"}


def test_a_nested_state_comes_back_as_it_was_saved_with_its_format_first(tmp_path):
    state = _nested_state()
    save_checkpoint(tmp_path / "c.pt", state, FORMAT)
    loaded = load_checkpoint(tmp_path / "c.pt", FORMAT)
    assert list(loaded) == ["format", *state]
    assert loaded["format"] == FORMAT
    assert torch.equal(loaded["weights"], state["weights"])
    adam = loaded["optimizer"]["state"][0]
    assert torch.equal(adam["step"], torch.tensor(3.0)) and torch.equal(adam["exp_avg"],
                                                                         torch.ones(3))
    assert loaded["optimizer"]["param_groups"] == [{"lr": 1e-3, "params": [0]}]
    assert isinstance(loaded["pair"], tuple) and loaded["pair"][1] == 7
    assert torch.equal(loaded["pair"][0], torch.zeros(2, dtype=torch.int64))
    assert loaded["curve"] == [0.5, 0.25] and loaded["name"] == "x"


def test_a_module_state_dict_keeps_its_type_and_versions(tmp_path):
    module = torch.nn.Linear(2, 3)
    save_checkpoint(tmp_path / "c.pt", {"model": module.state_dict()}, FORMAT)
    model = load_checkpoint(tmp_path / "c.pt", FORMAT)["model"]
    assert isinstance(model, OrderedDict)
    assert model._metadata == module.state_dict()._metadata
    torch.nn.Linear(2, 3).load_state_dict(model)


def test_tensors_are_written_as_detached_cpu_copies(tmp_path):
    weight = torch.ones(3, requires_grad=True)
    save_checkpoint(tmp_path / "c.pt", {"w": weight, "nested": [{"w": weight * 2}]}, FORMAT)
    loaded = load_checkpoint(tmp_path / "c.pt", FORMAT)
    for tensor in (loaded["w"], loaded["nested"][0]["w"]):
        assert tensor.device.type == "cpu" and not tensor.requires_grad


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device")
def test_cuda_tensors_are_written_on_the_cpu(tmp_path):
    save_checkpoint(tmp_path / "c.pt", {"w": torch.ones(3, device="cuda")}, FORMAT)
    raw = torch.load(tmp_path / "c.pt", weights_only=True)  # no map_location: as written
    assert raw["w"].device.type == "cpu" and torch.equal(raw["w"], torch.ones(3))


def test_a_state_with_its_own_format_is_refused(tmp_path):
    with pytest.raises(ValueError, match="format"):
        save_checkpoint(tmp_path / "c.pt", {"format": "other", "w": torch.ones(1)}, FORMAT)
    assert not (tmp_path / "c.pt").exists()


def test_missing_parent_folders_are_made(tmp_path):
    save_checkpoint(tmp_path / "a" / "b" / "c.pt", {"w": torch.ones(1)}, FORMAT)
    assert load_checkpoint(tmp_path / "a" / "b" / "c.pt", FORMAT)["w"].shape == (1,)


def test_a_file_of_another_format_is_a_value_error_naming_the_file_and_formats(tmp_path):
    path = tmp_path / "other.pt"
    save_checkpoint(path, {"w": torch.ones(1)}, "motorloop-other-1")
    with pytest.raises(ValueError, match="other.pt: not a test model") as info:
        load_checkpoint(path, (FORMAT, "motorloop-test-model-1"), "test model")
    message = str(info.value)
    assert f"{FORMAT} or motorloop-test-model-1" in message and "motorloop-other-1" in message


@pytest.mark.parametrize("content", [b"not a checkpoint", b""])
def test_a_file_that_is_no_checkpoint_is_a_value_error_naming_the_file(tmp_path, content):
    path = tmp_path / "junk.pt"
    path.write_bytes(content)
    with pytest.raises(ValueError, match="junk.pt: not a readable checkpoint"):
        load_checkpoint(path, FORMAT)


def test_a_missing_file_is_a_value_error_naming_it(tmp_path):
    with pytest.raises(ValueError, match="absent.pt: not a readable checkpoint"):
        load_checkpoint(tmp_path / "absent.pt", FORMAT)


@pytest.mark.parametrize("content", [[torch.ones(1)], {"w": torch.ones(1)}],
                         ids=["list", "dict-without-format"])
def test_a_torch_file_without_a_format_is_a_value_error_naming_the_file(tmp_path, content):
    path = tmp_path / "plain.pt"
    torch.save(content, path)
    with pytest.raises(ValueError, match="plain.pt: not a motorloop checkpoint"):
        load_checkpoint(path, FORMAT)


def test_a_bare_state_dict_loads_only_where_its_format_is_accepted(tmp_path):
    path = tmp_path / "bare.pt"
    weights = torch.nn.Linear(2, 1).state_dict()
    torch.save(weights, path)
    state = load_checkpoint(path, (FORMAT, STATE_DICT))
    assert state["format"] == STATE_DICT
    assert all(torch.equal(state["model"][k], v) for k, v in weights.items())
    torch.save({"w": torch.ones(1), "note": "not a tensor"}, path)
    with pytest.raises(ValueError, match="bare.pt: not a"):
        load_checkpoint(path, (FORMAT, STATE_DICT))


def _failing_save(obj, path, *args, **kwargs):
    """torch.save that dies half-way through its file, as a job killed while writing."""
    with open(path, "wb") as handle:
        handle.write(b"PK\x03\x04 half a zip archive")
    raise OSError("disk full")


def test_a_failed_write_leaves_the_previous_file_and_no_temporary_file(tmp_path, monkeypatch):
    path = tmp_path / "c.pt"
    save_checkpoint(path, {"w": torch.ones(2)}, FORMAT)
    monkeypatch.setattr(torch, "save", _failing_save)
    with pytest.raises(OSError, match="disk full"):
        save_checkpoint(path, {"w": torch.zeros(2)}, FORMAT)
    monkeypatch.undo()
    assert [p.name for p in tmp_path.iterdir()] == ["c.pt"]
    assert torch.equal(load_checkpoint(path, FORMAT)["w"], torch.ones(2))


def test_a_failed_first_write_leaves_no_file(tmp_path, monkeypatch):
    monkeypatch.setattr(torch, "save", _failing_save)
    with pytest.raises(OSError):
        save_checkpoint(tmp_path / "c.pt", {"w": torch.ones(2)}, FORMAT)
    assert list(tmp_path.iterdir()) == []


def test_every_committed_checkpoint_is_of_a_known_folder():
    assert COMMITTED and {p.parent.name for p in COMMITTED} <= {"pretrain", "musim"}


@pytest.mark.parametrize("path", [p for p in COMMITTED if p.parent.name == "pretrain"],
                         ids=lambda p: p.name)
def test_the_committed_pretrain_checkpoints_load_with_the_supervised_loader(path):
    raw = torch.load(path, map_location="cpu", weights_only=True)
    model = raw["meta"]["model"]
    spec = model_specs(yaml.safe_load((ROOT / "config.yaml").read_text())["pretrain"])[
        raw["meta"]["name"]]  # its size and task-net inputs
    controller = build_controller(n_units=spec.n_units, n_task_inputs=spec.n_task_inputs,
                                  task_hidden=model["task_hidden"],
                                  task_outputs=model["task_outputs"])
    state = supervised.load_checkpoint(path, controller)  # checks every shape
    assert state["format"] == supervised.CHECKPOINT_FORMAT
    controller.load_model_state_dict(state["model"], source=str(path))


@pytest.mark.parametrize("path", [p for p in COMMITTED if p.parent.name == "musim"],
                         ids=lambda p: p.name)
def test_the_committed_musim_controllers_load_with_the_sac_loaders(path):
    state = sac.load_checkpoint(path, (sac.MODEL_FORMAT,))
    assert state["format"] == sac.MODEL_FORMAT
    policy = sac.policy_from_checkpoint(path)
    assert policy.n_obs == state["dims"]["n_obs"]
    assert policy.n_actions == state["dims"]["n_actions"]
