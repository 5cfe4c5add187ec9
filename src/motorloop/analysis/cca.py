"""CCA alignment of latent dynamics (Safaie et al. 2023) and inverse-CCA reconstruction (µSim).

Each dataset is reduced to its top ``m`` principal components (its latent dynamics, samples =
condition x time); canonical correlations between the two latent dynamics are computed exactly
as MATLAB's ``canoncorr`` (centre, pivoted QR of each, SVD of ``Q1^T Q2``).

Canonical correlations depend only on the span of each dataset's latents, so
:func:`cca_alignment` needs an orthonormal basis of the top-``m`` PC scores and not the scores
themselves: it takes it from the eigenvectors of the smaller Gram matrix (units x units for a
recording), about ten times cheaper than the SVD of the data (``bench/bench_cca.py``), and
falls back to the SVD where the Gram matrix's rounding could blur the m-th component.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.linalg
import xarray as xr

from motorloop.validation import (
    as_matrix,
    as_neural_data,
    check_at_least,
    check_integer,
    check_rank,
    check_same_samples,
    labels_from_one,
    neural_values,
    r2_per_column,
)
from motorloop.analysis.pca import PCAFit, fit_pca


class CanonicalCorrelation(NamedTuple):
    """Result of :func:`canoncorr`, named as in MATLAB."""

    a: np.ndarray
    """Canonical coefficients of ``x``, shape ``(p, d)``: ``u = (x - mean) @ a``."""
    b: np.ndarray
    """Canonical coefficients of ``y``, shape ``(q, d)``: ``v = (y - mean) @ b``."""
    r: np.ndarray
    """Canonical correlations, non-increasing, in [0, 1], shape ``(d,)``, ``d = min(p, q)``."""
    u: np.ndarray
    """Canonical variables of ``x`` (unit variance, ddof 1), shape ``(n, d)``."""
    v: np.ndarray
    """Canonical variables of ``y``, shape ``(n, d)``."""


def canoncorr(x: np.ndarray, y: np.ndarray) -> CanonicalCorrelation:
    """Canonical correlation analysis of two samples x features matrices, as MATLAB ``canoncorr``.

    Parameters
    ----------
    x : numpy.ndarray
        Shape ``(n, p)``, full column rank after centring.
    y : numpy.ndarray
        Shape ``(n, q)``, full column rank after centring.

    Returns
    -------
    CanonicalCorrelation
        Coefficients ``a``, ``b``, correlations ``r`` and canonical variables ``u``, ``v``.
    """
    x = as_matrix(x, "x")
    y = as_matrix(y, "y")
    if y.shape[0] != x.shape[0]:
        raise ValueError(f"y: expected {x.shape[0]} samples (rows) like x, got {y.shape[0]}")
    n = x.shape[0]
    x_centred = x - x.mean(axis=0)
    y_centred = y - y.mean(axis=0)
    q_x, r_x, perm_x = _full_rank_qr(x_centred, "x")
    q_y, r_y, perm_y = _full_rank_qr(y_centred, "y")
    d = min(x.shape[1], y.shape[1])
    left, singular, right_t = np.linalg.svd(q_x.T @ q_y, full_matrices=False)
    scale = np.sqrt(n - 1)
    a = np.empty((x.shape[1], d))
    b = np.empty((y.shape[1], d))
    a[perm_x] = scipy.linalg.solve_triangular(r_x, left[:, :d]) * scale
    b[perm_y] = scipy.linalg.solve_triangular(r_y, right_t.T[:, :d]) * scale
    # Each pair (a_k, b_k) is fixed up to a common sign that the SVD picks by CPU kernel; as
    # scikit-learn signs principal axes, the largest |coefficient| of a_k is made positive.
    signs = np.sign(a[np.argmax(np.abs(a), axis=0), np.arange(d)])
    signs[signs == 0] = 1.0
    a *= signs
    b *= signs
    r = np.clip(singular[:d], 0.0, 1.0)
    return CanonicalCorrelation(a, b, r, x_centred @ a, y_centred @ b)


def _full_rank_qr(centred: np.ndarray, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    n, p = centred.shape
    check_at_least(n, p + 1, f"samples for {p} columns", name)
    q, r, perm = scipy.linalg.qr(centred, mode="economic", pivoting=True)
    diagonal = np.abs(np.diag(r))
    # MATLAB canoncorr's rank tolerance.
    rank = int(np.sum(diagonal > np.spacing(diagonal[0]) * max(n, p))) if diagonal[0] > 0 else 0
    if rank < p:
        raise ValueError(f"{name}: expected full column rank {p} after centring, got rank {rank}")
    return q, r, perm


def cc_auc(cc: xr.DataArray | np.ndarray) -> float:
    """Area under a canonical-correlation curve CC1..CCm, trapezoid rule with unit spacing.

    Parameters
    ----------
    cc : xarray.DataArray or numpy.ndarray
        1-D canonical correlations in component order, at least 2 values in [0, 1].

    Returns
    -------
    float
        ``np.trapezoid(cc, dx=1)``; at most ``m - 1``.
    """
    values = np.asarray(cc, dtype=np.float64)
    if values.ndim != 1:
        raise ValueError(f"cc: expected a 1-D curve, got shape {values.shape}")
    check_at_least(values.size, 2, "canonical correlations", "cc")
    if not np.all(np.isfinite(values)) or np.any((values < 0) | (values > 1)):
        raise ValueError("cc: expected finite correlations in [0, 1]")
    return float(np.trapezoid(values, dx=1.0))


def cca_alignment(
    a: xr.DataArray | np.ndarray, b: xr.DataArray | np.ndarray, n_components: int = 10
) -> xr.Dataset:
    """Canonical correlations between the latent dynamics of two datasets, and their AUC.

    Parameters
    ----------
    a, b : xarray.DataArray or numpy.ndarray
        Activity with dims ``("condition", "time", "unit")``; equal condition and time counts,
        paired by position. Unit counts may differ.
    n_components : int
        Number of PCs ``m`` per dataset (10 in P1 and P2); each needs at least ``m`` units.

    Returns
    -------
    xarray.Dataset
        ``canonical_correlation`` (cc = 1..m); ``auc``: its :func:`cc_auc`;
        ``explained_variance_ratio_a`` and ``_b`` (pc): variance the latents keep.
    """
    matrix_a, matrix_b = _checked_pair(a, b, n_components, exact_rank=False)
    basis_a, ratio_a = _latent_basis(matrix_a, n_components, "a")
    basis_b, ratio_b = _latent_basis(matrix_b, n_components, "b")
    r = np.clip(np.linalg.svd(basis_a.T @ basis_b, compute_uv=False), 0.0, 1.0)
    labels = labels_from_one(n_components)
    return xr.Dataset(
        {
            "canonical_correlation": (
                "cc", r, {"description": "canonical correlations of the latent dynamics"}
            ),
            "auc": ((), cc_auc(r), {"description": "trapezoid area under CC1..CCm"}),
            "explained_variance_ratio_a": ("pc", ratio_a),
            "explained_variance_ratio_b": ("pc", ratio_b),
        },
        coords={"cc": labels, "pc": labels},
        attrs={"analysis": "cca", "n_components": n_components},
    )


def inverse_cca(
    a: xr.DataArray | np.ndarray,
    b: xr.DataArray | np.ndarray,
    n_components: int = 10,
    n_reconstructed: int = 3,
) -> xr.Dataset:
    """Reconstruct the top PCs of ``b`` from the canonical variables of ``a`` (µSim, P2 §3.14).

    Both datasets are reduced to ``m`` PCs and aligned by CCA; ``a``'s canonical variables are
    mapped back through the inverse of ``b``'s canonical coefficients into ``b``'s PC space, and
    the first ``n_reconstructed`` PCs are compared with ``b``'s actual ones.

    Parameters
    ----------
    a : xarray.DataArray or numpy.ndarray
        Source activity (e.g. the network), dims ``("condition", "time", "unit")``.
    b : xarray.DataArray or numpy.ndarray
        Target activity (e.g. the recording), same condition and time counts as ``a``.
    n_components : int
        PCs ``m`` per dataset before CCA (10 in P2).
    n_reconstructed : int
        Number ``p <= m`` of ``b``'s leading PCs to reconstruct (3 in P2).

    Returns
    -------
    xarray.Dataset
        ``reconstructed`` and ``actual`` (condition, time, pc = 1..p), ``r2`` (pc): R² per PC,
        ``r2_total``: variance-weighted R² over the ``p`` PCs, ``canonical_correlation`` (cc).
    """
    activity_b = as_neural_data(b, "b")
    latents = _latent_pair(a, activity_b, n_components)
    n_reconstructed = check_integer(n_reconstructed, "n_reconstructed", 1)
    if n_reconstructed > n_components:
        raise ValueError(
            f"n_reconstructed: expected at most n_components = {n_components}, "
            f"got {n_reconstructed}"
        )
    result = canoncorr(latents.a.scores, latents.b.scores)
    # b's latents are centred PCA scores, so b_latent = v @ inv(B) exactly; u stands in for v.
    reconstructed = np.linalg.solve(result.b.T, result.u.T).T[:, :n_reconstructed]
    actual = latents.b.scores[:, :n_reconstructed]
    r2, r2_total = r2_per_column(actual, reconstructed)
    shape = (activity_b.sizes["condition"], activity_b.sizes["time"], n_reconstructed)
    dims = ("condition", "time", "pc")
    return xr.Dataset(
        {
            "reconstructed": (dims, reconstructed.reshape(shape)),
            "actual": (dims, actual.reshape(shape)),
            "r2": ("pc", r2),
            "r2_total": ((), r2_total),
            "canonical_correlation": ("cc", result.r),
        },
        coords={
            "condition": activity_b["condition"],
            "time": activity_b["time"],
            "pc": labels_from_one(n_reconstructed),
            "cc": labels_from_one(n_components),
        },
        attrs={
            "analysis": "inverse_cca",
            "n_components": n_components,
            "n_reconstructed": n_reconstructed,
            "source": "a",
            "target": "b",
        },
    )


# Below this ratio of the m-th to the first Gram eigenvalue, the eigenvalue's rounding error
# (about eps x the first) is no longer negligible against it: the rank and the basis are then
# taken from the SVD of the data, as np.linalg.matrix_rank and PCA take them.
_GRAM_RELATIVE_FLOOR = 1e-8


def _latent_basis(matrix: np.ndarray, n_components: int,
                  name: str) -> tuple[np.ndarray, np.ndarray]:
    """An orthonormal basis of the top-``n_components`` PC scores of a samples x features
    matrix, and the PCs' explained variance ratios (as :func:`~motorloop.analysis.pca.fit_pca`).

    Raises ``ValueError`` naming ``name`` where the centred matrix has lower rank."""
    centred = matrix - matrix.mean(axis=0)
    n_samples, n_features = centred.shape
    # the smaller Gram matrix: features x features (the scores are centred @ eigenvectors) or
    # samples x samples (its eigenvectors are the normalised scores)
    gram = centred.T @ centred if n_features <= n_samples else centred @ centred.T
    size = gram.shape[0]
    # only the top eigenpairs (LAPACK's MRRR driver), largest first
    eigenvalues, eigenvectors = scipy.linalg.eigh(
        gram, subset_by_index=[size - n_components, size - 1], driver="evr", check_finite=False)
    eigenvalues, eigenvectors = eigenvalues[::-1], eigenvectors[:, ::-1]
    total = float(np.trace(gram))
    if eigenvalues[0] <= 0 or eigenvalues[n_components - 1] < (
            _GRAM_RELATIVE_FLOOR * eigenvalues[0]):
        check_rank(matrix, n_components, name)
        left, singular, _ = np.linalg.svd(centred, full_matrices=False)
        return left[:, :n_components], singular[:n_components] ** 2 / total
    scores = centred @ eigenvectors if n_features <= n_samples else eigenvectors
    # one QR of the thin score matrix makes the basis orthonormal to rounding, whichever side
    basis, _ = np.linalg.qr(scores)
    return basis, eigenvalues[:n_components] / total


def _checked_pair(a, b, n_components: int,
                  exact_rank: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Both datasets as samples x units matrices, checked for ``n_components`` latents each."""
    values_a = neural_values(a, "a")
    values_b = neural_values(b, "b")
    check_same_samples(values_a, values_b, "a", "b")
    n_components = check_integer(n_components, "n_components", 1)
    n_samples = values_a.shape[0] * values_a.shape[1]
    matrices = []
    for name, values in (("a", values_a), ("b", values_b)):
        check_at_least(values.shape[2], n_components,
                       f"units for n_components = {n_components}", name)
        check_at_least(n_samples, n_components + 1,
                       f"samples (condition x time) for n_components = {n_components}", name)
        matrices.append(values.reshape(n_samples, values.shape[2]))
        if exact_rank:  # else _latent_basis checks the rank from its eigenvalues
            check_rank(matrices[-1], n_components, name)
    return matrices[0], matrices[1]


class _Latents(NamedTuple):
    a: PCAFit
    b: PCAFit


def _latent_pair(
    a: xr.DataArray | np.ndarray, b: xr.DataArray | np.ndarray, n_components: int
) -> _Latents:
    matrix_a, matrix_b = _checked_pair(a, b, n_components)
    return _Latents(fit_pca(matrix_a, n_components), fit_pca(matrix_b, n_components))
