"""The torch device of the P1 rules (config ``device``) and device-independent random draws.

A run on a GPU must draw the same numbers as a run on the CPU: every random draw comes from a
CPU ``torch.Generator`` (a CUDA tensor cannot be drawn from one, and CUDA's own generators give
other numbers) and is moved to the device afterwards. Checkpoints hold CPU tensors only, so a
model trained on a GPU loads on a machine without one.
"""

from __future__ import annotations

import re

import torch

from motorloop.errors import InputError

# cpu, cuda (the current CUDA device) or cuda:N. Other torch backends (mps, xpu) are not offered:
# MotorNet and these models are checked on CPU and CUDA only.
DEVICE_PATTERN = r"cpu|cuda(:[0-9]+)?"


def resolve_device(name, source="config", key="device") -> torch.device:
    """The torch device named by config value ``name``, checked against this machine.

    Raises
    ------
    InputError
        Naming ``source`` and ``key``, for a name that is not cpu, cuda or cuda:N, or a CUDA
        device that this machine does not have.
    """
    if not (isinstance(name, str) and re.fullmatch(DEVICE_PATTERN, name)):
        raise InputError(source, key, f"unknown device {name!r}; use cpu, cuda or cuda:N")
    device = torch.device(name)
    if device.type != "cuda":
        return device
    if not torch.cuda.is_available():
        raise InputError(source, key, f"{name} requested but this machine has no CUDA device; "
                         "use device: cpu")
    count = torch.cuda.device_count()
    if device.index is not None and device.index >= count:
        raise InputError(source, key, f"{name} requested but this machine has {count} CUDA "
                         f"device(s), cuda:0 to cuda:{count - 1}")
    return device


def randn(shape, generator: torch.Generator | None, device=None,
          dtype=torch.float32) -> torch.Tensor:
    """Standard normal draws from a CPU ``generator``, then moved to ``device``.

    The numbers, and the generator's state afterwards, are the same whatever the device.
    """
    return torch.randn(shape, generator=generator, dtype=dtype).to(device)


def to_cpu(value):
    """``value`` with every tensor in it (nested dicts, lists, tuples) copied to the CPU.

    A dict keeps its type and attributes: a module's ``state_dict()`` is an ``OrderedDict``
    whose ``_metadata`` (the modules' versions) ``load_state_dict`` reads.
    """
    if isinstance(value, torch.Tensor):
        return value.detach().cpu()
    if isinstance(value, dict):
        copied = type(value)((k, to_cpu(v)) for k, v in value.items())
        if hasattr(value, "__dict__"):
            vars(copied).update(vars(value))
        return copied
    if isinstance(value, (list, tuple)):
        return type(value)(to_cpu(v) for v in value)
    return value
