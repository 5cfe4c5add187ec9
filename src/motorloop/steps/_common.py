"""Helpers every step module shares: seeds per named item and provenance attributes."""

from __future__ import annotations

import zlib
from pathlib import Path

import numpy as np

from motorloop.io.artifacts import provenance


def seed_for(base: int, *names: str) -> int:
    """A stable seed per named item: the same name always gets the same stream."""
    return int(np.random.SeedSequence([base, *(zlib.crc32(n.encode()) for n in names)])
               .generate_state(1)[0])


def attrs_for(rule: str, params: dict, inputs) -> dict:
    """Provenance attributes of a rule's output (inputs that exist are hashed)."""
    return provenance(rule, params, [p for p in inputs if Path(p).is_file()],
                      code_version=params.get("code", ""))
