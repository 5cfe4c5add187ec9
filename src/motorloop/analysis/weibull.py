"""Weibull models of error distances and the DTDM, TDM and CVaR errors of P3 (Mitchell et al. 2021).

Distances d_p between samples (states, beta vectors, prediction errors) are modelled with a
two-parameter Weibull (location 0), p(d; k, lam) = k/lam (d/lam)^(k-1) exp(-(d/lam)^k), fitted by
maximum likelihood. The paper writes gamma for the shape k and beta for the scale lam.

Conventions
-----------
- The value distribution is over rewards R = -d (paper §3.2): a larger distance is a worse outcome.
- DTDM error = KL(W_i || W_e), closed form of Bauckhage (2013), arXiv:1310.3713.
- TDM error = E_e[d] - E_i[d] = E_i[R] - E_e[R]: positive when the error distances are larger.
- CVaR error at level alpha = CVaR_alpha(R_i) - CVaR_alpha(R_e), where CVaR_alpha(R) is the
  expectation of the lower alpha-tail of the reward, i.e. minus the mean of the largest alpha
  fraction of distances. So it equals E_e[d | d >= q_e] - E_i[d | d >= q_i], with q the (1 - alpha)
  quantile of each distribution, and is positive when the error distribution's worst outcomes are
  farther from the goal. All three errors are computed from the fitted Weibulls.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import xarray as xr
from scipy import special, stats
from scipy.spatial import distance

# torch is imported inside the *_torch functions: only the robot's model update needs it, and the
# behaviour and fMRI analyses should not pay its import time.
if TYPE_CHECKING:
    import torch

__all__ = [
    "WeibullParams",
    "cvar_error",
    "distributional_errors",
    "dtdm_error",
    "fit_weibull",
    "fit_weibull_torch",
    "pairwise_distances",
    "tdm_error",
    "weibull_kl",
    "weibull_kl_torch",
    "weibull_mean",
    "weibull_upper_tail_mean",
]


class WeibullParams(NamedTuple):
    """Two-parameter Weibull (location 0): shape k (paper: gamma) and scale lam (paper: beta)."""

    shape: float
    scale: float


def _params(p, name: str) -> WeibullParams:
    try:
        shape, scale = (float(v) for v in p)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: expected (shape, scale), got {p!r}") from exc
    for label, value in (("shape", shape), ("scale", scale)):
        if not np.isfinite(value) or value <= 0:
            raise ValueError(f"{name}: {label} must be positive and finite, got {value}")
    return WeibullParams(shape, scale)


def _distances(x, name: str) -> np.ndarray:
    d = np.asarray(x, dtype=float)
    if d.ndim != 1:
        raise ValueError(f"{name}: expected a 1-D array of distances, got shape {d.shape}")
    if not np.all(np.isfinite(d)):
        raise ValueError(f"{name}: contains NaN or infinite values")
    if d.size < 2 or np.unique(d).size < 2:
        raise ValueError(
            f"{name}: a Weibull fit needs at least two distinct values, got {d.size} "
            f"samples with {np.unique(d).size} distinct"
        )
    if np.any(d <= 0):
        # log(0) has no likelihood under a location-0 Weibull; dropping zeros would bias the fit.
        raise ValueError(
            f"{name}: {int(np.sum(d <= 0))} of {d.size} distances are <= 0; a "
            "location-0 Weibull needs positive values"
        )
    return d


def fit_weibull(x, name: str = "distances") -> WeibullParams:
    """Maximum-likelihood two-parameter Weibull (location fixed at 0).

    Parameters
    ----------
    x : array-like, shape (n,)
        Positive distances (numpy array or 1-D `xarray.DataArray`), at least two distinct values.
    name : str
        Name used in error messages.

    Returns
    -------
    WeibullParams
        ``(shape, scale)`` from ``scipy.stats.weibull_min.fit(x, floc=0)``.
    """
    d = _distances(x, name)
    shape, _, scale = stats.weibull_min.fit(d, floc=0)
    return WeibullParams(float(shape), float(scale))


def weibull_mean(p) -> float:
    """Mean lam * Gamma(1 + 1/k) of a Weibull given as ``(shape, scale)``."""
    k, lam = _params(p, "p")
    return float(lam * special.gamma(1.0 + 1.0 / k))


def weibull_upper_tail_mean(p, alpha: float = 0.1) -> float:
    """Mean of the largest `alpha` fraction of a Weibull, E[d | d >= q_(1 - alpha)].

    Closed form lam * Gamma(1 + 1/k) * Q(1 + 1/k, -log alpha) / alpha, with Q the regularised upper
    incomplete gamma function; alpha = 1 gives the mean.

    Parameters
    ----------
    p : (shape, scale)
        The Weibull.
    alpha : float
        Tail probability in (0, 1].

    Returns
    -------
    float
    """
    k, lam = _params(p, "p")
    alpha = float(alpha)
    if not 0 < alpha <= 1:
        raise ValueError(f"alpha must lie in (0, 1], got {alpha}")
    a = 1.0 + 1.0 / k
    return float(lam * special.gamma(a) * special.gammaincc(a, -np.log(alpha)) / alpha)


def _kl_formula(k1, l1, k2, l2, log, exp, lgamma):
    # One formula for numpy and torch: the array library's log, exp and log-gamma are passed in.
    # exp(k2 log(l1/l2) + lgamma(.)) instead of a power times gamma, which overflow first.
    return (
        log(k1)
        - k1 * log(l1)
        - log(k2)
        + k2 * log(l2)
        + (k1 - k2) * (log(l1) - np.euler_gamma / k1)
        + exp(k2 * log(l1 / l2) + lgamma(k2 / k1 + 1.0))
        - 1.0
    )


def weibull_kl(p1, p2) -> float:
    """KL(W1 || W2) between two Weibulls, closed form (Bauckhage 2013, arXiv:1310.3713).

    KL = log(k1 / l1^k1) - log(k2 / l2^k2) + (k1 - k2)(log l1 - euler_gamma / k1)
         + (l1 / l2)^k2 Gamma(k2 / k1 + 1) - 1

    Parameters
    ----------
    p1, p2 : (shape, scale)
        W1 and W2.

    Returns
    -------
    float
        The divergence in nats (>= 0, 0 only for identical parameters).
    """
    k1, l1 = _params(p1, "p1")
    k2, l2 = _params(p2, "p2")
    return float(_kl_formula(k1, l1, k2, l2, np.log, np.exp, special.gammaln))


def _as_float64(name: str, value) -> torch.Tensor:
    import torch

    t = torch.as_tensor(value, dtype=torch.float64)
    if not bool(torch.all(torch.isfinite(t))) or not bool(torch.all(t > 0)):
        raise ValueError(f"{name}: must be positive and finite")
    return t


def weibull_kl_torch(shape1, scale1, shape2, scale2) -> torch.Tensor:
    """Differentiable `weibull_kl` in float64 torch (broadcasts over its arguments).

    Parameters
    ----------
    shape1, scale1, shape2, scale2 : torch.Tensor or float
        Parameters of W1 and W2; tensors keep their autograd graph (cast to float64).

    Returns
    -------
    torch.Tensor
        KL(W1 || W2), float64, with the broadcast shape of the arguments.
    """
    k1 = _as_float64("shape1", shape1)
    l1 = _as_float64("scale1", scale1)
    k2 = _as_float64("shape2", shape2)
    l2 = _as_float64("scale2", scale2)
    import torch

    return _kl_formula(k1, l1, k2, l2, torch.log, torch.exp, torch.lgamma)


def _shape_score(k: torch.Tensor, log_y: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    # Profile-likelihood equation g(k) = 1/k + mean(log y) - sum(y^k log y)/sum(y^k) and g'(k).
    import torch

    w = torch.softmax(k * log_y, dim=0)
    m1 = (w * log_y).sum()
    m2 = (w * log_y**2).sum()
    return 1.0 / k + log_y.mean() - m1, -1.0 / k**2 - (m2 - m1**2)


def fit_weibull_torch(
    distances: torch.Tensor, n_iter: int = 100, tol: float = 1e-12
) -> tuple[torch.Tensor, torch.Tensor]:
    """Differentiable maximum-likelihood Weibull fit (location 0), for the robot's DTDM update.

    Newton's method on the profile-likelihood equation of the shape runs without gradient; one
    final Newton step from the solution carries the gradient, which then equals the
    implicit-function gradient of the MLE. The scale is (mean d^k)^(1/k).

    Parameters
    ----------
    distances : torch.Tensor, shape (n,)
        Positive distances (e.g. prediction-error norms); at least two distinct values.
    n_iter : int
        Most Newton iterations.
    tol : float
        Stop when a Newton step changes the shape by less than this.

    Returns
    -------
    tuple of torch.Tensor
        ``(shape, scale)``, float64 scalars connected to `distances`' graph.
    """
    import torch

    d = torch.as_tensor(distances, dtype=torch.float64)
    if d.ndim != 1:
        raise ValueError(f"distances: expected shape (n,), got {tuple(d.shape)}")
    if not bool(torch.all(torch.isfinite(d))):
        raise ValueError("distances: contains NaN or infinite values")
    if d.numel() < 2 or torch.unique(d.detach()).numel() < 2:
        raise ValueError("distances: a Weibull fit needs at least two distinct values")
    if bool(torch.any(d <= 0)):
        raise ValueError("distances: a location-0 Weibull needs positive values")
    # The shape is scale-free: fitting d / max(d) keeps y^k in range for large k.
    c = d.detach().max()
    log_y = torch.log(d / c)
    with torch.no_grad():
        k = torch.pi / (np.sqrt(6.0) * log_y.std())  # moment estimate: var(log d) = pi^2/(6 k^2)
        for _ in range(int(n_iter)):
            g, dg = _shape_score(k, log_y)
            step = g / dg
            k_new = torch.where(k - step > 0, k - step, k / 2)
            converged = bool(torch.abs(k_new - k) < tol)
            k = k_new
            if converged:
                break
    g, dg = _shape_score(k, log_y)
    k = k - g / dg.detach()
    scale = c * torch.exp(
        torch.logsumexp(k * log_y, dim=0) / k
        - torch.log(torch.tensor(float(d.numel()), dtype=torch.float64)) / k
    )
    return k, scale


def dtdm_error(ideal, error) -> float:
    """DTDM error KL(W_i || W_e) (paper eq. 7); `ideal` and `error` are ``(shape, scale)``."""
    return weibull_kl(ideal, error)


def tdm_error(ideal, error) -> float:
    """TDM error: mean distance under W_e minus under W_i (= E_i[R] - E_e[R] with R = -d)."""
    return weibull_mean(error) - weibull_mean(ideal)


def cvar_error(ideal, error, alpha: float = 0.1) -> float:
    """CVaR error CVaR_alpha(R_i) - CVaR_alpha(R_e), R = -d: difference of upper-tail distances.

    Parameters
    ----------
    ideal, error : (shape, scale)
        W_i and W_e.
    alpha : float
        Tail probability in (0, 1]; the lower alpha-tail of the reward is the upper alpha-tail of
        the distance. alpha = 1 gives the TDM error.

    Returns
    -------
    float
    """
    return weibull_upper_tail_mean(error, alpha) - weibull_upper_tail_mean(ideal, alpha)


def distributional_errors(d_ideal, d_error, alpha: float = 0.1) -> xr.Dataset:
    """Fit W_i and W_e to two sets of distances and compute the DTDM, TDM and CVaR errors.

    Parameters
    ----------
    d_ideal, d_error : array-like, shape (n,)
        Positive distances of the ideal (e.g. pre/post vs pre/post) and error (pre/post vs rot)
        comparisons.
    alpha : float
        CVaR tail probability, see `cvar_error`.

    Returns
    -------
    xarray.Dataset
        ``shape``, ``scale``, ``mean``, ``n_samples`` over dim ``distribution`` (ideal, error);
        scalars ``dtdm_error``, ``tdm_error``, ``cvar_error``; ``attrs["alpha"]``.
    """
    fits = [fit_weibull(d_ideal, "d_ideal"), fit_weibull(d_error, "d_error")]
    ideal, error = fits
    return xr.Dataset(
        {
            "shape": ("distribution", [p.shape for p in fits]),
            "scale": ("distribution", [p.scale for p in fits]),
            "mean": ("distribution", [weibull_mean(p) for p in fits]),
            "n_samples": ("distribution", [np.asarray(d_ideal).size, np.asarray(d_error).size]),
            "dtdm_error": dtdm_error(ideal, error),
            "tdm_error": tdm_error(ideal, error),
            "cvar_error": cvar_error(ideal, error, alpha),
        },
        coords={"distribution": ["ideal", "error"]},
        attrs={"alpha": float(alpha), "kl_direction": "KL(ideal || error)"},
    )


def _samples(x, name: str) -> np.ndarray:
    arr = np.asarray(x, dtype=float)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2:
        raise ValueError(f"{name}: expected shape (sample,) or (sample, feature), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: contains NaN or infinite values")
    return arr


def pairwise_distances(x, y=None, p: float = 2.0) -> np.ndarray:
    """L_p distances d_p between samples, flattened into one distribution.

    Parameters
    ----------
    x : array-like, shape (n,) or (n, feature)
        Samples (scalars such as roll states, or vectors such as beta vectors).
    y : array-like, shape (m,) or (m, feature), optional
        Second set. Without it, the n (n - 1) / 2 distances between distinct samples of `x`
        (each unordered pair once); with it, all n * m distances between `x` and `y`, in row-major
        order (x index major).
    p : float
        Order of the Minkowski distance, >= 1 (2: Euclidean).

    Returns
    -------
    numpy.ndarray, shape (n_pairs,)
    """
    p = float(p)
    if not p >= 1:
        raise ValueError(f"p must be >= 1, got {p}")
    a = _samples(x, "x")
    if y is None:
        if a.shape[0] < 2:
            raise ValueError(
                f"x: distances within one set need at least 2 samples, got {a.shape[0]}"
            )
        return distance.pdist(a, metric="minkowski", p=p)
    b = _samples(y, "y")
    if a.shape[1] != b.shape[1]:
        raise ValueError(f"x has {a.shape[1]} features but y has {b.shape[1]}")
    if a.shape[0] < 1 or b.shape[0] < 1:
        raise ValueError("x and y: need at least one sample each")
    return distance.cdist(a, b, metric="minkowski", p=p).ravel()
