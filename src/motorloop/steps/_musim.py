"""What the P2 step modules share: reading the preprocessed sessions and the trained controllers
(``steps.musim`` and its companions import these; none is a step). The science they run on them
is in :mod:`motorloop.musim`."""

from __future__ import annotations

import numpy as np
import xarray as xr

from motorloop.errors import InputError
from motorloop.io.artifacts import read_artifact
from motorloop.musim.activity import KINEMATICS


def read_recordings(path) -> xr.Dataset:
    """The preprocessed cycling session: hand paths (condition, time, channel) on a regular grid."""
    ds = read_artifact(path, dims={KINEMATICS: ("condition", "time", f"{KINEMATICS}_channel")})
    regular_time_step(ds, path)
    return ds


def regular_time_step(ds: xr.Dataset, path) -> float:
    """The time step of ``ds`` (s), which must be regular."""
    steps = np.diff(ds["time"].values)
    if steps.size == 0 or not np.allclose(steps, steps[0]) or not steps[0] > 0:
        raise InputError(path, "time", "need at least 2 equally spaced, increasing time points")
    return float(steps[0])


def read_unit_rates(path) -> xr.Dataset:
    """The session's recorded neurons, ``rates`` (condition, time, unit)."""
    return read_artifact(path, dims={"rates": ("condition", "time", "unit")})


def read_policy(path):
    """The trained policy of a µSim model or checkpoint file."""
    from motorloop.train.sac import policy_from_checkpoint

    try:
        return policy_from_checkpoint(path)
    except (ValueError, RuntimeError) as exc:
        raise InputError(path, "agent.policy", str(exc)) from exc
