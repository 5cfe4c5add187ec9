"""Input coercion and boundary checks shared by every layer (the lowest one: it imports no other
motorloop module).

Every public analysis accepts neural data as an ``xarray.DataArray`` with the dims
``("condition", "time", "unit")`` (any order; it is transposed by name) or as a plain numpy
array shaped ``(condition, time, unit)``, which gets default coordinates. The helpers here turn
either into a float64 DataArray in the canonical order, or raise ``ValueError`` naming the
argument.
"""

from __future__ import annotations

from collections.abc import Iterable
from numbers import Integral, Real

import numpy as np
import xarray as xr

NEURAL_DIMS = ("condition", "time", "unit")
DEFAULT_TIME_UNITS = "bin"


def neural_values(data: xr.DataArray | np.ndarray, name: str) -> np.ndarray:
    """Return ``data``'s values as a checked, finite float64 ``(condition, time, unit)`` array.

    The checks of :func:`as_neural_data` without building a DataArray, for analyses that need
    only the numbers (building one costs milliseconds, more than a small CCA).

    Parameters
    ----------
    data : xarray.DataArray or numpy.ndarray
        Neural data. A DataArray must have exactly the dims ``condition``, ``time`` and ``unit``;
        a numpy array must be 3-D, read as ``(condition, time, unit)``.
    name : str
        Argument name used in error messages.

    Returns
    -------
    numpy.ndarray
        Float64 values in the canonical dim order.
    """
    if isinstance(data, xr.DataArray):
        if set(data.dims) != set(NEURAL_DIMS) or data.ndim != 3:
            raise ValueError(
                f"{name}: expected a DataArray with dims {NEURAL_DIMS}, got dims {data.dims}"
            )
        values = data.transpose(*NEURAL_DIMS).values
    else:
        values = np.asarray(data)
        if values.ndim != 3:
            raise ValueError(
                f"{name}: expected a 3-D array shaped (condition, time, unit), "
                f"got shape {values.shape}"
            )
    _check_numeric(values, name)
    if 0 in values.shape:
        raise ValueError(f"{name}: expected non-empty data, got shape "
                         f"{dict(zip(NEURAL_DIMS, values.shape))}")
    values = values.astype(np.float64, copy=False)
    check_finite(values, name)
    return values


def as_neural_data(data: xr.DataArray | np.ndarray, name: str) -> xr.DataArray:
    """Return ``data`` as a finite float64 DataArray with dims ``("condition", "time", "unit")``.

    Parameters
    ----------
    data : xarray.DataArray or numpy.ndarray
        Neural data, as :func:`neural_values` accepts it.
    name : str
        Argument name used in error messages.

    Returns
    -------
    xarray.DataArray
        Float64 data in the canonical dim order with ``condition``, ``time`` and ``unit``
        coordinates (defaults: integer labels and ``time`` in bins, ``attrs["units"] == "bin"``).
    """
    values = neural_values(data, name)
    if isinstance(data, xr.DataArray):
        array = data.transpose(*NEURAL_DIMS).copy(data=values)
    else:
        array = xr.DataArray(values, dims=NEURAL_DIMS)
    return _with_default_coords(array)


def _check_numeric(values: np.ndarray, name: str) -> None:
    if values.dtype == bool or not np.issubdtype(values.dtype, np.number):
        raise ValueError(f"{name}: expected real numbers, got dtype {values.dtype}")
    if np.issubdtype(values.dtype, np.complexfloating):
        raise ValueError(f"{name}: expected real numbers, got complex dtype {values.dtype}")


def _with_default_coords(array: xr.DataArray) -> xr.DataArray:
    defaults = {}
    for dim in ("condition", "unit"):
        if dim not in array.coords:
            defaults[dim] = np.arange(array.sizes[dim])
    if "time" not in array.coords:
        defaults["time"] = xr.DataArray(
            np.arange(array.sizes["time"], dtype=np.float64),
            dims="time",
            attrs={"units": DEFAULT_TIME_UNITS},
        )
    return array.assign_coords(defaults) if defaults else array


def check_finite(values: np.ndarray, name: str) -> None:
    """Raise ``ValueError`` if ``values`` holds NaN or infinite entries."""
    if not np.all(np.isfinite(values)):
        n_bad = int(np.size(values) - np.count_nonzero(np.isfinite(values)))
        raise ValueError(f"{name}: expected finite values, found {n_bad} NaN or infinite entries")


def check_real_array(values: np.ndarray, name: str) -> None:
    """Raise ``ValueError`` unless ``values`` holds real numbers (no bool, complex or object
    dtype) that are all finite."""
    _check_numeric(values, name)
    check_finite(values, name)


def as_matrix(data: np.ndarray, name: str, min_rows: int = 2) -> np.ndarray:
    """Return ``data`` as a finite float64 2-D matrix (samples x features) with enough rows."""
    values = np.asarray(data)
    if values.ndim != 2:
        raise ValueError(f"{name}: expected a 2-D array (samples, features), got {values.shape}")
    _check_numeric(values, name)
    if values.shape[1] == 0:
        raise ValueError(f"{name}: expected at least one feature column, got shape {values.shape}")
    if values.shape[0] < min_rows:
        raise ValueError(
            f"{name}: expected at least {min_rows} samples (rows), got {values.shape[0]}"
        )
    values = values.astype(np.float64)
    check_finite(values, name)
    return values


def check_rank(matrix: np.ndarray, minimum: int, name: str) -> None:
    """Raise ``ValueError`` unless the centred ``(samples, features)`` matrix has rank >= minimum."""
    rank = int(np.linalg.matrix_rank(matrix - matrix.mean(axis=0)))
    if rank < minimum:
        raise ValueError(
            f"{name}: expected activity spanning at least {minimum} dimensions, got rank {rank}"
        )


def stack_samples(data: xr.DataArray) -> np.ndarray:
    """Return neural data as a ``(condition * time, unit)`` matrix, conditions outermost."""
    n_condition, n_time, n_unit = data.shape
    return data.values.reshape(n_condition * n_time, n_unit)


def check_integer(value: object, name: str, minimum: int) -> int:
    """Return ``value`` as an int; raise ``ValueError`` unless it is an integer >= ``minimum``.

    Python and numpy integers count; ``bool`` does not (``True`` is no count of anything).
    """
    if isinstance(value, bool) or not isinstance(value, Integral) or value < minimum:
        raise ValueError(f"{name}: expected an integer >= {minimum}, got {value!r}")
    return int(value)


def check_seed(seed: object, name: str = "seed", generators: bool = False):
    """Return an explicit seed: an integer, or with ``generators`` also a numpy ``Generator`` or
    ``SeedSequence``.

    Parameters
    ----------
    seed : object
        The candidate.
    name : str
        Argument name used in error messages.
    generators : bool
        Whether a ``numpy.random.Generator`` or ``SeedSequence`` is accepted (and returned as is).

    Returns
    -------
    int, numpy.random.Generator or numpy.random.SeedSequence

    Raises
    ------
    ValueError
        If ``seed`` is None or a bool: every random draw needs an explicit seed.
    TypeError
        If ``seed`` is of another type.
    """
    kinds = "an int or a numpy Generator" if generators else "an int"
    if seed is None or isinstance(seed, bool):
        raise ValueError(f"{name}: expected {kinds} (an explicit seed), got {seed!r}")
    if isinstance(seed, Integral):
        return int(seed)
    if generators and isinstance(seed, (np.random.Generator, np.random.SeedSequence)):
        return seed
    raise TypeError(f"{name}: expected {kinds}, got {type(seed).__name__}")


def check_bool(value: object, name: str) -> bool:
    """Return ``value`` as a bool, or raise ``ValueError`` unless it is ``True`` or ``False``."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name}: expected True or False, got {value!r}")
    return bool(value)


def check_real(value: object, name: str, minimum: float | None = None,
               maximum: float | None = None, *, exclusive_minimum: bool = False,
               exclusive_maximum: bool = False) -> float:
    """Return ``value`` as a float; raise ``ValueError`` unless it is a finite real number within
    the bounds.

    Parameters
    ----------
    value : object
        The candidate: a Python or numpy real number (not a bool).
    name : str
        Argument name used in error messages.
    minimum, maximum : float, optional
        Bounds (None: unbounded on that side), included unless ``exclusive_minimum`` or
        ``exclusive_maximum``.

    Examples
    --------
    ``check_real(x, "gamma", 0, 1)`` accepts 0 <= x <= 1; ``check_real(x, "tau", 0, 1,
    exclusive_minimum=True)`` accepts 0 < x <= 1.
    """
    if isinstance(value, bool) or not isinstance(value, Real) or not np.isfinite(value):
        raise ValueError(f"{name}: expected a finite real number, got {value!r}")
    too_low = minimum is not None and (value <= minimum if exclusive_minimum else value < minimum)
    too_high = maximum is not None and (value >= maximum if exclusive_maximum else value > maximum)
    if too_low or too_high:
        bounds = _interval(minimum, maximum, exclusive_minimum, exclusive_maximum)
        raise ValueError(f"{name}: expected a number {bounds}, got {value!r}")
    return float(value)


def _interval(minimum, maximum, exclusive_minimum: bool, exclusive_maximum: bool) -> str:
    """``in (0, 1]`` for two bounds, ``> 0`` or ``<= 1`` for one."""
    if minimum is not None and maximum is not None:
        return (f"in {'(' if exclusive_minimum else '['}{minimum}, "
                f"{maximum}{')' if exclusive_maximum else ']'}")
    if minimum is not None:
        return f"{'>' if exclusive_minimum else '>='} {minimum}"
    return f"{'<' if exclusive_maximum else '<='} {maximum}"


def check_positive_real(value: object, name: str, allow_zero: bool = False) -> float:
    """Return ``value`` as a float, or raise ``ValueError`` unless it is finite and positive."""
    return check_real(value, name, 0, exclusive_minimum=not allow_zero)


def check_choice(value: object, choices: Iterable[str], name: str) -> str:
    """Return ``value`` if it is one of ``choices``, else raise ``ValueError`` listing them."""
    options = tuple(choices)
    if value not in options:
        raise ValueError(f"{name}: expected one of {options}, got {value!r}")
    return str(value)


def check_at_least(count: int, minimum: int, what: str, name: str) -> None:
    """Raise ``ValueError`` when ``count`` of ``what`` in ``name`` is below ``minimum``."""
    if count < minimum:
        raise ValueError(f"{name}: expected at least {minimum} {what}, got {count}")


def check_same_samples(a: xr.DataArray | np.ndarray, b: xr.DataArray | np.ndarray,
                       name_a: str, name_b: str) -> None:
    """Raise ``ValueError`` unless ``a`` and ``b`` have equal condition and time sizes.

    Conditions and times are paired by position, so recorded and model data may carry different
    labels (a model's time axis often starts at 0 where a recording is aligned to an event).
    Plain arrays are read as ``(condition, time, unit)``.
    """
    sizes_a, sizes_b = (x.sizes if isinstance(x, xr.DataArray) else dict(zip(NEURAL_DIMS, x.shape))
                        for x in (a, b))
    for dim in ("condition", "time"):
        if sizes_a[dim] != sizes_b[dim]:
            raise ValueError(
                f"{name_b}: expected as many {dim} entries as {name_a} "
                f"({sizes_a[dim]}), got {sizes_b[dim]}"
            )


def uniform_time_step(data: xr.DataArray, name: str) -> float:
    """Return the constant spacing of ``data``'s time coordinate, or raise ``ValueError``."""
    times = np.asarray(data["time"].values, dtype=np.float64)
    if times.size < 2:
        raise ValueError(f"{name}: expected at least 2 time points, got {times.size}")
    steps = np.diff(times)
    step = float(steps[0])
    if step <= 0 or not np.allclose(steps, step, rtol=1e-6, atol=0.0):
        raise ValueError(f"{name}: expected an increasing, evenly spaced time coordinate")
    return step


def time_units(data: xr.DataArray) -> str:
    """Return the units of ``data``'s time coordinate (``"bin"`` when none are recorded)."""
    return str(data["time"].attrs.get("units", DEFAULT_TIME_UNITS))


def r2_per_column(actual: np.ndarray, predicted: np.ndarray) -> tuple[np.ndarray, float]:
    """Coefficient of determination per column and variance-weighted over columns.

    Columns without variance get NaN and weight zero, as in scikit-learn's
    ``r2_score(multioutput="variance_weighted")``.

    Parameters
    ----------
    actual, predicted : numpy.ndarray
        Matrices shaped ``(samples, columns)``.

    Returns
    -------
    per_column : numpy.ndarray
        ``1 - SSE_j / SST_j`` for each column ``j`` (NaN where ``SST_j == 0``).
    weighted : float
        ``1 - sum_j SSE_j / sum_j SST_j`` over the columns with variance (NaN if none has any).
    """
    residual = np.sum((actual - predicted) ** 2, axis=0)
    total = np.sum((actual - actual.mean(axis=0)) ** 2, axis=0)
    has_variance = total > 0
    per_column = np.full(actual.shape[1], np.nan)
    per_column[has_variance] = 1.0 - residual[has_variance] / total[has_variance]
    if not np.any(has_variance):
        return per_column, float("nan")
    weighted = 1.0 - residual[has_variance].sum() / total[has_variance].sum()
    return per_column, float(weighted)


def labels_from_one(count: int) -> np.ndarray:
    """Coordinate labels 1..count, as papers number components (PC1, CC1, plane 1, ...)."""
    return np.arange(1, count + 1)
