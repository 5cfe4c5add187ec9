"""Session-level bootstrap: percentile confidence intervals and two-sided p-values.

One call handles a whole table. The values are an :class:`xarray.DataArray` with a sample
dimension (``session`` for paired CCA-AUC tables, ``seed`` for DSA scores) and any number of other
dimensions (``model``, ``monkey``, ...), which are kept, with their coordinates, in the returned
:class:`xarray.Dataset`. Every cell of the table is resampled with its own draws from one
:class:`numpy.random.Generator`, so the same seed gives the same table.

Definitions (SPEC P1, "Analyses and statistics"):

- the bootstrap distribution of a mean comes from resampling the samples with replacement,
  ``n_boot`` times (10 000 by default);
- the confidence interval is the percentile interval: the ``(1 - level) / 2`` and
  ``(1 + level) / 2`` quantiles of that distribution (linear interpolation, as
  ``scipy.stats.bootstrap(method='percentile')``);
- paired: ``delta = mean(values - reference)``, sessions resampled jointly for both;
- unpaired: ``delta = mean(values) - mean(reference)``, each group resampled independently, so the
  groups may differ in size;
- two-sided p = 2 x the fraction of bootstrap deltas whose sign is opposite to the observed
  delta, clipped to 1. A bootstrap delta of exactly zero counts as opposite (the conservative
  choice), so an observed delta of zero gives p = 1;
- p takes the values 0, 2 / n_boot, 4 / n_boot, ...: its resolution is ``p_min = 2 / n_boot``,
  and p = 0 means p < p_min (no resample on the other side), not p = 0. The tables keep p as
  computed, with ``p_min`` beside it, and print it with :func:`p_text` (``"< 0.0002"``);
- p is itself a Monte-Carlo estimate: :func:`p_mc_se` gives its standard error and
  :func:`near_alpha` flags a decision that another seed could flip.

The helpers ``check_dataarray``, ``as_sample`` and ``make_rng`` validate inputs for the whole
``motorloop.stats`` package (with the scalar checks of :mod:`motorloop.validation`).
"""

from __future__ import annotations

from collections.abc import Hashable

import numpy as np
import xarray as xr

from motorloop.validation import check_integer, check_real, check_real_array, check_seed

__all__ = ["bootstrap_mean", "bootstrap_p_value", "near_alpha", "p_mc_se", "p_resolution",
           "p_text", "paired_bootstrap", "unpaired_bootstrap"]

_P_DEFINITION = (
    "two-sided: 2 x fraction of bootstrap deltas with sign opposite to (or equal to zero when) "
    "the observed delta, clipped to 1"
)


# --------------------------------------------------------------------------- validation helpers


def make_rng(seed) -> np.random.Generator:
    """Return a Generator from an explicit seed: an int, a numpy ``SeedSequence``, or a
    ``Generator``, used as is (its state advances); anything else raises as
    :func:`motorloop.validation.check_seed` does.
    """
    return np.random.default_rng(check_seed(seed, "seed", generators=True))


def check_level(value, name: str) -> float:
    """Return ``value`` as float if it lies strictly between 0 and 1, else raise ValueError."""
    return check_real(value, name, 0, 1, exclusive_minimum=True, exclusive_maximum=True)


def check_dataarray(da, name: str, dims: tuple[Hashable, ...], min_sizes: tuple[int, ...]) -> None:
    """Validate a DataArray of sample values.

    Parameters
    ----------
    da : object
        The candidate.
    name : str
        Its name in error messages.
    dims : tuple of hashable
        Dimensions it must have.
    min_sizes : tuple of int
        Minimum length of each of ``dims``.

    Raises
    ------
    TypeError
        If ``da`` is not a DataArray.
    ValueError
        If a dimension is missing or too short, any dimension is empty, or a value is not a finite
        real number.
    """
    if not isinstance(da, xr.DataArray):
        raise TypeError(f"{name} must be an xarray.DataArray, got {type(da).__name__}")
    for dim, minimum in zip(dims, min_sizes, strict=True):
        if dim not in da.dims:
            raise ValueError(f"{name} has dims {tuple(da.dims)}; expected a {dim!r} dimension")
        if da.sizes[dim] < minimum:
            raise ValueError(f"{name} needs at least {minimum} values along {dim!r}, "
                             f"got {da.sizes[dim]}")
    empty = [d for d in da.dims if da.sizes[d] == 0]
    if empty:
        raise ValueError(f"{name} has empty dimension(s) {empty}")
    check_real_array(np.asarray(da.values), name)


def as_sample(x, name: str, min_size: int) -> np.ndarray:
    """Return a 1-D float array of finite values, or raise ValueError.

    Parameters
    ----------
    x : array_like
        One sample (1-D).
    name : str
        Its name in error messages.
    min_size : int
        The fewest values accepted.
    """
    arr = np.asarray(x.values if isinstance(x, xr.DataArray) else x)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be 1-D, got shape {arr.shape}")
    if arr.size < min_size:
        raise ValueError(f"{name} needs at least {min_size} values, got {arr.size}")
    check_real_array(arr, name)
    return arr.astype(float)


def _check_options(n_boot, confidence_level) -> tuple[int, float]:
    return check_integer(n_boot, "n_boot", 1), check_level(confidence_level, "confidence_level")


def _check_reference_dims(values: xr.DataArray, reference: xr.DataArray) -> None:
    extra = set(reference.dims) - set(values.dims)
    if extra:
        raise ValueError(f"reference has dims {sorted(map(str, extra))} that values "
                         f"(dims {tuple(values.dims)}) lacks")


# --------------------------------------------------------------------------- numerical core


def _resampled_means(xs: list[np.ndarray], n_boot: int,
                     rng: np.random.Generator) -> list[np.ndarray]:
    """Bootstrap means of arrays of one shape (..., n) -> (..., n_boot) each.

    Every cell (index over the leading axes) gets its own draws; the arrays in ``xs`` share them,
    which is what pairing means.
    """
    *cells, n = xs[0].shape
    # Draws laid out (..., n, n_boot): averaging over the short, strided axis is vectorised over
    # the resamples, several times faster than averaging over a contiguous axis of length n.
    idx = rng.integers(0, n, size=(*cells, n, n_boot))
    flat = idx + (np.arange(int(np.prod(cells))) * n).reshape(*cells, 1, 1)  # into x.reshape(-1)
    return [x.reshape(-1)[flat].mean(axis=-2) for x in xs]


def _percentile_interval(boot: np.ndarray, confidence_level: float) -> np.ndarray:
    alpha = (1.0 - confidence_level) / 2.0
    return np.quantile(boot, [alpha, 1.0 - alpha], axis=-1)


def bootstrap_p_value(boot_delta: np.ndarray, observed: np.ndarray) -> np.ndarray:
    """Two-sided bootstrap p-value.

    Parameters
    ----------
    boot_delta : numpy.ndarray, shape (..., n_boot)
        Bootstrap distribution of the difference.
    observed : numpy.ndarray, shape (...)
        Observed difference.

    Returns
    -------
    numpy.ndarray, shape (...)
        ``min(1, 2 * mean(boot_delta * sign(observed) <= 0))``: bootstrap deltas of sign opposite
        to the observed one, or exactly zero, count against it; ``observed == 0`` gives 1.
    """
    boot_delta = np.asarray(boot_delta, dtype=float)
    observed = np.asarray(observed, dtype=float)
    if boot_delta.ndim < 1 or boot_delta.shape[:-1] != observed.shape:
        raise ValueError(f"boot_delta must be shaped (*observed.shape, n_boot); got "
                         f"{boot_delta.shape} for observed {observed.shape}")
    if boot_delta.shape[-1] == 0:
        raise ValueError("boot_delta needs at least one bootstrap value")
    check_real_array(boot_delta, "boot_delta")
    check_real_array(observed, "observed")
    opposite = np.mean(boot_delta * np.sign(observed)[..., None] <= 0.0, axis=-1)
    return np.minimum(2.0 * opposite, 1.0)


def p_resolution(n_boot: int) -> float:
    """The smallest positive p of :func:`bootstrap_p_value` with ``n_boot`` resamples.

    Parameters
    ----------
    n_boot : int
        Bootstrap resamples.

    Returns
    -------
    float
        ``min(1, 2 / n_boot)``: one resample on the other side gives p = 2 / n_boot, so a p below
        it (p = 0) says only that p < 2 / n_boot.
    """
    return min(1.0, 2.0 / check_integer(n_boot, "n_boot", 1))


def p_text(p: xr.DataArray, p_min: float) -> xr.DataArray:
    """P-values as printed: ``"< <p_min>"`` below the resolution, else two significant digits;
    ``""`` for NaN (a row outside the test, e.g. the reference row's Holm p).

    Parameters
    ----------
    p : xarray.DataArray
        P-values.
    p_min : float
        Their resolution (:func:`p_resolution`, or a multiple of it for corrected p-values).

    Returns
    -------
    xarray.DataArray
        Strings shaped like ``p``, e.g. ``"< 0.0002"``, ``"0.034"``, ``"1"``.
    """
    values = np.asarray(p.values, dtype=float)
    text = np.where(values < p_min, f"< {p_min:.2g}", np.char.mod("%.2g", values))
    text[np.isnan(values)] = ""
    return p.copy(data=text)


def p_mc_se(p: xr.DataArray, n_boot: int) -> xr.DataArray:
    """Monte-Carlo standard error of bootstrap p-values.

    p = 2 q, with q the fraction of ``n_boot`` resamples on the other side, so its standard
    error is ``2 sqrt(q (1 - q) / n_boot) = sqrt(p (2 - p) / n_boot)``. It is evaluated at
    ``max(p, p_min)``: p = 0 only says p < p_min (:func:`p_resolution`), and keeps the standard
    error of that resolution.

    Parameters
    ----------
    p : xarray.DataArray
        Bootstrap p-values in [0, 1] (:func:`bootstrap_p_value`).
    n_boot : int
        The resamples they come from.

    Returns
    -------
    xarray.DataArray
        The standard errors, shaped like ``p`` (NaN where ``p`` is NaN).
    """
    n_boot = check_integer(n_boot, "n_boot", 1)
    at = np.maximum(np.asarray(p.values, dtype=float), p_resolution(n_boot))
    return p.copy(data=np.sqrt(at * (2.0 - at) / n_boot))


def near_alpha(p: xr.DataArray, se: xr.DataArray, alpha: float,
               width: float = 2.0) -> xr.DataArray:
    """Whether the decision ``p <= alpha`` could change within ``width`` standard errors of p.

    Parameters
    ----------
    p, se : xarray.DataArray
        P-values and their Monte-Carlo standard errors (:func:`p_mc_se`), of one shape.
    alpha : float
        The significance level.
    width : float, default 2
        Standard errors on either side of p.

    Returns
    -------
    xarray.DataArray
        Boolean, shaped like ``p``: ``p - width se <= alpha < p + width se`` (False for NaN).
    """
    alpha = check_level(alpha, "alpha")
    margin = check_real(width, "width", 0) * se
    return (p - margin <= alpha) & (p + margin > alpha)


# --------------------------------------------------------------------------- xarray wrapping


def _table_template(da: xr.DataArray, dim: Hashable) -> xr.DataArray:
    """The first sample of ``da`` along ``dim``: it carries the table's dims and coordinates."""
    return da.isel({dim: 0}, drop=True).assign_attrs({})


def _to_numpy_last(da: xr.DataArray, dim: Hashable, cell_dims) -> np.ndarray:
    return np.asarray(da.transpose(*cell_dims, dim).values, dtype=float)


def _aligned_pair(values, reference, dim: Hashable, *, paired: bool):
    """Validate and align two groups; return them as (..., n) arrays and the table template.

    Paired groups must match exactly, ``dim`` included; unpaired groups only off ``dim``.
    """
    check_dataarray(values, "values", (dim,), (2,))
    check_dataarray(reference, "reference", (dim,), (2,))
    _check_reference_dims(values, reference)
    if paired and reference.sizes[dim] != values.sizes[dim]:
        raise ValueError(f"paired samples need the same length along {dim!r}: values has "
                         f"{values.sizes[dim]}, reference {reference.sizes[dim]}")
    exclude = [] if paired else [dim]
    try:
        values, reference = xr.align(values, reference, join="exact", exclude=exclude)
    except ValueError as err:
        raise ValueError(f"values and reference coordinates differ: {err}") from err
    table = _table_template(values, dim)
    reference = reference.broadcast_like(values, exclude=exclude)
    return (_to_numpy_last(values, dim, table.dims), _to_numpy_last(reference, dim, table.dims),
            table)


def _summary_dataset(table: xr.DataArray, mean: np.ndarray, boot: np.ndarray,
                     confidence_level: float) -> xr.Dataset:
    ci = _percentile_interval(boot, confidence_level)
    data = {"mean": mean, "ci_low": ci[0], "ci_high": ci[1]}
    return xr.Dataset({k: table.copy(data=v) for k, v in data.items()})


def _add_delta(ds: xr.Dataset, delta: np.ndarray, boot_delta: np.ndarray,
               confidence_level: float) -> xr.Dataset:
    cell_dims = tuple(ds["mean"].dims)
    ci = _percentile_interval(boot_delta, confidence_level)
    p = bootstrap_p_value(boot_delta, delta)
    data = {"delta": delta, "delta_ci_low": ci[0], "delta_ci_high": ci[1], "p": p}
    return ds.assign({**{k: (cell_dims, v) for k, v in data.items()},
                      "p_min": p_resolution(boot_delta.shape[-1])})


def _attrs(dim: Hashable, n_boot: int, confidence_level: float, seed, **extra) -> dict:
    attrs = {"method": "percentile bootstrap", "resampled_dim": str(dim), "n_boot": n_boot,
             "confidence_level": confidence_level}
    if isinstance(seed, (int, np.integer)):
        attrs["seed"] = int(seed)
    return attrs | extra


# --------------------------------------------------------------------------- public API


def bootstrap_mean(values: xr.DataArray, *, dim: Hashable = "session", n_boot: int = 10_000,
                   confidence_level: float = 0.95, seed) -> xr.Dataset:
    """Percentile bootstrap CI of the mean along ``dim``, for every cell of a table.

    Parameters
    ----------
    values : xarray.DataArray
        Samples along ``dim`` (at least 2), any other dimensions are table cells.
    dim : hashable, default "session"
        The resampled dimension.
    n_boot : int, default 10 000
        Bootstrap resamples.
    confidence_level : float, default 0.95
        Two-sided coverage of the percentile interval.
    seed : int or numpy.random.Generator
        Explicit random seed (required).

    Returns
    -------
    xarray.Dataset
        ``mean``, ``ci_low``, ``ci_high`` over the dimensions of ``values`` other than ``dim``.

    Raises
    ------
    TypeError
        If ``values`` is not a DataArray.
    ValueError
        On a missing or too short ``dim``, NaN/inf values, bad options or a missing seed.
    """
    check_dataarray(values, "values", (dim,), (2,))
    n_boot, confidence_level = _check_options(n_boot, confidence_level)
    table = _table_template(values, dim)
    x = _to_numpy_last(values, dim, table.dims)
    (boot,) = _resampled_means([x], n_boot, make_rng(seed))
    ds = _summary_dataset(table, x.mean(axis=-1), boot, confidence_level)
    ds.attrs = _attrs(dim, n_boot, confidence_level, seed, n_samples=x.shape[-1])
    return ds


def paired_bootstrap(values: xr.DataArray, reference: xr.DataArray, *,
                     dim: Hashable = "session", n_boot: int = 10_000,
                     confidence_level: float = 0.95, seed) -> xr.Dataset:
    """Paired bootstrap of ``delta = mean(values - reference)`` and of ``mean(values)``.

    Samples along ``dim`` are resampled jointly for ``values`` and ``reference``, so pairs stay
    together; every table cell gets its own draws. For Table 3, ``values`` is shaped
    (model, monkey, session) with the monkey row among the models and ``reference`` is that row,
    (monkey, session): the monkey row then has ``delta = 0`` and ``p = 1``.

    Parameters
    ----------
    values : xarray.DataArray
        Samples along ``dim`` (at least 2); other dimensions are table cells.
    reference : xarray.DataArray
        Paired samples; its dims are a subset of those of ``values`` (including ``dim``), it is
        broadcast over the others, and its coordinates must match exactly.
    dim : hashable, default "session"
        The resampled (paired) dimension.
    n_boot : int, default 10 000
        Bootstrap resamples.
    confidence_level : float, default 0.95
        Two-sided coverage of the percentile intervals.
    seed : int or numpy.random.Generator
        Explicit random seed (required).

    Returns
    -------
    xarray.Dataset
        ``mean``, ``ci_low``, ``ci_high`` of ``values``; ``delta``, ``delta_ci_low``,
        ``delta_ci_high`` and the two-sided bootstrap ``p`` of the paired difference;
        ``p_min`` (scalar), the resolution of ``p`` (:func:`p_resolution`).

    Raises
    ------
    TypeError
        If an input is not a DataArray.
    ValueError
        On missing/extra dims, different lengths or coordinates along ``dim``, NaN/inf values,
        fewer than 2 samples, bad options or a missing seed.
    """
    x, r, table = _aligned_pair(values, reference, dim, paired=True)
    n_boot, confidence_level = _check_options(n_boot, confidence_level)
    diff = x - r
    boot, boot_diff = _resampled_means([x, diff], n_boot, make_rng(seed))
    ds = _summary_dataset(table, x.mean(axis=-1), boot, confidence_level)
    ds = _add_delta(ds, diff.mean(axis=-1), boot_diff, confidence_level)
    ds.attrs = _attrs(dim, n_boot, confidence_level, seed, design="paired",
                      delta="mean(values - reference)", p_definition=_P_DEFINITION,
                      n_samples=x.shape[-1])
    return ds


def unpaired_bootstrap(values: xr.DataArray, reference: xr.DataArray, *,
                       dim: Hashable = "seed", n_boot: int = 10_000,
                       confidence_level: float = 0.95, seed) -> xr.Dataset:
    """Unpaired bootstrap of ``delta = mean(values) - mean(reference)`` and of ``mean(values)``.

    Each group is resampled independently along ``dim``, so the groups may differ in length (e.g.
    DSA scores of 10 seeds against a family of 30). Every table cell gets its own draws.

    Parameters
    ----------
    values : xarray.DataArray
        Samples along ``dim`` (at least 2); other dimensions are table cells.
    reference : xarray.DataArray
        The other group, samples along ``dim`` (at least 2, any number); its other dims are a
        subset of those of ``values``, with matching coordinates, and it is broadcast over the rest.
    dim : hashable, default "seed"
        The resampled dimension.
    n_boot : int, default 10 000
        Bootstrap resamples.
    confidence_level : float, default 0.95
        Two-sided coverage of the percentile intervals.
    seed : int or numpy.random.Generator
        Explicit random seed (required).

    Returns
    -------
    xarray.Dataset
        ``mean``, ``ci_low``, ``ci_high`` of ``values``; ``delta``, ``delta_ci_low``,
        ``delta_ci_high`` and the two-sided bootstrap ``p`` of the difference of means;
        ``p_min`` (scalar), the resolution of ``p`` (:func:`p_resolution`).

    Raises
    ------
    TypeError
        If an input is not a DataArray.
    ValueError
        On missing/extra dims, mismatched coordinates, NaN/inf values, fewer than 2 samples in a
        group, bad options or a missing seed.
    """
    x, r, table = _aligned_pair(values, reference, dim, paired=False)
    n_boot, confidence_level = _check_options(n_boot, confidence_level)
    rng = make_rng(seed)
    (boot,) = _resampled_means([x], n_boot, rng)
    (boot_ref,) = _resampled_means([r], n_boot, rng)  # independent draws: unpaired
    ds = _summary_dataset(table, x.mean(axis=-1), boot, confidence_level)
    ds = _add_delta(ds, x.mean(axis=-1) - r.mean(axis=-1), boot - boot_ref, confidence_level)
    ds.attrs = _attrs(dim, n_boot, confidence_level, seed, design="unpaired",
                      delta="mean(values) - mean(reference)", p_definition=_P_DEFINITION,
                      n_samples=x.shape[-1], n_reference=r.shape[-1])
    return ds
