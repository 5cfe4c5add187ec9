"""Model files: the one way every trainer writes and reads a checkpoint.

A checkpoint is a ``dict`` saved with :func:`torch.save` whose ``"format"`` entry names what it
holds (e.g. ``"motorloop-p1-checkpoint-1"``), so a file given in the wrong place fails with a
message naming the file instead of a shape error later. Writing is atomic (a temporary file in
the same folder, then a rename): a job killed while saving leaves the previous file intact.
Every tensor is written on the CPU, so a file saved on a GPU loads on any machine. Reading uses
``torch.load(weights_only=True)``, which unpickles tensors and plain containers only, never code.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import torch

from motorloop.device import to_cpu

__all__ = ["STATE_DICT", "load_checkpoint", "save_checkpoint"]

# The format of a bare model state_dict, as ``torch.save(module.state_dict())`` writes it: a
# dict of tensors without a "format" entry. A reader that accepts it gets it as
# ``{"format": STATE_DICT, "model": <the state_dict>}``.
STATE_DICT = "state_dict"


def save_checkpoint(path: str | os.PathLike, state: dict, format: str) -> None:
    """Write ``state`` with its ``format`` to ``path`` atomically, every tensor on the CPU.

    Parameters
    ----------
    path : path-like
        Destination; missing parent folders are made.
    state : dict
        What the file holds: tensors, numbers, strings and (nested) lists, tuples and dicts of
        them, as ``torch.load(weights_only=True)`` reads back. Must not have a ``"format"`` key.
    format : str
        The file's format name, checked by :func:`load_checkpoint`; the file's first entry.
    """
    if "format" in state:
        raise ValueError("save_checkpoint: state has its own 'format' entry; pass format=")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        torch.save({"format": format, **to_cpu(state)}, tmp)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)  # a half-written file must not be mistaken for a checkpoint
        raise


def load_checkpoint(path: str | os.PathLike, formats: str | Sequence[str],
                    what: str = "motorloop checkpoint") -> dict:
    """Read a checkpoint of one of ``formats`` (``weights_only=True``, tensors on the CPU).

    Parameters
    ----------
    path : path-like
        The file.
    formats : str or sequence of str
        The accepted values of its ``"format"`` entry; :data:`STATE_DICT` among them accepts a
        bare model state_dict too.
    what : str
        What the file should be, for the error message (e.g. ``"µSim SAC model"``).

    Returns
    -------
    dict
        The saved state, ``"format"`` included (a bare state_dict under ``"model"``).

    Raises
    ------
    ValueError
        If the file is missing, unreadable, or not of one of ``formats``; the message names the
        file.
    """
    path = Path(path)
    formats = (formats,) if isinstance(formats, str) else tuple(formats)
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises several types for missing or unreadable files
        raise ValueError(f"{path}: not a readable checkpoint ({exc})") from exc
    if STATE_DICT in formats and _is_state_dict(state):
        return {"format": STATE_DICT, "model": state}
    if not isinstance(state, dict) or state.get("format") not in formats:
        found = state.get("format") if isinstance(state, dict) else type(state).__name__
        raise ValueError(f"{path}: not a {what} (format {' or '.join(formats)}; "
                         f"the file has {found!r})")
    return state


def _is_state_dict(state: object) -> bool:
    return (isinstance(state, dict) and bool(state) and "format" not in state
            and all(isinstance(v, torch.Tensor) for v in state.values()))
