"""`motorloop inspect` on NetCDF artifacts and on the workflow's .pt checkpoints."""

import json
import pathlib

import numpy as np
import pytest
import torch
import xarray as xr

from motorloop.cli import main
from motorloop.io.artifacts import provenance, write_artifact
from tests.conftest import ROOT

CHECKPOINTS = ROOT / "workflow/checkpoints"


def _inspect(path, capsys):
    assert main(["inspect", str(path)]) == 0
    return json.loads(capsys.readouterr().out)


def test_a_p1_checkpoint_shows_its_batches_meta_curves_and_tensor_shapes(capsys):
    shown = _inspect(CHECKPOINTS / "pretrain/sr_dense.pt", capsys)
    assert shown["format"] == "motorloop-p1-checkpoint-1"
    assert shown["counters"] == {"batch": 2000}  # the committed SR Dense (its README)
    assert shown["meta"]["name"] == "sr_dense" and shown["meta"]["model"]["n_units"] == 100
    model = shown["contents"]["model"]
    assert model["rnn.w_rec"] == "float32 [100, 100]"
    assert model["task_net.output.weight"] == "float32 [12, 64]"
    assert shown["contents"]["curves"]["loss"]["length"] == 2000
    # 10 model tensors, and Adam's step, exp_avg and exp_avg_sq for each of its 9 parameters
    assert shown["tensors"]["count"] == 10 + 9 * 3
    assert len(shown["content_sha256"]) == 64


def test_a_p2_controller_shows_its_rounds_and_only_its_policy(capsys):
    shown = _inspect(CHECKPOINTS / "musim/musim.pt", capsys)
    assert shown["format"] == "motorloop-p2-sac-model-1"
    assert shown["counters"] == {"round": 400}
    assert shown["meta"]["controller"] == "musim"
    policy = shown["contents"]["agent"]["policy"]
    assert policy["rnn.weight_hh_l0"] == "float32 [256, 256]"
    # 33 observations -> 256 -> RNN 256 -> mean and log-std of 6 actions, and the action range
    n_obs, n_hidden, n_actions = 33, 256, 6
    elements = (2 * n_actions + n_hidden * (n_obs + 1) + 2 * n_hidden * (n_hidden + 1)
                + 2 * n_actions * (n_hidden + 1))
    assert shown["tensors"] == {"count": 12, "elements": elements}


def test_a_bare_list_of_state_dicts_is_summarised_item_by_item(tmp_path, capsys):
    # the robot's prior policies: torch.save([policy.state_dict() for policy in priors])
    path = tmp_path / "priors.pt"
    torch.save([{"w": torch.zeros(3, 4)}, {"w": torch.zeros(3, 4, dtype=torch.float64)}], path)
    shown = _inspect(path, capsys)
    assert shown["format"] is None and shown["counters"] == {} and shown["meta"] == {}
    assert shown["contents"] == [{"w": "float32 [3, 4]"}, {"w": "float64 [3, 4]"}]
    assert shown["tensors"] == {"count": 2, "elements": 24}


def test_a_long_list_is_shown_as_its_length_and_ends(tmp_path, capsys):
    path = tmp_path / "snapshots.pt"
    torch.save({"rounds": list(range(10, 210, 10)), "eval_mse": [1.0] * 19 + [0.5]}, path)
    shown = _inspect(path, capsys)
    assert shown["counters"] == {"rounds": {"length": 20, "first": 10, "last": 200}}
    assert shown["contents"]["eval_mse"] == {"length": 20, "first": 1.0, "last": 0.5}


@pytest.mark.parametrize("content, reason", [
    (b"not a checkpoint", "Unsupported operand 110"),
    (b"", "EOFError"),
    (None, "Unsupported global: GLOBAL pathlib.PosixPath was not an allowed global by default"),
])
def test_an_unreadable_checkpoint_is_one_line_and_exit_one(tmp_path, capsys, content, reason):
    path = tmp_path / "bad.pt"
    if content is None:  # an object that only an unsafe load (weights_only=False) rebuilds
        torch.save({"path": pathlib.Path("x")}, path)
    else:
        path.write_bytes(content)
    assert main(["inspect", str(path)]) == 1
    err = capsys.readouterr().err
    assert err == f"motorloop: error: {path}: file: not a readable torch checkpoint ({reason})\n"


def test_a_missing_checkpoint_is_one_line(tmp_path, capsys):
    assert main(["inspect", str(tmp_path / "none.pt")]) == 1
    assert capsys.readouterr().err == f"motorloop: error: {tmp_path / 'none.pt'}: file: not found\n"


def test_a_netcdf_artifact_shows_its_dims_variables_and_provenance(tmp_path, capsys):
    ds = xr.Dataset({"rates": (("condition", "time"), np.zeros((2, 3)))})
    path = write_artifact(ds, tmp_path / "a.nc", provenance("a_rule"))
    shown = _inspect(path, capsys)
    assert shown["dims"] == {"condition": 2, "time": 3}
    assert shown["variables"] == {"rates": ["condition", "time"]}
    assert shown["attrs"]["rule"] == "a_rule"
