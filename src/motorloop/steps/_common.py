"""Helpers every step module shares: seeds per named item and provenance attributes."""

from __future__ import annotations

import zlib
from pathlib import Path

import numpy as np
import pandas as pd

from motorloop.io.artifacts import provenance


def seed_for(base: int, *names: str) -> int:
    """A stable seed per named item: the same name always gets the same stream."""
    return int(np.random.SeedSequence([base, *(zlib.crc32(n.encode()) for n in names)])
               .generate_state(1)[0])


def attrs_for(rule: str, params: dict, inputs) -> dict:
    """Provenance attributes of a rule's output (inputs that exist are hashed)."""
    return provenance(rule, params, [p for p in inputs if Path(p).is_file()],
                      code_version=params.get("code", ""))


def across_subject_means(pairs: pd.DataFrame) -> dict[str, pd.Series]:
    """Per subject: each of its sessions' mean score against the other subjects' sessions.

    ``pairs`` has one row per session pair (columns ``a``, ``b``, ``subject_a``, ``subject_b``,
    ``score``), as ``compare_session_pairs`` writes it; this is the Monkey row of P1 Table 3.
    """
    across = pairs[pairs.subject_a != pairs.subject_b]
    means = {}
    for subject in sorted(set(across.subject_a) | set(across.subject_b)):
        mine = across[(across.subject_a == subject) | (across.subject_b == subject)]
        session = np.where(mine.subject_a == subject, mine.a, mine.b)
        means[subject] = mine.groupby(session)["score"].mean()
    return means
