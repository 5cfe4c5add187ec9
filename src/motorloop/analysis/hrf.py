"""SPM's canonical haemodynamic response function and the lift-bin selection of P3.

`spm_hrf` follows SPM12's ``spm_hrf.m`` operation for operation: two gamma densities (SPM's
``spm_Gpdf(x, h, l)`` with *rate* l) on a grid of TR / microtime seconds, the undershoot divided by
the ratio, sampled at every microtime-th point (one per TR) and normalised to sum 1.

Lift bins (Mitchell et al. 2021, §3.3 and Supplement): a trial has two stimuli, the start of the FIR
window (pre-lift, bin 0) and lift onset (start of bin 3; 17 bins of 400 ms). Each is given a
canonical HRF sampled at the FIR bins, read as a density over bins (a gamma mixture); with equal
prior weights the posterior that a bin's BOLD comes from the lift process is
h_lift / (h_lift + h_pre), and the lift bins are those where it exceeds a hard threshold (0.5: the
lift process is the more likely source).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import xarray as xr
from scipy import special

__all__ = ["SPM_CANONICAL", "fir_bin_responses", "select_lift_bins", "spm_hrf"]

#: delay of response, delay of undershoot, dispersion of response, dispersion of undershoot,
#: ratio of response to undershoot, onset (s), kernel length (s): SPM's defaults.
SPM_CANONICAL = (6.0, 16.0, 1.0, 1.0, 6.0, 0.0, 32.0)


def _spm_gpdf(x: np.ndarray, h: float, rate: float) -> np.ndarray:
    # SPM's spm_Gpdf(x, h, l) = l^h x^(h-1) exp(-l x) / Gamma(h), its l a rate; SPM's x = 0 cases.
    f = np.zeros_like(x)
    pos = x > 0
    f[pos] = np.exp(
        (h - 1) * np.log(x[pos]) + h * np.log(rate) - rate * x[pos] - special.gammaln(h)
    )
    if h < 1:
        f[x == 0] = np.inf
    elif h == 1:
        f[x == 0] = rate
    return f


def _hrf_params(params: Sequence[float]) -> np.ndarray:
    p = np.asarray(params, dtype=float)
    if p.ndim != 1 or not 1 <= p.size <= 7:
        raise ValueError(f"params: expected 1 to 7 HRF parameters, got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError("params: contains NaN or infinite values")
    full = np.array(SPM_CANONICAL)
    full[: p.size] = p  # like SPM's p(1:length(P)) = P
    if np.any(full[[0, 1, 2, 3, 4, 6]] <= 0):
        raise ValueError(
            f"params: delays, dispersions, ratio and length must be positive, got {full}"
        )
    return full


def spm_hrf(tr: float, params: Sequence[float] = SPM_CANONICAL, microtime: int = 16) -> np.ndarray:
    """Canonical HRF sampled at `tr`, as SPM12's ``spm_hrf(RT, P, T)``.

    Parameters
    ----------
    tr : float
        Sampling interval (scan repeat time) in s.
    params : sequence of float
        Up to 7 parameters (delay of response, delay of undershoot, dispersion of response,
        dispersion of undershoot, ratio, onset, kernel length); missing ones take SPM's defaults
        ``(6, 16, 1, 1, 6, 0, 32)``.
    microtime : int
        Microtime resolution T (samples per TR on the fine grid; SPM's default 16).

    Returns
    -------
    numpy.ndarray, shape (floor(length / tr) + 1,)
        The HRF at 0, tr, 2 tr, ... s, summing to 1.
    """
    tr = float(tr)
    if not np.isfinite(tr) or tr <= 0:
        raise ValueError(f"tr must be a positive finite number of seconds, got {tr}")
    if int(microtime) != microtime or microtime < 1:
        raise ValueError(f"microtime must be a positive integer, got {microtime}")
    p = _hrf_params(params)
    t = int(microtime)
    dt = tr / t
    u = np.arange(0, np.ceil(p[6] / dt) + 1) - p[5] / dt
    hrf = _spm_gpdf(u, p[0] / p[2], dt / p[2]) - _spm_gpdf(u, p[1] / p[3], dt / p[3]) / p[4]
    hrf = hrf[np.arange(0, np.floor(p[6] / tr) + 1).astype(np.int64) * t]
    return hrf / hrf.sum()


def fir_bin_responses(
    n_bins: int = 17,
    bin_width_s: float = 0.4,
    pre_lift_onset_bin: int = 0,
    lift_onset_bin: int = 3,
    params: Sequence[float] = SPM_CANONICAL,
    microtime: int = 16,
) -> xr.Dataset:
    """Canonical responses to the pre-lift and lift events at each FIR bin, and P(lift | bin).

    The HRF is sampled at the bin width (SPM: one FIR bin per scan) and shifted to each event's
    onset bin. Negative values (the undershoot, for long windows) are set to 0: as a mixture
    component a response is a density and an undershoot is no evidence for either event.

    Parameters
    ----------
    n_bins : int
        Number of FIR bins (paper: 17).
    bin_width_s : float
        Bin width in s (paper: 0.4).
    pre_lift_onset_bin, lift_onset_bin : int
        Onset bin of each event (paper: window start 0, lift at the start of bin 3).
    params, microtime
        HRF parameters, see `spm_hrf`.

    Returns
    -------
    xarray.Dataset
        Dim ``fir_bin`` (with coordinate ``time`` = bin start in s from window start):
        ``hrf_pre_lift``, ``hrf_lift`` and ``p_lift`` (0 where neither response has begun).
        ``attrs["lift_peak_bin"]``: bin where the lift response is largest.
    """
    for name, value in (
        ("n_bins", n_bins),
        ("pre_lift_onset_bin", pre_lift_onset_bin),
        ("lift_onset_bin", lift_onset_bin),
    ):
        if int(value) != value:
            raise ValueError(f"{name} must be an integer, got {value}")
    if n_bins < 2:
        raise ValueError(f"n_bins must be at least 2, got {n_bins}")
    if not np.isfinite(bin_width_s) or bin_width_s <= 0:
        raise ValueError(
            f"bin_width_s must be a positive finite number of seconds, got {bin_width_s}"
        )
    if not 0 <= pre_lift_onset_bin < lift_onset_bin < n_bins:
        raise ValueError(
            "need 0 <= pre_lift_onset_bin < lift_onset_bin < n_bins, got "
            f"{pre_lift_onset_bin}, {lift_onset_bin}, {n_bins}"
        )
    hrf = np.clip(spm_hrf(bin_width_s, params, microtime), 0.0, None)
    bins = np.arange(int(n_bins))

    def response(onset: int) -> np.ndarray:
        lag = bins - int(onset)
        inside = (lag >= 0) & (lag < hrf.size)
        return np.where(inside, hrf[np.clip(lag, 0, hrf.size - 1)], 0.0)

    pre, lift = response(pre_lift_onset_bin), response(lift_onset_bin)
    total = pre + lift
    p_lift = np.divide(lift, total, out=np.zeros_like(total), where=total > 0)
    return xr.Dataset(
        {
            "hrf_pre_lift": ("fir_bin", pre),
            "hrf_lift": ("fir_bin", lift),
            "p_lift": ("fir_bin", p_lift),
        },
        coords={"fir_bin": bins, "time": ("fir_bin", bins * float(bin_width_s), {"units": "s"})},
        attrs={
            "lift_peak_bin": int(np.argmax(lift)),
            "pre_lift_onset_bin": int(pre_lift_onset_bin),
            "lift_onset_bin": int(lift_onset_bin),
            "bin_width_s": float(bin_width_s),
            "hrf_params": " ".join(f"{v:g}" for v in _hrf_params(params)),
        },
    )


def select_lift_bins(responses: xr.Dataset | None = None, threshold: float = 0.5) -> np.ndarray:
    """FIR bins whose BOLD is most likely driven by the lift event: P(lift | bin) > threshold.

    Parameters
    ----------
    responses : xarray.Dataset, optional
        Output of `fir_bin_responses` (default: the paper's design, ``fir_bin_responses()``).
    threshold : float
        Hard threshold on the posterior, in [0, 1).

    Returns
    -------
    numpy.ndarray of int
        Selected bin indices in increasing order (paper's design: bins 15 and 16).
    """
    threshold = float(threshold)
    if not 0 <= threshold < 1:
        raise ValueError(f"threshold must lie in [0, 1), got {threshold}")
    resp = fir_bin_responses() if responses is None else responses
    if "p_lift" not in resp or resp["p_lift"].dims != ("fir_bin",):
        raise ValueError(
            "responses: expected a Dataset from fir_bin_responses with p_lift(fir_bin)"
        )
    return resp["fir_bin"].values[resp["p_lift"].values > threshold]
