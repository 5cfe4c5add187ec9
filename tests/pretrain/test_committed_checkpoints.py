"""The committed P1 checkpoints of the default profile: one for every model, each trained with
the default settings for its table's budget (so that ``use_pretrained: true`` runs the same
models as ``use_pretrained: false`` would train)."""

import numpy as np
import pytest
import yaml
from tests.conftest import ROOT

from motorloop.pretrain.controllers import MATCHING_META, checkpoint_meta
from motorloop.pretrain.registry import model_specs, task_settings
from motorloop.train.supervised import load_checkpoint

P1 = yaml.safe_load((ROOT / "config.yaml").read_text())["pretrain"]
SPECS = model_specs(P1)


def test_every_model_of_the_default_profile_has_a_committed_checkpoint():
    assert P1["use_pretrained"] and P1["pretrained_batches"] == 0
    assert set(P1["pretrained"]) == set(SPECS)


@pytest.mark.parametrize("name", sorted(SPECS))
def test_a_committed_checkpoint_has_the_default_settings_and_its_tables_budget(name):
    spec = SPECS[name]
    state = load_checkpoint(ROOT / P1["pretrained"][name])
    meta = checkpoint_meta(spec, P1["model"], task_settings(spec, P1["tasks"]))
    assert {k: state["meta"][k] for k in MATCHING_META} == {k: meta[k] for k in MATCHING_META}
    block = P1["training"]["tasks"][spec.task]
    assert state["batch"] == block["n_batches"] == len(state["curves"]["loss"])
    assert set(state["curves"]["n_trials"]) == {block["batch_size"]}
    assert np.isfinite(state["curves"]["loss"]).all()
