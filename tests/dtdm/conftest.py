"""Fixtures of the P3 tests."""

import pytest
import yaml
from tests.conftest import ROOT

from motorloop.dtdm.conditions import ConditionDesign


@pytest.fixture(scope="module")
def design():
    """The condition design of config.yaml."""
    cfg = yaml.safe_load((ROOT / "config.yaml").read_text())["dtdm"]
    return ConditionDesign.from_config(cfg["conditions"], cfg["block_trials"])
