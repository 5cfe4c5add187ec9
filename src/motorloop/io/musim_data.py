"""µSim's own data format: a kinematics pickle and a neural pickle (``data.musim``).

The two files µSim users keep (the reference code's layout):

- kinematics: ``{'marker_names': [...], 'train': {condition: array (n_markers, 3, T)},
  'test': {...}}``, each axis normalised to [-1, 1], an axis the task does not use all NaN;
- neural: ``{'train': {condition: array (T, n_units)}, 'test': {...}}``, firing rates on the
  same time base as the kinematics.

:func:`read_musim_data` checks both and turns them into the schema of a preprocessed session
(``hand_pos`` (condition, time, hand_pos_channel) in mm and ``rates`` (condition, time, unit)),
with each condition's ``split`` (``train``: trained on; ``test``: only tested) and its task
scalar, so that the P2 stage runs on it as on the built-in cycling session. Every problem is an
:class:`~motorloop.errors.InputError` naming the file and the field.

Pickles can run code when loaded: read only files you trust.
"""

from __future__ import annotations

import pickle
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import xarray as xr

from motorloop.errors import InputError

__all__ = ["AXIS_NAMES", "DEFAULT_SCALE_MM", "DEFAULT_TIME_STEP_S", "SPLITS", "read_musim_data",
           "read_pickle", "write_musim_data"]

SPLITS = ("train", "test")
AXIS_NAMES = ("x", "y", "z")
# The normalised paths ([-1, 1]) are this many mm per unit: a path spanning [-1, 1] spans 8 cm,
# the size of the built-in cycling circles (40 mm radius), which the default arm reaches.
DEFAULT_SCALE_MM = 40.0
# µSim's control step (the reference code's 10 ms; the built-in recordings' bins too)
DEFAULT_TIME_STEP_S = 0.01


def read_pickle(path) -> Mapping:
    """One µSim pickle: a dict at the top level."""
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "file", "not found")
    try:
        with path.open("rb") as handle:
            data = pickle.load(handle)
    except Exception as exc:  # pickle raises many types for a file that is not one
        raise InputError(path, "file", f"not a readable pickle ({type(exc).__name__}: {exc})"
                         ) from exc
    if not isinstance(data, Mapping):
        raise InputError(path, "file", f"expected a dict at the top level, got "
                         f"{type(data).__name__}")
    return data


def _split_block(data: Mapping, path, split: str) -> dict:
    if split not in data:
        raise InputError(path, split, f"missing key (the file has {sorted(map(str, data))})")
    block = data[split]
    if not isinstance(block, Mapping):
        raise InputError(path, split, f"expected a dict condition -> array, got "
                         f"{type(block).__name__}")
    if split == "train" and not block:
        raise InputError(path, split, "no condition: the controllers need one to train on")
    return dict(block)


def _array(value, path, field: str, ndim: int, expected: str) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(path, field, f"not a numeric array ({exc})") from exc
    if array.ndim != ndim:
        raise InputError(path, field, f"shape {array.shape}, expected {expected}")
    return array


def _conditions(kinematics: Mapping, neural: Mapping, paths) -> list[tuple[str, object]]:
    """(split, condition) in file order, train first; the two files must name the same ones."""
    kin_path, neural_path = paths
    conditions = []
    for split in SPLITS:
        kin, neu = _split_block(kinematics, kin_path, split), _split_block(neural, neural_path,
                                                                           split)
        if set(map(str, kin)) != set(map(str, neu)):
            raise InputError(neural_path, split, f"conditions {sorted(map(str, neu))}, the "
                             f"kinematics file {kin_path} has {sorted(map(str, kin))}")
        conditions += [(split, c) for c in kin]
    names = [str(c) for _, c in conditions]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise InputError(kin_path, "test", f"conditions {twice} are in train and test")
    return conditions


def _used_axes(marker_paths: dict, path, marker: str) -> list[int]:
    """The axes with data: not NaN everywhere. A used axis may have no NaN at all."""
    stacked = np.concatenate(list(marker_paths.values()), axis=-1)  # (3, all T)
    used = [a for a in range(3) if not np.isnan(stacked[a]).all()]
    if not used:
        raise InputError(path, "marker_names", f"marker {marker!r}: every axis is NaN")
    for (split, condition), values in marker_paths.items():
        for a in used:
            bad = ~np.isfinite(values[a])
            if bad.any():
                raise InputError(path, f"{split}[{condition!r}]", f"marker {marker!r}, axis "
                                 f"{AXIS_NAMES[a]}: {int(bad.sum())} NaN/inf values in a used "
                                 f"axis, first at time index {int(np.argmax(bad))} (an unused "
                                 "axis is NaN everywhere)")
    return used


def _task_values(names: Sequence[str], given: Mapping | None) -> np.ndarray:
    """Each condition's task scalar: ``given`` (condition -> value), else its name when every
    name is a number (e.g. a speed), else its index (train conditions first)."""
    if given:
        missing = [n for n in names if n not in given]
        if missing:
            raise InputError("config", "data.musim.task_values", f"no value for conditions "
                             f"{missing}")
        return np.asarray([float(given[n]) for n in names])
    try:
        return np.asarray([float(n) for n in names])
    except ValueError:
        return np.arange(len(names), dtype=float)


def read_musim_data(kinematics_path, neural_path, *, scale_mm: float = DEFAULT_SCALE_MM,
                    time_step_s: float = DEFAULT_TIME_STEP_S, marker: str | None = None,
                    units: Sequence[int] | None = None,
                    task_values: Mapping | None = None) -> xr.Dataset:
    """µSim's kinematics and neural pickles as one session in the preprocessed schema.

    Parameters
    ----------
    kinematics_path, neural_path : path
        The two pickles (module docstring).
    scale_mm : float
        mm per normalised unit of the paths (default :data:`DEFAULT_SCALE_MM`).
    time_step_s : float
        The files' time base (s per sample; default :data:`DEFAULT_TIME_STEP_S`).
    marker : str, optional
        The marker the hand tracks (default: the first of ``marker_names``).
    units : sequence of int, optional
        The recorded units kept (indices into the neural arrays' second axis; default all):
        the ones ηµSim is constrained by and the comparisons use.
    task_values : mapping, optional
        Condition -> the task scalar the controller sees (default: :func:`_task_values`).

    Returns
    -------
    xarray.Dataset
        ``hand_pos`` (condition, time, hand_pos_channel; mm, the used axes only: channel names
        x/y/z), ``rates`` (condition, time, unit), ``split`` and ``task_value`` (condition),
        ``condition_name``; ``time`` in s from the first sample; attrs ``hand_axes`` (the used
        axes' indices), ``marker``, ``scale_mm``, the two files.

    Raises
    ------
    InputError
        One per problem, naming the file (or the config key) and the field.
    """
    if not scale_mm > 0:
        raise InputError("config", "data.musim.scale_mm", f"must be > 0, got {scale_mm}")
    if not time_step_s > 0:
        raise InputError("config", "data.musim.time_step_s", f"must be > 0, got {time_step_s}")
    paths = (Path(kinematics_path), Path(neural_path))
    kinematics, neural = read_pickle(paths[0]), read_pickle(paths[1])
    if "marker_names" not in kinematics:
        raise InputError(paths[0], "marker_names", "missing key")
    markers = [str(m) for m in np.atleast_1d(np.asarray(kinematics["marker_names"], dtype=object))]
    if not markers:
        raise InputError(paths[0], "marker_names", "no marker")
    marker = markers[0] if marker is None else str(marker)
    if marker not in markers:
        raise InputError("config", "data.musim.marker", f"{marker!r} is not one of the markers "
                         f"of {paths[0]}: {markers}")
    index = markers.index(marker)
    conditions = _conditions(kinematics, neural, paths)
    hand, rates = {}, {}
    for split, condition in conditions:
        field = f"{split}[{condition!r}]"
        kin = _array(kinematics[split][condition], paths[0], field, 3,
                     f"(n_markers = {len(markers)}, 3, T)")
        if kin.shape[:2] != (len(markers), 3):
            raise InputError(paths[0], field, f"shape {kin.shape}, expected (n_markers = "
                             f"{len(markers)}, 3, T)")
        neu = _array(neural[split][_same_key(neural[split], condition)], paths[1], field, 2,
                     "(T, n_units)")
        if neu.shape[0] != kin.shape[2]:
            raise InputError(paths[1], field, f"T = {neu.shape[0]} time points, the kinematics "
                             f"file {paths[0]} has {kin.shape[2]} for this condition")
        hand[split, condition], rates[split, condition] = kin[index], neu
    _check_common_shapes(hand, rates, paths)
    axes = _used_axes(hand, paths[0], marker)
    for (split, condition), values in rates.items():
        bad = ~np.isfinite(values)
        if bad.any():
            t, u = np.argwhere(bad)[0]
            raise InputError(paths[1], f"{split}[{condition!r}]", f"{int(bad.sum())} NaN/inf "
                             f"firing rates, first at time index {t}, unit {u}")
    all_rates = np.stack(list(rates.values()))
    if units is not None:
        units = [int(u) for u in units]
        outside = [u for u in units if not 0 <= u < all_rates.shape[-1]]
        if outside or not units:
            raise InputError("config", "data.musim.units", f"indices {outside or units} are not "
                             f"among the {all_rates.shape[-1]} units of {paths[1]}")
        all_rates = all_rates[..., units]
    names = [str(c) for _, c in conditions]
    n_t = all_rates.shape[1]
    path_mm = np.stack([hand[key][axes].T for key in hand]) * scale_mm  # (condition, T, axis)
    ds = xr.Dataset(
        {"hand_pos": (("condition", "time", "hand_pos_channel"), path_mm, {"units": "mm"}),
         "rates": (("condition", "time", "unit"), all_rates,
                   {"units": "as in the neural file"}),
         "split": ("condition", np.asarray([s for s, _ in conditions], dtype=str)),
         "task_value": ("condition", _task_values(names, task_values)),
         "condition_name": ("condition", np.asarray(names, dtype=str))},
        coords={"condition": np.arange(len(names)),
                "time": ("time", np.arange(n_t) * float(time_step_s), {"units": "s"}),
                "hand_pos_channel": [AXIS_NAMES[a] for a in axes],
                "unit": np.asarray(units if units is not None else np.arange(all_rates.shape[-1]))})
    ds.attrs.update(hand_axes=[int(a) for a in axes], marker=marker, scale_mm=float(scale_mm),
                    kinematics_file=str(paths[0]), neural_file=str(paths[1]), task="musim_data")
    return ds


def _same_key(block: Mapping, condition):
    """The neural file's key for a condition of the kinematics file (the same name, possibly
    another type: 1 and '1' name one condition)."""
    if condition in block:
        return condition
    return next(k for k in block if str(k) == str(condition))


def _check_common_shapes(hand: dict, rates: dict, paths) -> None:
    """Every condition on one time base, every one with the same units: the stage stacks them."""
    (first_key, first), n_units = next(iter(hand.items())), next(iter(rates.values())).shape[1]
    for (split, condition), values in hand.items():
        if values.shape[-1] != first.shape[-1]:
            raise InputError(paths[0], f"{split}[{condition!r}]", f"T = {values.shape[-1]} time "
                             f"points, {first_key[0]}[{first_key[1]!r}] has {first.shape[-1]}: "
                             "the stage needs every condition on one time base")
        if rates[split, condition].shape[1] != n_units:
            raise InputError(paths[1], f"{split}[{condition!r}]", f"{rates[split, condition].shape[1]}"
                             f" units, {first_key[0]}[{first_key[1]!r}] has {n_units}")


def write_musim_data(kinematics_path, neural_path, hand_mm: np.ndarray, rates: np.ndarray,
                     splits: Sequence[str], names: Sequence[str], axes: Sequence[int],
                     scale_mm: float = DEFAULT_SCALE_MM, marker: str = "hand") -> None:
    """Write a session in µSim's two-pickle format (the inverse of :func:`read_musim_data`).

    Parameters
    ----------
    kinematics_path, neural_path : path
    hand_mm : array (condition, time, len(axes))
        The hand path in mm on the given world ``axes``; the other axes are written as NaN.
    rates : array (condition, time, unit)
    splits, names : sequence of str
        Each condition's split (``train`` or ``test``) and name.
    axes : sequence of int
        The world axis of each column of ``hand_mm``.
    scale_mm : float
        mm per normalised unit: ``hand_mm / scale_mm`` must lie in [-1, 1].
    marker : str
        The one marker's name.
    """
    normalised = np.asarray(hand_mm, dtype=float) / scale_mm
    if np.nanmax(np.abs(normalised)) > 1.0 + 1e-9:
        raise ValueError(f"the paths exceed [-1, 1] at scale_mm = {scale_mm}: "
                         f"max |p| = {np.nanmax(np.abs(normalised)):.3g}")
    kinematics = {"marker_names": [marker], "train": {}, "test": {}}
    neural = {"train": {}, "test": {}}
    for c, (split, name) in enumerate(zip(splits, names)):
        path = np.full((1, 3, normalised.shape[1]), np.nan)
        path[0, list(axes)] = normalised[c].T
        kinematics[split][name] = path
        neural[split][name] = np.asarray(rates[c], dtype=float)
    for target, data in ((kinematics_path, kinematics), (neural_path, neural)):
        target = Path(target)
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = target.with_name(f".{target.name}.tmp")
        with tmp.open("wb") as handle:
            pickle.dump(data, handle)
        tmp.replace(target)
