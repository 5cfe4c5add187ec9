"""Summary statistics of population activity: does a model's activity look like the brain's?

These are read before any CCA or DSA score (P1 §2.3; issue 22): a network whose activity is far
rougher in time, spans another range or lives in fewer dimensions than the recordings is far
from cortex for reasons that the alignment scores do not name.

Every statistic is computed on activity in the recordings' schema, (condition, time, unit):

- ``roughness``: the mean over conditions, consecutive time bins and units of the squared change
  between consecutive bins, divided by the variance of all the values,
  ``mean((x[:, t+1] - x[:, t])**2) / var(x)``. A sine of frequency ``f`` sampled
  every ``dt`` has roughness ``2 (1 - cos(2 pi f dt))`` over whole periods; white noise has 2.
- ``explained_variance_ratio`` over ``pc``: the PCA spectrum of the samples (condition x time)
  by units (:func:`motorloop.analysis.pca.pca_explained_variance_ratio`), and
  ``top3_variance``, the fraction of variance in the first three PCs.
- ``min`` and ``max`` of all values, ``dynamic_range`` = ``max - min``, and
  ``median_unit_range``, the median over units of each unit's max - min.
- ``silent_fraction``: the fraction of units whose standard deviation over conditions and times
  is below ``silent_relative_sd`` times the largest unit's.
- ``saturated_fraction``: the fraction of units that spend at least ``saturated_time_fraction``
  of the samples at ``|x| >= saturation_level``. It needs the activity before mean-centring on a
  bounded scale (a tanh network's state, bounded by 1), so it is NaN when ``unit_mean`` is not
  given (recordings: their square-root rates have no saturating bound).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from motorloop.analysis.pca import pca_explained_variance_ratio
from motorloop.validation import as_neural_data, check_real

TOP_PCS = 3  # the "variance in the top 3 PCs"


def roughness(data: xr.DataArray | np.ndarray) -> float:
    """Mean squared change between consecutive time bins over the variance of all values.

    Parameters
    ----------
    data : xarray.DataArray or numpy.ndarray
        Activity (condition, time, unit) with at least two time bins, not constant.

    Returns
    -------
    float
        ``mean((x[:, t+1] - x[:, t])**2) / var(x)`` (dimensionless; invariant to offset and
        scale).

    Raises
    ------
    ValueError
        If there are fewer than two time bins or every value is the same.
    """
    x = as_neural_data(data, "data").values
    if x.shape[1] < 2:
        raise ValueError(f"data: roughness needs at least 2 time bins, got {x.shape[1]}")
    variance = x.var()
    if not variance > 0:
        raise ValueError("data: every value is the same; roughness is undefined")
    return float(np.mean(np.diff(x, axis=1) ** 2) / variance)


def silent_fraction(data: xr.DataArray | np.ndarray, relative_sd: float) -> float:
    """Fraction of units whose sd over conditions and times is below ``relative_sd`` times the
    largest unit sd (scale-free, so models and recordings share one threshold)."""
    relative_sd = check_real(relative_sd, "silent_relative_sd", minimum=0.0, maximum=1.0)
    x = as_neural_data(data, "data").values
    sd = x.reshape(-1, x.shape[-1]).std(axis=0)
    if not sd.max() > 0:
        return 1.0
    return float(np.mean(sd < relative_sd * sd.max()))


def saturated_fraction(raw: xr.DataArray | np.ndarray, level: float,
                       time_fraction: float) -> float:
    """Fraction of units with ``|raw| >= level`` in at least ``time_fraction`` of their samples.

    Parameters
    ----------
    raw : xarray.DataArray or numpy.ndarray
        Activity on its own bounded scale (condition, time, unit), not mean-centred.
    level : float
        The magnitude counted as saturated (0.9 for a tanh state bounded by 1).
    time_fraction : float
        In (0, 1]: the fraction of a unit's samples that must be saturated.
    """
    level = check_real(level, "saturation_level", minimum=0.0)
    time_fraction = check_real(time_fraction, "saturated_time_fraction", minimum=0.0,
                               maximum=1.0, exclusive_minimum=True)
    x = as_neural_data(raw, "raw").values
    at_bound = np.abs(x.reshape(-1, x.shape[-1])) >= level
    return float(np.mean(at_bound.mean(axis=0) >= time_fraction))


def activity_stats(rates: xr.DataArray, unit_mean: xr.DataArray | None = None, *,
                   silent_relative_sd: float, saturation_level: float,
                   saturated_time_fraction: float) -> xr.Dataset:
    """Every statistic of this module for one dataset.

    Parameters
    ----------
    rates : xarray.DataArray
        Activity (condition, time, unit), as the comparisons read it (mean-centred or not).
    unit_mean : xarray.DataArray, optional
        Over ``unit``: the per-unit mean that was subtracted from ``rates`` (a model's activity
        keeps it); ``rates + unit_mean`` is the activity on its own scale, for
        :func:`saturated_fraction`. None: ``saturated_fraction`` is NaN.
    silent_relative_sd, saturation_level, saturated_time_fraction : float
        See :func:`silent_fraction` and :func:`saturated_fraction`.

    Returns
    -------
    xarray.Dataset
        Scalars ``roughness``, ``top3_variance``, ``min``, ``max``, ``dynamic_range``,
        ``median_unit_range``, ``silent_fraction``, ``saturated_fraction``, ``n_units``, and
        ``explained_variance_ratio`` over ``pc`` (1, 2, ...).
    """
    data = as_neural_data(rates, "rates")
    x = data.values
    spectrum = pca_explained_variance_ratio(data).values
    unit_range = (x.max(axis=(0, 1)) - x.min(axis=(0, 1)))
    saturated = np.nan
    if unit_mean is not None:
        mean = np.asarray(unit_mean, dtype=float)
        if mean.shape != (x.shape[-1],):
            raise ValueError(f"unit_mean: expected one value per unit ({x.shape[-1]}), got "
                             f"shape {mean.shape}")
        saturated = saturated_fraction(x + mean[None, None, :], saturation_level,
                                       saturated_time_fraction)
    scalars = {
        "roughness": roughness(data),
        "top3_variance": float(spectrum[:TOP_PCS].sum()),
        "min": float(x.min()),
        "max": float(x.max()),
        "dynamic_range": float(x.max() - x.min()),
        "median_unit_range": float(np.median(unit_range)),
        "silent_fraction": silent_fraction(data, silent_relative_sd),
        "saturated_fraction": saturated,
        "n_units": int(x.shape[-1]),
    }
    ds = xr.Dataset({k: ((), v) for k, v in scalars.items()})
    ds["explained_variance_ratio"] = ("pc", spectrum)
    ds = ds.assign_coords(pc=np.arange(1, spectrum.size + 1))
    ds["roughness"].attrs["long_name"] = "mean squared bin-to-bin change / variance"
    return ds
