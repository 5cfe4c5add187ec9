"""P3 robot (motorloop.dtdm.robot): the config's lift environment and the prior policies file."""

import re

import pytest
import torch

from motorloop.dtdm.robot import PRIORS_FORMAT, lift_env, load_priors, save_priors, train_priors
from motorloop.envs.lift import OBS_DIM
from motorloop.errors import InputError
from motorloop.io.checkpoints import save_checkpoint
from motorloop.train.prior_policy import GaussianPolicy


def _priors():
    torch.manual_seed(0)
    return [GaussianPolicy(torch.zeros(OBS_DIM), torch.ones(OBS_DIM), hidden=8),
            GaussianPolicy(torch.zeros(OBS_DIM), torch.ones(OBS_DIM), hidden=[8, 4],
                           squash=True)]


def test_the_environment_has_the_configs_block_and_com(config):
    env = lift_env(config["dtdm"]["robot"]["env"], com_offset=0.08)
    assert env.com_offset == 0.08
    assert tuple(env.block.half_size) == tuple(config["dtdm"]["robot"]["env"]["block_half_size_m"])


def test_priors_come_back_from_their_file_with_the_same_outputs(tmp_path):
    priors, path = _priors(), tmp_path / "priors.pt"
    save_priors(path, priors, "behaviour_cloning")
    back = load_priors(path)
    obs = torch.randn(3, OBS_DIM)
    assert len(back) == 2
    for ours, theirs in zip(priors, back):
        torch.testing.assert_close(theirs(obs), ours(obs), rtol=0, atol=0)
    assert [bool(p.squash) for p in back] == [False, True]
    assert torch.load(path, weights_only=True)["format"] == PRIORS_FORMAT


@pytest.mark.parametrize("write", [
    # the layout before the format entry: a bare list of state dicts
    lambda path, priors: torch.save([p.state_dict() for p in priors], path),
    lambda path, priors: save_checkpoint(path, {"priors": []}, format="motorloop-p1-checkpoint-1"),
    lambda path, priors: save_checkpoint(path, {"priors": [{"w": torch.zeros(2)}]},
                                         format=PRIORS_FORMAT),
])
def test_a_file_of_another_format_or_content_fails_naming_the_file(tmp_path, write):
    path = tmp_path / "wrong.pt"
    write(path, _priors())
    with pytest.raises(ValueError, match=re.escape(str(path))):
        load_priors(path)


def test_an_unknown_method_is_a_config_error_before_any_training(config):
    with pytest.raises(InputError, match="dtdm.robot.priors.method.*behaviour_cloning"):
        train_priors(config["dtdm"]["robot"]["env"], {**config["dtdm"]["robot"]["priors"], "method": "ppo"}, 0)
