"""The conditions of a lift block (motorloop.dtdm.conditions)."""

import numpy as np
import pytest

from motorloop.dtdm.conditions import ConditionDesign, condition_design
from motorloop.errors import InputError


def test_condition_labels_follow_the_paper_blocks(design):
    labels = design.label_trials(np.arange(1, 21))
    assert labels[0] == ""  # trial 1 belongs to no condition
    assert list(labels[1:4]) == ["pre_2_4"] * 3
    assert labels[10] == "rot_11"
    assert list(labels[17:]) == ["post_18_20"] * 3
    assert design.rotation == ("rot_11",)
    assert len(design.prepost) == 6


def test_overlapping_conditions_are_rejected():
    with pytest.raises(ValueError, match="overlap"):
        ConditionDesign.from_config(
            {"a": {"group": "pre", "trials": [2, 5]}, "b": {"group": "rot", "trials": [5, 5]}}, 20)


def test_a_design_without_a_rotation_condition_is_rejected():
    with pytest.raises(ValueError, match="at least one rot"):
        ConditionDesign.from_config({"a": {"group": "pre", "trials": [2, 5]}}, 20)


def test_a_bad_config_design_is_an_input_error_naming_the_key():
    with pytest.raises(InputError, match=r"config: dtdm.conditions: condition a: group must"):
        condition_design({"a": {"group": "during", "trials": [2, 5]}}, 20)
