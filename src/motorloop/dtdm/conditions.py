"""The conditions of a lift block: which trials are pre, rotation and post.

Per block of ``block_trials`` trials, each condition is a range of ``trial_in_block`` (pre 2-4,
5-7, 8-10; rotation 11; post 12-14, 15-17, 18-20). Trials outside every condition (trial 1 of
each block) are not analysed, and counted. "pre/post" pools every pre and post condition; "rot"
pools the rotation condition(s).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import numpy as np

from motorloop.errors import InputError

__all__ = ["GROUPS", "ConditionDesign", "condition_design"]

GROUPS = ("pre", "rot", "post")


@dataclasses.dataclass(frozen=True)
class ConditionDesign:
    """The conditions of one block: name, group (pre, rot, post) and trial_in_block range.

    Build it with :meth:`from_config` from ``{name: {group, trials: [first, last]}}``.
    """

    names: tuple[str, ...]
    groups: tuple[str, ...]
    first: tuple[int, ...]
    last: tuple[int, ...]
    block_trials: int

    @classmethod
    def from_config(cls, conditions: Mapping, block_trials: int) -> ConditionDesign:
        """Validate a config mapping: known groups, ranges inside the block, no overlaps."""
        if int(block_trials) != block_trials or block_trials < 2:
            raise ValueError(f"block_trials must be an integer >= 2, got {block_trials}")
        names, groups, first, last = [], [], [], []
        taken = np.zeros(int(block_trials) + 1, dtype=bool)
        for name, spec in conditions.items():
            group = spec["group"]
            lo, hi = (int(v) for v in spec["trials"])
            if group not in GROUPS:
                raise ValueError(f"condition {name}: group must be one of {GROUPS}, got {group!r}")
            if not 1 <= lo <= hi <= block_trials:
                raise ValueError(f"condition {name}: trials [{lo}, {hi}] must lie in "
                                 f"1..{block_trials}")
            if taken[lo:hi + 1].any():
                raise ValueError(f"condition {name}: trials [{lo}, {hi}] overlap another "
                                 "condition")
            taken[lo:hi + 1] = True
            names.append(str(name))
            groups.append(group)
            first.append(lo)
            last.append(hi)
        design = cls(tuple(names), tuple(groups), tuple(first), tuple(last), int(block_trials))
        if not design.rotation or not design.prepost:
            raise ValueError("conditions: need at least one rot and one pre or post condition")
        return design

    @property
    def rotation(self) -> tuple[str, ...]:
        return tuple(n for n, g in zip(self.names, self.groups) if g == "rot")

    @property
    def prepost(self) -> tuple[str, ...]:
        return tuple(n for n, g in zip(self.names, self.groups) if g != "rot")

    def group_of(self, name: str) -> str:
        return self.groups[self.names.index(name)]

    def label_trials(self, trial_in_block) -> np.ndarray:
        """Condition name of each trial ("" for a trial outside every condition)."""
        tib = np.asarray(trial_in_block)
        labels = np.full(tib.shape, "", dtype=object)
        for name, lo, hi in zip(self.names, self.first, self.last):
            labels[(tib >= lo) & (tib <= hi)] = name
        return labels.astype(str)


def condition_design(conditions: Mapping, block_trials: int) -> ConditionDesign:
    """The design of the config's ``dtdm.conditions`` and ``dtdm.block_trials``.

    Raises
    ------
    InputError
        Naming the config key ``dtdm.conditions`` and what is wrong with it.
    """
    try:
        return ConditionDesign.from_config(conditions, block_trials)
    except ValueError as exc:
        raise InputError("config", "dtdm.conditions", str(exc)) from exc
