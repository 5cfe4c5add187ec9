"""Dynamical Similarity Analysis (DSA; Ostrow et al. 2023).

DSA compares two systems by their linearised dynamics rather than by their states: each dataset is
delay-embedded (a Hankel matrix), a reduced-rank DMD operator is fitted on the leading right
singular vectors of that matrix, and the two operators ``A`` and ``B`` are compared after the best
orthogonal change of basis, ``min_C || A - C B C^T ||`` over ``C`` in O(n) ("Procrustes analysis
over vector fields").

The construction follows the reference implementation, PyPI ``dsa-metric`` 2.0.2 (``DSA.DSA`` with
the default HAVOK ``DMD`` and ``SimilarityTransformDist``), step by step:

- no centring of the data;
- Hankel rows ``[x_t, x_{t-tau}, ..., x_{t-(d-1)tau}]`` (newest block first), one row per
  condition and embedded time point, conditions stacked;
- thin SVD ``H = V S U^T``; the operator is fitted on the first ``rank`` columns of ``V`` (unit
  scale: singular values are *not* folded in), by ridge least squares with ``lambda = 1e-8``
  from each embedded time point to the next within a condition ("principal component
  regression", not reduced-rank regression);
- both operators are scaled to unit Frobenius norm before alignment, the loss is the summed
  squared error ``|| A - C B C^T ||_F^2`` and the angular score is
  ``arccos(tr(A^T C B C^T) / (|A|_F |B|_F))`` in radians.

Only the optimiser differs. The reference runs Adam (2000 steps) over a Cayley-parametrised
rotation, once from ``B`` and once from ``B`` with two modes swapped to reach the reflections.
Here a Riemannian trust-region Newton method with the exact Hessian runs on O(n) from a set of
starts (identity, eigenbasis alignments, seeded random rotations; each in both components of
O(n)) and the best local optimum is kept; it reaches an equal or lower loss in a fraction of the
time.
"""

from __future__ import annotations

import contextlib
import itertools

import numpy as np
import xarray as xr

from motorloop.validation import as_matrix, as_neural_data, check_choice, check_integer

try:  # installed with scikit-learn
    from threadpoolctl import threadpool_limits
except ImportError:  # pragma: no cover - without it BLAS keeps its own thread count
    threadpool_limits = None

__all__ = [
    "angular_score",
    "delay_embed",
    "dmd_operator",
    "dsa",
    "procrustes_over_vector_fields",
]

# Ridge of the least-squares DMD fit: the reference's DMD class default, kept so that operators
# agree; it only matters when the regressors are nearly collinear.
_RIDGE = 1e-8
_SCORE_METHODS = ("angular", "euclidean")
# Sign patterns are enumerated exhaustively up to this size (2^12 = 4096 patterns), then
# improved greedily, which is all the starts need.
_MAX_BRUTE_FORCE_SIGNS = 12


# ---------------------------------------------------------------------------------------------
# Input validation (the shared checks of motorloop.analysis, plus what only DSA needs)
# ---------------------------------------------------------------------------------------------


def _as_trajectories(x, name: str) -> np.ndarray:
    """Return ``x`` as a finite float64 array shaped (condition, time, unit).

    A single trajectory, (time, unit), becomes one condition; everything else goes through the
    shared :func:`as_neural_data`, which reorders DataArrays by dimension name.
    """
    if isinstance(x, xr.DataArray):
        if set(x.dims) == {"time", "unit"}:
            x = x.expand_dims("condition")
    elif np.ndim(x) == 2:
        x = np.asarray(x)[np.newaxis]
    return as_neural_data(x, name).values


def _check_operator(M, name: str) -> np.ndarray:
    """Return ``M`` as a finite, non-zero, square float64 matrix."""
    arr = as_matrix(M, name, min_rows=1)
    if arr.shape[0] != arr.shape[1]:
        raise ValueError(f"{name}: expected a square matrix, got shape {arr.shape}")
    if not np.any(arr):
        raise ValueError(f"{name}: expected a non-zero matrix (no angle to an all-zero operator)")
    return arr


def _check_operators(A, B) -> tuple[np.ndarray, np.ndarray]:
    """Both operators, checked, and of the same size."""
    A = _check_operator(A, "A")
    B = _check_operator(B, "B")
    if A.shape != B.shape:
        raise ValueError(f"B: expected the shape of A, {A.shape}, got {B.shape}")
    return A, B


def _single_threaded_blas():
    """Context with BLAS limited to one thread, restored on exit.

    The optimiser makes thousands of LAPACK calls on 10 x 10 to 45 x 45 matrices and the DMD
    fit one SVD of a few hundred rows: threads give little at these sizes, and when the cores
    are oversubscribed (parallel workflow jobs) OpenBLAS threads waiting on each other made a
    pair 30-50x slower in our measurements (a 0.03 s SVD took 3 s).
    """
    if threadpool_limits is None:
        return contextlib.nullcontext()
    return threadpool_limits(limits=1, user_api="blas")


# ---------------------------------------------------------------------------------------------
# Delay embedding and DMD
# ---------------------------------------------------------------------------------------------


def delay_embed(x, n_delays: int, delay_interval: int = 1) -> np.ndarray:
    """Delay-embed trajectories into Hankel coordinates.

    Parameters
    ----------
    x : xarray.DataArray or numpy.ndarray
        Trajectories with dims (condition, time, unit), or a single one (time, unit).
    n_delays : int
        Number of delayed copies stacked per row (1 = no embedding).
    delay_interval : int, default 1
        Time steps between consecutive delays.

    Returns
    -------
    numpy.ndarray
        Shape (condition, time - (n_delays - 1) * delay_interval, unit * n_delays). Row ``t`` of
        condition ``k`` is ``[x_s, x_{s - tau}, ..., x_{s - (d-1) tau}]`` with
        ``s = t + (d-1) tau``: the newest block first, as in dsa-metric.

    Raises
    ------
    ValueError
        For bad dims, NaN/inf, non-positive ``n_delays``/``delay_interval``, or a window
        ``(n_delays - 1) * delay_interval`` that leaves no time point.
    """
    return _embed(_as_trajectories(x, "x"), "x", n_delays, delay_interval)


def _embed(arr: np.ndarray, name: str, n_delays, delay_interval) -> np.ndarray:
    """:func:`delay_embed` of a validated array; errors name the data ``name``."""
    n_delays = check_integer(n_delays, "n_delays", minimum=1)
    delay_interval = check_integer(delay_interval, "delay_interval", minimum=1)
    span = (n_delays - 1) * delay_interval
    n_time = arr.shape[1] - span
    if n_time < 1:
        raise ValueError(
            f"{name}: expected at least {span + 1} time points for n_delays={n_delays} and "
            f"delay_interval={delay_interval}, got {arr.shape[1]}"
        )
    blocks = [arr[:, span - d * delay_interval : span - d * delay_interval + n_time]
              for d in range(n_delays)]
    return np.concatenate(blocks, axis=2)


def dmd_operator(x, n_delays: int = 5, delay_interval: int = 2, rank: int = 10) -> np.ndarray:
    """Fit the reduced-rank (HAVOK) DMD operator of delay-embedded trajectories.

    Parameters
    ----------
    x : xarray.DataArray or numpy.ndarray
        Trajectories with dims (condition, time, unit), or (time, unit). Not centred (as in
        dsa-metric); centre beforehand if the offset should not count as dynamics.
    n_delays, delay_interval : int
        Delay embedding (see :func:`delay_embed`).
    rank : int
        Number of leading right singular vectors of the Hankel matrix that span the model.

    Returns
    -------
    numpy.ndarray
        The (rank, rank) operator ``A`` with ``v_{t+1} ~ A v_t`` in the coordinates of the leading
        right singular vectors ``v``; transitions are taken within each condition only.

    Raises
    ------
    ValueError
        For bad input (see :func:`delay_embed`), fewer than two embedded time points, or a rank
        above the embedding dimension (unit * n_delays) or the number of embedded samples.
    """
    return _fit_dmd(_as_trajectories(x, "x"), "x", n_delays, delay_interval, rank)


def _fit_dmd(arr: np.ndarray, name: str, n_delays, delay_interval, rank) -> np.ndarray:
    """:func:`dmd_operator` of a validated array; errors name the data ``name``."""
    hankel = _embed(arr, name, n_delays, delay_interval)
    rank = check_integer(rank, "rank", minimum=1)
    n_cond, n_time, n_feat = hankel.shape
    if n_time < 2:
        raise ValueError(
            f"{name}: expected at least {arr.shape[1] - n_time + 2} time points for n_delays="
            f"{n_delays} and delay_interval={delay_interval} (a DMD fit needs two embedded "
            f"time points), got {arr.shape[1]}"
        )
    if rank > n_feat:
        raise ValueError(
            f"rank: expected at most the embedding dimension of {name}, unit * n_delays = "
            f"{n_feat}, got {rank}"
        )
    if rank > n_cond * n_time:
        raise ValueError(
            f"rank: expected at most the {n_cond * n_time} embedded samples of {name}, got {rank}"
        )
    # H = V S U^T; only V's leading columns are needed, in the (condition, time) row layout.
    with _single_threaded_blas():
        v = np.linalg.svd(hankel.reshape(n_cond * n_time, n_feat), full_matrices=False)[0]
    v = v[:, :rank].reshape(n_cond, n_time, rank)
    past = v[:, :-1].reshape(-1, rank)
    future = v[:, 1:].reshape(-1, rank)
    gram = past.T @ past + _RIDGE * np.eye(rank)
    return np.linalg.solve(gram, past.T @ future).T


# ---------------------------------------------------------------------------------------------
# Procrustes analysis over vector fields: Riemannian trust-region Newton on O(n)
# ---------------------------------------------------------------------------------------------


def _skew_basis(n: int) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """Basis ``E_a = e_i e_j^T - e_j e_i^T`` (i < j) of the skew-symmetric n x n matrices."""
    iu = np.triu_indices(n, 1)
    basis = np.zeros((len(iu[0]), n, n))
    basis[np.arange(len(iu[0])), iu[0], iu[1]] = 1.0
    basis[np.arange(len(iu[0])), iu[1], iu[0]] = -1.0
    return basis, iu


def _skew_from_coords(p: np.ndarray, iu, n: int) -> np.ndarray:
    S = np.zeros((n, n))
    S[iu] = p
    return S - S.T


def _chart_derivatives(M: np.ndarray, B: np.ndarray, basis: np.ndarray, iu):
    """Gradient and Hessian of ``f(S) = tr(M^T R B R^T)``, ``R = exp(S)``, at ``S = 0``.

    ``M = C^T A C`` moves the current point ``C`` to the identity, so these are the exact
    Riemannian derivatives of ``tr(A^T C B C^T)`` at ``C`` in skew coordinates. Expanding
    ``R = I + S + S^2/2`` gives the linear term ``tr(M^T (SB - BS))`` and the quadratic term
    ``tr(M^T (B S^2 + S^2 B)) / 2 - tr(M^T S B S)``; the Cayley retraction agrees with ``exp``
    to second order, so the same model holds for the steps taken.
    """
    i, j = iu

    def pair(X):
        # pair(X)[a, b] = X_a[i_b, j_b] - X_a[j_b, i_b] = -tr(X_a E_b)
        return X[:, i, j] - X[:, j, i]

    G = M @ B.T - B.T @ M
    grad = G[i, j] - G[j, i]
    t1 = -pair((M.T @ B) @ basis)  # tr(M^T B E_a E_b)
    t2 = -pair((B @ M.T) @ basis)  # tr(M^T E_a E_b B)
    t3 = -pair(M.T @ basis @ B)  # tr(M^T E_a B E_b)
    hess = 0.5 * (t1 + t1.T + t2 + t2.T) - (t3 + t3.T)
    return grad, hess


def _trust_region_step(g: np.ndarray, H: np.ndarray, radius: float):
    """Exact minimiser of ``g.p + p.H.p / 2`` subject to ``|p| <= radius`` (More-Sorensen).

    Returns the step and a lower bound of the smallest eigenvalue of ``H`` (0 when ``H`` is
    positive definite, for the second-order stop test).
    """
    # Fast path, taken near a minimum: a Cholesky factorisation is several times cheaper than
    # the eigendecomposition and proves H positive definite; the Newton step is then optimal
    # whenever it lies inside the trust region.
    try:
        L = np.linalg.cholesky(H)
    except np.linalg.LinAlgError:
        pass
    else:
        p = -np.linalg.solve(L.T, np.linalg.solve(L, g))
        if np.linalg.norm(p) <= radius:
            return p, 0.0
    lam, Q = np.linalg.eigh(H)
    gh = Q.T @ g
    if lam[0] > 0:
        p = -gh / lam
        if np.linalg.norm(p) <= radius:
            return Q @ p, lam[0]
    # The solution lies on the boundary: p(mu) = -(H + mu I)^{-1} g with |p(mu)| = radius and
    # mu above -lam[0]. Start just above that pole, where |p| is largest.
    mu = max(0.0, -lam[0]) + 1e-12 * max(1.0, abs(lam[-1]))
    p = -gh / (lam + mu)
    if np.linalg.norm(p) <= radius:
        # "Hard case" (g has no component along the lowest eigenvector, e.g. at a saddle point):
        # no shift reaches the boundary, so the rest of the step goes along that eigenvector,
        # which is also what moves the iterate off the saddle.
        p[0] += np.sqrt(radius**2 - p @ p)
        return Q @ p, lam[0]
    # Newton on the secular equation 1/|p(mu)| = 1/radius; it converges monotonically from
    # the left because 1/|p(mu)| is concave.
    for _ in range(50):
        pn = np.linalg.norm(p)
        if pn - radius <= 1e-10 * radius:
            break
        mu += (pn / radius - 1.0) * pn**2 / np.sum(gh**2 / (lam + mu) ** 3)
        p = -gh / (lam + mu)
    return Q @ p, lam[0]


def _cayley(S: np.ndarray) -> np.ndarray:
    """Cayley retraction ``(I - S/2)^{-1} (I + S/2)``: orthogonal, and exp(S) to second order."""
    eye = np.eye(S.shape[0])
    return np.linalg.solve(eye - 0.5 * S, eye + 0.5 * S)


def _alignment(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> float:
    """``tr(A^T C B C^T)``: the quantity the alignment maximises (A, B of unit norm)."""
    return float(np.sum(A * (C @ B @ C.T)))


def _maximise_alignment(A, B, C, basis, iu, max_iter: int = 200, gtol: float = 1e-10):
    """Riemannian trust-region Newton ascent of ``tr(A^T C B C^T)`` from ``C``.

    Stays in the connected component of O(n) that ``C`` lies in (the Cayley retraction keeps
    the determinant). Stops at a second-order critical point (gradient below ``gtol``, no
    ascent direction of curvature) or when the trust radius collapses.
    """
    n = C.shape[0]
    f = _alignment(A, B, C)
    radius = 0.5
    for _ in range(max_iter):
        grad, hess = _chart_derivatives(C.T @ A @ C, B, basis, iu)
        # Minimise -f: model m(p) = -grad.p - p.hess.p / 2.
        p, lam_min = _trust_region_step(-grad, -hess, radius)
        if np.linalg.norm(grad) < gtol and lam_min > -gtol:
            break
        gain = grad @ p + 0.5 * p @ hess @ p
        if gain < 1e-15:  # the model promises nothing above rounding: converged
            break
        C_new = C @ _cayley(_skew_from_coords(p, iu, n))
        f_new = _alignment(A, B, C_new)
        rho = (f_new - f) / gain
        if rho < 0.25:
            radius *= 0.25
        elif rho > 0.75 and np.linalg.norm(p) > 0.9 * radius:
            radius = min(2.0 * radius, 2.0 * np.pi)
        if rho > 0.0 and f_new >= f:
            C, f = C_new, f_new
        if radius < 1e-14:
            break
    return C, f


def _haar_orthogonal(n: int, rng: np.random.Generator) -> np.ndarray:
    """Haar-distributed orthogonal matrix (QR of a Gaussian matrix with sign correction)."""
    Q, R = np.linalg.qr(rng.standard_normal((n, n)))
    return Q * np.sign(np.diag(R))


def _reflect(C: np.ndarray) -> np.ndarray:
    """``C`` with its first column negated: the same start in the other component of O(n)."""
    out = C.copy()
    out[:, 0] *= -1.0
    return out


def _best_signs(W: np.ndarray) -> list[np.ndarray]:
    """Sign vectors ``s`` maximising ``s^T W s``: the best one for each value of ``prod(s)``."""
    n = W.shape[0]
    if n <= _MAX_BRUTE_FORCE_SIGNS:
        signs = np.array(list(itertools.product((1.0, -1.0), repeat=n)))
        values = np.einsum("ki,ij,kj->k", signs, W, signs)
        parity = np.prod(signs, axis=1)
        return [signs[parity == par][np.argmax(values[parity == par])] for par in (1, -1)]
    # Too many patterns: greedy single flips from all-ones, then the cheapest flip of the
    # result for the other parity. Not exhaustive, but these are only starting points.
    Wsym = W + W.T
    s = np.ones(n)
    while True:
        gains = -2.0 * s * (Wsym @ s - np.diag(Wsym) * s)
        k = int(np.argmax(gains))
        if gains[k] <= 1e-15:
            break
        s[k] *= -1.0
    other = s.copy()
    other[k] *= -1.0
    return [s, other]


def _eigenbasis_starts(A: np.ndarray, B: np.ndarray) -> list[np.ndarray]:
    """Starts ``U_A diag(s) U_B^T`` from symmetric matrices that ``C`` must carry onto each other.

    If ``A = C B C^T`` then ``sym(A)``, ``A A^T`` and ``A^T A`` equal ``C (.) C^T`` of the same
    matrix of ``B``, so their eigenbases agree up to the signs ``s``, which are chosen to maximise
    the alignment (in each component of O(n)).
    """
    starts = []
    for f in (lambda M: M + M.T, lambda M: M @ M.T, lambda M: M.T @ M):
        Ua = np.linalg.eigh(f(A))[1]
        Ub = np.linalg.eigh(f(B))[1]
        W = (Ua.T @ A @ Ua) * (Ub.T @ B @ Ub)
        for s in _best_signs(W):
            starts.append((Ua * s) @ Ub.T)
    return starts


def _starting_points(A, B, n_random_starts: int, rng) -> list[np.ndarray]:
    """Identity, eigenbasis alignments and seeded random rotations, each in both components."""
    n = A.shape[0]
    starts = [np.eye(n), _reflect(np.eye(n))] + _eigenbasis_starts(A, B)
    for k in range(n_random_starts):
        Q = _haar_orthogonal(n, rng)
        # Alternate the determinant so both components of O(n) get random starts.
        starts.append(Q if (np.linalg.det(Q) > 0) == (k % 2 == 0) else _reflect(Q))
    return starts


def angular_score(A, B, C) -> float:
    """Angle between ``A`` and ``C B C^T`` in radians: ``arccos(<A, C B C^T> / (|A| |B|))``.

    Parameters
    ----------
    A, B : array_like
        Square operators of the same size.
    C : array_like
        Orthogonal alignment of ``B`` onto ``A``.

    Returns
    -------
    float
        The score in [0, pi], 0 for identical dynamics up to the change of basis.

    Raises
    ------
    ValueError
        For non-square, mismatched, non-finite or all-zero operators, or a ``C`` of another size.
    """
    A, B = _check_operators(A, B)
    C = as_matrix(C, "C", min_rows=1)
    if C.shape != A.shape:
        raise ValueError(f"C: expected the shape of A, {A.shape}, got {C.shape}")
    cos = _alignment(A, B, C)
    cos /= np.linalg.norm(A) * np.linalg.norm(B)
    return float(np.arccos(np.clip(cos, -1.0, 1.0)))


def procrustes_over_vector_fields(
    A,
    B,
    seed: int = 0,
    n_random_starts: int = 8,
    score_method: str = "angular",
):
    """Procrustes distance between two linear vector fields after orthogonal alignment.

    Minimises ``|| A/|A| - C (B/|B|) C^T ||_F^2`` over all orthogonal ``C`` (both determinant
    signs) by trust-region Newton from several starts and keeps the best result.

    Parameters
    ----------
    A, B : array_like
        Square operators of the same size (e.g. from :func:`dmd_operator`).
    seed : int, default 0
        Seed of the random starting rotations; the result is deterministic given it.
    n_random_starts : int, default 8
        Random starts in addition to the identity and eigenbasis starts (half in each
        component of O(n)). 0 keeps only the deterministic starts.
    score_method : {"angular", "euclidean"}, default "angular"
        "angular": ``arccos`` of the normalised alignment, in radians (dsa-metric's
        ``score_method="angular"``). "euclidean": ``sqrt(loss)``, the Frobenius distance of the
        unit-norm operators (what dsa-metric's "euclidean" returns, since it normalises in place).

    Returns
    -------
    score : float
        The distance (lower = more similar).
    C : numpy.ndarray
        The orthogonal alignment, ``A ~ C B C^T``.
    loss : float
        ``|| A/|A| - C (B/|B|) C^T ||_F^2``, the quantity dsa-metric's optimiser reports.

    Raises
    ------
    ValueError
        For non-square, mismatched, non-finite or all-zero operators, a negative
        ``n_random_starts`` or ``seed``, or an unknown ``score_method``.
    """
    A, B = _check_operators(A, B)
    n_random_starts = check_integer(n_random_starts, "n_random_starts", minimum=0)
    seed = check_integer(seed, "seed", minimum=0)
    score_method = check_choice(score_method, _SCORE_METHODS, "score_method")
    A = A / np.linalg.norm(A)
    B = B / np.linalg.norm(B)
    rng = np.random.default_rng(seed)
    basis, iu = _skew_basis(A.shape[0])
    best_C, best_f = None, -np.inf
    with _single_threaded_blas():
        for C0 in _starting_points(A, B, n_random_starts, rng):
            C, f = _maximise_alignment(A, B, C0, basis, iu)
            if f > best_f:
                best_C, best_f = C, f
    # Polar factor: removes the rounding drift of the products of Cayley factors.
    U, _, Vt = np.linalg.svd(best_C)
    best_C = U @ Vt
    loss = float(np.sum((A - best_C @ B @ best_C.T) ** 2))
    if score_method == "angular":
        score = angular_score(A, B, best_C)
    else:
        score = float(np.sqrt(loss))
    return score, best_C, loss


# ---------------------------------------------------------------------------------------------
# Public entry point
# ---------------------------------------------------------------------------------------------


def dsa(
    x,
    y,
    n_delays: int = 5,
    delay_interval: int = 2,
    rank: int = 10,
    score_method: str = "angular",
    seed: int = 0,
) -> xr.Dataset:
    """Dynamical Similarity Analysis between two sets of trajectories.

    Parameters
    ----------
    x, y : xarray.DataArray or numpy.ndarray
        Trajectories with dims (condition, time, unit), or (time, unit). The two may differ in
        every size; conditions are separate trajectories of the same system.
    n_delays, delay_interval : int, default 5, 2
        Delay embedding (see :func:`delay_embed`).
    rank : int, default 10
        Rank of the DMD operators (see :func:`dmd_operator`).
    score_method : {"angular", "euclidean"}, default "angular"
        See :func:`procrustes_over_vector_fields`.
    seed : int, default 0
        Seed of the random starts of the alignment.

    Returns
    -------
    xarray.Dataset
        ``score`` (0-d; radians for "angular"; lower = more similar), ``loss`` (0-d, the squared
        Frobenius error of the unit-norm operators after alignment) and ``alignment`` (the
        orthogonal ``C`` with ``A_x ~ C A_y C^T``, dims ``mode_x, mode_y``); the parameters are
        in ``attrs``.

    Raises
    ------
    ValueError
        For bad dims, NaN/inf, too few time points for the embedding, a rank above the embedding
        dimension, or an unknown ``score_method`` (checked before any fitting).
    """
    score_method = check_choice(score_method, _SCORE_METHODS, "score_method")
    x = _as_trajectories(x, "x")
    y = _as_trajectories(y, "y")
    A = _fit_dmd(x, "x", n_delays, delay_interval, rank)
    B = _fit_dmd(y, "y", n_delays, delay_interval, rank)
    score, C, loss = procrustes_over_vector_fields(A, B, seed=seed, score_method=score_method)
    return xr.Dataset(
        {
            "score": ((), score, {"units": "rad" if score_method == "angular" else "1",
                                  "long_name": f"DSA {score_method} distance"}),
            "loss": ((), loss, {"long_name": "||A - C B C^T||_F^2 of unit-norm operators"}),
            "alignment": (("mode_x", "mode_y"), C),
        },
        attrs={
            "analysis": "dsa",
            "reference": "Ostrow et al. 2023; matches dsa-metric 2.0.2 DSA",
            "n_delays": int(n_delays),
            "delay_interval": int(delay_interval),
            "rank": int(rank),
            "score_method": score_method,
            "seed": int(seed),
        },
    )

