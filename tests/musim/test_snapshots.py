"""The reaching µSim's snapshots file: written as a motorloop checkpoint of its own format, read
back into copies of the trained policy, and refused with the file named."""

import pytest
import torch
import xarray as xr

from motorloop.errors import InputError
from motorloop.io.checkpoints import load_checkpoint, save_checkpoint
from motorloop.models.musim_controller import MuSimPolicy
from motorloop.musim.snapshots import SNAPSHOTS_FORMAT, load_snapshot_policies, save_snapshots


def _policy(seed, n_rnn=6):
    return MuSimPolicy(4, 3, n_ff=8, n_rnn=n_rnn, seed=seed)


def _curves(eval_mse):
    return xr.Dataset({"eval_mse": ("round", eval_mse)})


def test_the_snapshots_come_back_as_the_policies_kept(tmp_path):
    path = tmp_path / "snapshots.pt"
    kept = {2: _policy(1).state_dict(), 1: _policy(2).state_dict()}
    save_snapshots(path, kept, _curves([9.0, 4.0, 1.0]))
    state = load_checkpoint(path, SNAPSHOTS_FORMAT)
    assert state["format"] == "motorloop-musim-snapshots-1"
    assert state["rounds"] == [1, 2] and state["eval_mse"] == [9.0, 4.0]
    assert not list(tmp_path.glob(".*.tmp"))  # written through a temporary file
    base = _policy(3)
    policies = load_snapshot_policies(base, path)
    assert [rnd for rnd, _ in policies] == [1, 2]
    for rnd, policy in policies:
        assert policy is not base
        assert all(torch.equal(v, kept[rnd][k]) for k, v in policy.state_dict().items())


def test_another_file_or_other_networks_are_refused_naming_the_file(tmp_path):
    other = tmp_path / "model.pt"
    save_checkpoint(other, {"rounds": []}, "motorloop-musim-model-1")
    with pytest.raises(InputError, match=rf"^{other}: format: .*not a µSim snapshot file"):
        load_snapshot_policies(_policy(3), other)
    path = tmp_path / "snapshots.pt"
    save_snapshots(path, {1: _policy(1, n_rnn=5).state_dict()}, _curves([2.0, 1.0]))
    with pytest.raises(InputError, match=rf"^{path}: policies\[round 1\]: "):
        load_snapshot_policies(_policy(3), path)
