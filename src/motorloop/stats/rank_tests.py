"""Rank and distribution tests: Friedman / Iman-Davenport, Holm, Kruskal-Wallis, Anderson-Darling,
Weibull fits.

Thin, validated wrappers around scipy and statsmodels that return :class:`xarray.Dataset` objects
(ready for the tidy CSV + NetCDF tables), with explicit seeds for every Monte-Carlo p-value.

- :func:`friedman`: Friedman chi2 (scipy) and the Iman-Davenport F correction (Demšar 2006, eq. 2:
  ``F = (N - 1) chi2 / (N (k - 1) - chi2)`` on ``k - 1`` and ``(k - 1)(N - 1)`` degrees of
  freedom), vectorised over any extra dimension (e.g. one test per monkey).
- :func:`holm`: Holm-Bonferroni step-down (statsmodels ``multipletests(method='holm')``), raw and
  adjusted p side by side; :func:`holm_near_alpha` flags Holm decisions that the Monte-Carlo
  error of bootstrap p-values could flip.
- :func:`kruskal_wallis`: Kruskal-Wallis H across groups of any size (scipy).
- :func:`anderson_darling` and :func:`anderson_darling_resampled`: k-sample Anderson-Darling with a
  permutation p-value, and the P3 variant that resamples the larger sample to the smaller's size.
- :func:`weibull_goodness_of_fit`: two-parameter Weibull (location 0) maximum-likelihood fit and
  its Monte-Carlo Anderson-Darling goodness of fit. (The fit alone, without the Monte-Carlo cost,
  is ``motorloop.analysis.weibull.fit_weibull``.)
"""

from __future__ import annotations

import warnings
from collections.abc import Hashable, Mapping, Sequence

import numpy as np
import xarray as xr
from scipy import stats
from statsmodels.stats.multitest import multipletests

from motorloop.stats.bootstrap import as_sample, check_dataarray, check_level, make_rng
from motorloop.validation import check_integer, check_real

__all__ = [
    "anderson_darling",
    "anderson_darling_resampled",
    "friedman",
    "holm",
    "holm_near_alpha",
    "iman_davenport",
    "kruskal_wallis",
    "weibull_goodness_of_fit",
]


# --------------------------------------------------------------------------- Friedman


def iman_davenport(chi2, n_blocks: int, n_treatments: int) -> tuple[np.ndarray, np.ndarray]:
    """Iman-Davenport F statistic and its p-value from a Friedman chi2.

    Parameters
    ----------
    chi2 : array_like
        Friedman statistic(s), each in ``[0, N (k - 1)]``.
    n_blocks : int
        N, the number of blocks (sessions), at least 2.
    n_treatments : int
        k, the number of treatments (rows, models), at least 2.

    Returns
    -------
    f, p : numpy.ndarray
        ``F = (N - 1) chi2 / (N (k - 1) - chi2)``, F-distributed on ``(k - 1, (k - 1)(N - 1))``
        degrees of freedom under the null; ``F = inf`` and ``p = 0`` at the maximum
        ``chi2 = N (k - 1)`` (identical rankings in every block).
    """
    n = check_integer(n_blocks, "n_blocks", 2)
    k = check_integer(n_treatments, "n_treatments", 2)
    chi2 = np.asarray(chi2, dtype=float)
    if not np.all(np.isfinite(chi2)) or np.any(chi2 < 0):
        raise ValueError("chi2 must be finite and non-negative")
    if np.any(chi2 > n * (k - 1) * (1 + 1e-12)):
        raise ValueError(f"chi2 cannot exceed N (k - 1) = {n * (k - 1)}")
    denominator = n * (k - 1) - chi2
    at_max = np.isclose(denominator, 0.0, atol=1e-9 * n * k)
    f = np.where(at_max, np.inf, (n - 1) * chi2 / np.where(at_max, 1.0, denominator))
    p = np.where(at_max, 0.0, stats.f.sf(np.where(at_max, 0.0, f), k - 1, (k - 1) * (n - 1)))
    return f, p


def friedman(values: xr.DataArray, *, treatment_dim: Hashable = "model",
             block_dim: Hashable = "session") -> xr.Dataset:
    """Friedman test with the Iman-Davenport correction, one test per extra-dimension cell.

    Parameters
    ----------
    values : xarray.DataArray
        Scores with a treatment dimension (k >= 3 rows, e.g. Monkey + five models) and a block
        dimension (N >= 2 sessions); any further dimension (e.g. ``monkey``) gives separate tests.
    treatment_dim : hashable, default "model"
        The dimension whose entries are ranked within each block.
    block_dim : hashable, default "session"
        The blocks.

    Returns
    -------
    xarray.Dataset
        ``chi2`` and ``p_chi2`` (scipy.stats.friedmanchisquare, tie-corrected, chi2 on ``k - 1``
        df), ``f_id`` and ``p_f_id`` (Iman-Davenport), and the degrees of freedom ``df_chi2``,
        ``df1_f_id``, ``df2_f_id``, over the remaining dimensions.

    Raises
    ------
    TypeError
        If ``values`` is not a DataArray.
    ValueError
        On missing dims, k < 3 or N < 2, NaN/inf values, or every block being all ties.
    """
    check_dataarray(values, "values", (treatment_dim, block_dim), (3, 2))
    if treatment_dim == block_dim:
        raise ValueError("treatment_dim and block_dim must differ")
    cell_dims = tuple(d for d in values.dims if d not in (treatment_dim, block_dim))
    x = np.asarray(values.transpose(*cell_dims, treatment_dim, block_dim).values, dtype=float)
    k, n = x.shape[-2:]
    with np.errstate(invalid="ignore", divide="ignore"):
        res = stats.friedmanchisquare(*np.moveaxis(x, -2, 0), axis=-1)
    chi2 = np.asarray(res.statistic, dtype=float)
    if not np.all(np.isfinite(chi2)):
        raise ValueError("Friedman test undefined: all values tie within every block")
    f, p_f = iman_davenport(chi2, n, k)
    coords = {c: v for c, v in values.coords.items()
              if treatment_dim not in v.dims and block_dim not in v.dims}
    ds = xr.Dataset(
        {"chi2": (cell_dims, chi2), "p_chi2": (cell_dims, np.asarray(res.pvalue, dtype=float)),
         "f_id": (cell_dims, f), "p_f_id": (cell_dims, p_f),
         "df_chi2": k - 1, "df1_f_id": k - 1, "df2_f_id": (k - 1) * (n - 1)},
        coords=coords)
    ds.attrs = {"method": "Friedman with Iman-Davenport F", "treatment_dim": str(treatment_dim),
                "block_dim": str(block_dim), "n_treatments": k, "n_blocks": n}
    return ds


# --------------------------------------------------------------------------- Holm


def _holm_rows(p: np.ndarray, alpha: float) -> tuple[np.ndarray, np.ndarray]:
    """Holm on every row of ``p`` (..., m): reject and adjusted p, shaped like ``p``."""
    flat = p.reshape(-1, p.shape[-1])
    rows = [multipletests(row, alpha=alpha, method="holm")[:2] for row in flat]
    reject = np.array([r for r, _ in rows], dtype=bool).reshape(p.shape)
    adjusted = np.array([a for _, a in rows], dtype=float).reshape(p.shape)
    return reject, adjusted


def holm(p_values, *, dim: Hashable = "comparison", alpha: float = 0.05) -> xr.Dataset:
    """Holm-Bonferroni step-down correction; raw and adjusted p side by side.

    The family is the set of p-values along ``dim``; any other dimension (e.g. ``monkey``) gives
    separate families. ``reject`` follows the true step-down: sorted p-values are compared with
    ``alpha / (m - i)`` and testing stops at the first that fails, so a later p below its own
    threshold is not rejected (statsmodels ``multipletests(method='holm')``).

    Parameters
    ----------
    p_values : xarray.DataArray or 1-D array_like
        P-values in [0, 1]; a plain 1-D array is given the dimension ``dim``.
    dim : hashable, default "comparison"
        The dimension that holds one family of comparisons.
    alpha : float, default 0.05
        Family-wise error rate.

    Returns
    -------
    xarray.Dataset
        ``p_raw``, ``p_holm`` (adjusted, monotone, at most 1) and ``reject`` (bool), shaped like
        ``p_values``.

    Raises
    ------
    ValueError
        On a missing ``dim``, an empty family, NaN or values outside [0, 1], or a bad ``alpha``.
    """
    if not isinstance(p_values, xr.DataArray):
        p_values = xr.DataArray(as_sample(p_values, "p_values", 1), dims=(dim,))
    check_dataarray(p_values, "p_values", (dim,), (1,))
    alpha = check_level(alpha, "alpha")
    if np.any((p_values.values < 0) | (p_values.values > 1)):
        raise ValueError("p_values must lie in [0, 1]")
    order = tuple(d for d in p_values.dims if d != dim) + (dim,)
    p = p_values.transpose(*order).astype(float)
    reject, adjusted = _holm_rows(np.asarray(p.values), alpha)
    ds = xr.Dataset({"p_raw": p, "p_holm": p.copy(data=adjusted), "reject": p.copy(data=reject)})
    ds = ds.transpose(*p_values.dims)
    ds.attrs = {"method": "holm", "alpha": alpha, "family_dim": str(dim),
                "n_comparisons": p_values.sizes[dim]}
    return ds


def holm_near_alpha(p_values: xr.DataArray, se: xr.DataArray, *, dim: Hashable = "comparison",
                    alpha: float = 0.05, width: float = 2.0) -> xr.DataArray:
    """Holm decisions that could change if each raw p moved by up to ``width`` standard errors.

    Holm's rejections can only shrink as any raw p grows, so every p within its band gives a
    decision between those of the lower ends (``p - width se``) and of the upper ends
    (``p + width se``): a comparison is near alpha when these two differ.

    Parameters
    ----------
    p_values, se : xarray.DataArray
        Raw bootstrap p-values and their Monte-Carlo standard errors
        (:func:`motorloop.stats.bootstrap.p_mc_se`), of one shape.
    dim : hashable, default "comparison"
        The dimension that holds one family (as :func:`holm`).
    alpha : float, default 0.05
        Family-wise error rate.
    width : float, default 2
        Standard errors on either side of each p.

    Returns
    -------
    xarray.DataArray
        Boolean, shaped like ``p_values``.
    """
    margin = check_real(width, "width", 0) * se
    low, high = ((p_values + sign * margin).clip(0.0, 1.0) for sign in (-1.0, 1.0))
    return holm(low, dim=dim, alpha=alpha)["reject"] != holm(high, dim=dim, alpha=alpha)["reject"]


# --------------------------------------------------------------------------- Kruskal-Wallis


def _named_samples(samples, min_groups: int, min_size: int) -> dict[str, np.ndarray]:
    if isinstance(samples, Mapping):
        items = [(str(k), v) for k, v in samples.items()]
    elif isinstance(samples, Sequence) and not isinstance(samples, (str, bytes)):
        items = [(str(i), v) for i, v in enumerate(samples)]
    else:
        raise TypeError("samples must be a mapping or sequence of 1-D samples, got "
                        f"{type(samples).__name__}")
    if len(items) < min_groups:
        raise ValueError(f"need at least {min_groups} samples, got {len(items)}")
    return {name: as_sample(v, f"sample {name!r}", min_size) for name, v in items}


def _sizes(named: dict[str, np.ndarray]) -> xr.DataArray:
    return xr.DataArray([len(v) for v in named.values()], dims=("group",),
                        coords={"group": list(named)})


def _check_distinct(named: dict[str, np.ndarray], test: str) -> None:
    if np.ptp(np.concatenate(list(named.values()))) == 0:
        raise ValueError(f"{test} undefined: all values are identical")


def kruskal_wallis(groups) -> xr.Dataset:
    """Kruskal-Wallis H test across groups of any size (scipy.stats.kruskal, tie-corrected).

    Parameters
    ----------
    groups : mapping of str to 1-D array_like, or sequence of 1-D array_like
        At least 2 groups (e.g. model families) of at least 2 finite values each.

    Returns
    -------
    xarray.Dataset
        ``h``, ``p`` (chi2 on ``df = k - 1``), ``df``, and ``n`` per ``group``.

    Raises
    ------
    TypeError
        If ``groups`` is neither a mapping nor a sequence.
    ValueError
        On fewer than 2 groups, a group with fewer than 2 values, NaN/inf, or all values equal.
    """
    named = _named_samples(groups, 2, 2)
    _check_distinct(named, "Kruskal-Wallis")
    res = stats.kruskal(*named.values())
    ds = xr.Dataset({"h": res.statistic, "p": res.pvalue, "df": len(named) - 1,
                     "n": _sizes(named)})
    ds.attrs = {"method": "Kruskal-Wallis H (scipy.stats.kruskal)"}
    return ds


# --------------------------------------------------------------------------- Anderson-Darling


def anderson_darling(samples, *, n_resamples: int = 9999, seed) -> xr.Dataset:
    """k-sample Anderson-Darling test (midrank variant) with a permutation p-value.

    scipy's tabulated p-value is clamped to [0.001, 0.25]; the permutation p-value
    (``scipy.stats.PermutationMethod``) is not, and its smallest value is
    ``1 / (n_resamples + 1)``.

    Parameters
    ----------
    samples : mapping of str to 1-D array_like, or sequence of 1-D array_like
        At least 2 samples of at least 2 finite values each (e.g. pre/post vs rotation states).
    n_resamples : int, default 9999
        Permutations for the p-value.
    seed : int or numpy.random.Generator
        Explicit random seed (required).

    Returns
    -------
    xarray.Dataset
        ``statistic`` (normalised A², scipy.stats.anderson_ksamp), ``p`` (permutation) and ``n``
        per ``group``.

    Raises
    ------
    TypeError
        If ``samples`` is neither a mapping nor a sequence.
    ValueError
        On fewer than 2 samples, a sample of fewer than 2 values, NaN/inf, all values identical,
        a bad ``n_resamples`` or a missing seed.
    """
    named = _named_samples(samples, 2, 2)
    _check_distinct(named, "Anderson-Darling")
    n_resamples = check_integer(n_resamples, "n_resamples", 1)
    method = stats.PermutationMethod(n_resamples=n_resamples, rng=make_rng(seed))
    res = stats.anderson_ksamp(list(named.values()), variant="midrank", method=method)
    ds = xr.Dataset({"statistic": res.statistic, "p": res.pvalue, "n": _sizes(named)})
    ds.attrs = {"method": "k-sample Anderson-Darling (midrank), permutation p",
                "n_resamples": n_resamples}
    return ds


def _ad_tabulated(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*p-value.*", category=UserWarning)
        res = stats.anderson_ksamp([a, b], variant="midrank")
    return float(res.statistic), float(res.pvalue)


def anderson_darling_resampled(sample, target, *, n_repeats: int = 1000, seed) -> xr.Dataset:
    """Anderson-Darling between ``target`` and bootstrap resamples of the larger ``sample``.

    P3's check that the pre/post vs rotation difference is not an artefact of unequal sample
    sizes: ``sample`` (pre/post) is resampled with replacement to ``len(target)`` (rotation) and the
    two-sample A² is computed, ``n_repeats`` times.

    Parameters
    ----------
    sample : 1-D array_like
        The larger sample (at least as long as ``target``), resampled.
    target : 1-D array_like
        The smaller sample, kept as is (at least 2 values).
    n_repeats : int, default 1000
        Resamples.
    seed : int or numpy.random.Generator
        Explicit random seed (required).

    Returns
    -------
    xarray.Dataset
        ``statistic`` and ``p_tabulated`` per ``repeat``, and their medians
        ``statistic_median`` and ``p_tabulated_median``. ``p_tabulated`` is scipy's interpolated
        p-value, clamped to [0.001, 0.25] (a permutation p per repeat would cost n_repeats x
        n_resamples tests).

    Raises
    ------
    ValueError
        If ``sample`` is shorter than ``target``, on NaN/inf, fewer than 2 values, identical
        values, a bad ``n_repeats`` or a missing seed.
    """
    a = as_sample(sample, "sample", 2)
    b = as_sample(target, "target", 2)
    if a.size < b.size:
        raise ValueError(f"sample ({a.size} values) must be at least as long as target "
                         f"({b.size}): the larger sample is resampled to the smaller's size")
    _check_distinct({"sample": a, "target": b}, "Anderson-Darling")
    n_repeats = check_integer(n_repeats, "n_repeats", 1)
    rng = make_rng(seed)
    draws = rng.choice(a, size=(n_repeats, b.size), replace=True)
    results = np.array([_ad_tabulated(d, b) if np.ptp(np.r_[d, b]) > 0 else (np.nan, np.nan)
                        for d in draws])
    ds = xr.Dataset({"statistic": ("repeat", results[:, 0]),
                     "p_tabulated": ("repeat", results[:, 1])})
    ds["statistic_median"] = ds["statistic"].median()
    ds["p_tabulated_median"] = ds["p_tabulated"].median()
    ds.attrs = {"method": "2-sample Anderson-Darling (midrank) after resampling sample to "
                          "len(target) with replacement; p tabulated, clamped to [0.001, 0.25]",
                "n_repeats": n_repeats, "n_sample": a.size, "n_target": b.size}
    return ds


# --------------------------------------------------------------------------- Weibull


def _positive_sample(x) -> np.ndarray:
    arr = as_sample(x, "x", 3)
    if np.any(arr <= 0):
        raise ValueError("x must be strictly positive for a Weibull with location 0")
    if np.ptp(arr) == 0:
        raise ValueError("x must not be constant: the Weibull fit is undefined")
    return arr


def weibull_goodness_of_fit(x, *, n_mc_samples: int = 9999, seed) -> xr.Dataset:
    """Anderson-Darling goodness of fit of a two-parameter Weibull (location 0), Monte-Carlo p.

    Uses ``scipy.stats.goodness_of_fit(weibull_min, x, known_params={'loc': 0}, statistic='ad')``:
    shape and scale are fitted by maximum likelihood to ``x`` and to each simulated sample, so the
    p-value accounts for the fit (``scipy.stats.anderson(dist='weibull_min')`` would fit a
    location too).

    Parameters
    ----------
    x : 1-D array_like
        At least 3 strictly positive, not all equal, finite values.
    n_mc_samples : int, default 9999
        Monte-Carlo samples for the null distribution of A².
    seed : int or numpy.random.Generator
        Explicit random seed (required).

    Returns
    -------
    xarray.Dataset
        ``shape`` (scipy's ``c``) and ``scale``, the maximum-likelihood fit with loc 0 (equal to
        ``scipy.stats.weibull_min.fit(x, floc=0)``), ``statistic`` (A²), ``p`` and ``n``.

    Raises
    ------
    ValueError
        On a wrong shape, NaN/inf, non-positive or constant values, fewer than 3 values, a bad
        ``n_mc_samples`` or a missing seed.
    """
    arr = _positive_sample(x)
    n_mc_samples = check_integer(n_mc_samples, "n_mc_samples", 1)
    res = stats.goodness_of_fit(stats.weibull_min, arr, known_params={"loc": 0}, statistic="ad",
                                n_mc_samples=n_mc_samples, rng=make_rng(seed))
    ds = xr.Dataset({"shape": float(res.fit_result.params.c),
                     "scale": float(res.fit_result.params.scale),
                     "statistic": float(res.statistic), "p": float(res.pvalue), "n": arr.size})
    ds.attrs = {"method": "Anderson-Darling goodness of fit, Weibull loc = 0, Monte-Carlo p "
                          "(scipy.stats.goodness_of_fit)", "n_mc_samples": n_mc_samples}
    return ds
