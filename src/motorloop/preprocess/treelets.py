"""Treelet Transform (Lee, Nadler & Wasserman 2008, Ann. Appl. Stat. 2:435-471).

A hierarchical, data-adaptive orthonormal basis built from a covariance matrix by Jacobi rotations.
At level l = 1..L the two most similar *sum variables* (similarity = |correlation coefficient|, the
paper's choice without its optional lambda |Sigma_ij| term) are rotated so that they become
uncorrelated; the one with the larger variance stays a sum variable, the other becomes a difference
variable and takes no further part in merging. Level 0 is the identity basis; L = p - 1 is the full
tree. P3 (Mitchell et al. 2021, §2.5) maps beta vectors onto 10 treelet features before computing
distances.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin

from motorloop.validation import check_finite

__all__ = ["TreeletTransform", "TreeletTree", "treelet_decomposition"]


class TreeletTree(NamedTuple):
    """Result of `treelet_decomposition`.

    Attributes
    ----------
    bases : ndarray, shape (n_levels + 1, p, p)
        Orthonormal basis B_l per level; columns are basis vectors (B_0 = identity).
    covariances : ndarray, shape (n_levels + 1, p, p)
        Rotated covariance B_l^T Sigma B_l per level.
    merges : ndarray of int, shape (n_levels, 2)
        (sum index, difference index) of the pair merged at level l = 1..n_levels.
    angles : ndarray, shape (n_levels,)
        Jacobi rotation angle (|theta| <= pi/4) of each merge.
    similarities : ndarray, shape (n_levels,)
        |correlation| of the merged pair just before its merge.
    sum_masks : ndarray of bool, shape (n_levels + 1, p)
        Which coordinates are sum variables at each level.
    """

    bases: np.ndarray
    covariances: np.ndarray
    merges: np.ndarray
    angles: np.ndarray
    similarities: np.ndarray
    sum_masks: np.ndarray


def _check_covariance(cov) -> np.ndarray:
    c = np.asarray(cov, dtype=float)
    if c.ndim != 2 or c.shape[0] != c.shape[1]:
        raise ValueError(f"cov: expected a square (p, p) matrix, got shape {c.shape}")
    if c.shape[0] < 2:
        raise ValueError(f"cov: the treelet transform needs at least 2 variables, got {c.shape[0]}")
    check_finite(c, "cov")
    if not np.allclose(c, c.T, rtol=1e-10, atol=1e-12 * max(1.0, np.abs(c).max())):
        raise ValueError("cov: matrix is not symmetric")
    zero = np.flatnonzero(np.diag(c) <= 0)
    if zero.size:
        raise ValueError(
            f"cov: variables {zero.tolist()} have zero variance; correlation is undefined"
        )
    return (c + c.T) / 2


def _jacobi_angle(s_aa: float, s_bb: float, s_ab: float) -> float:
    # Angle that zeroes the (a, b) entry, chosen with |theta| <= pi/4 as in the treelet paper.
    if s_aa == s_bb:
        return float(np.pi / 4 * np.sign(s_ab))
    return float(0.5 * np.arctan(2 * s_ab / (s_aa - s_bb)))


def _most_similar_pair(cov: np.ndarray, active: np.ndarray) -> tuple[int, int, float]:
    idx = np.flatnonzero(active)
    sub = cov[np.ix_(idx, idx)]
    sd = np.sqrt(np.diag(sub))
    sim = np.abs(sub) / np.outer(sd, sd)
    sim[np.tril_indices(idx.size)] = -np.inf
    # argmax over the upper triangle: ties go to the first pair in row-major order.
    flat = int(np.argmax(sim))
    i, j = divmod(flat, idx.size)
    return int(idx[i]), int(idx[j]), float(sim[i, j])


def treelet_decomposition(cov, n_levels: int | None = None) -> TreeletTree:
    """Build the treelet hierarchy of a covariance matrix.

    Parameters
    ----------
    cov : array-like, shape (p, p)
        Symmetric covariance with positive diagonal.
    n_levels : int, optional
        Number of merges, 1..p-1 (default p - 1, the full tree).

    Returns
    -------
    TreeletTree
        Bases, rotated covariances and the merge history per level.
    """
    sigma = _check_covariance(cov)
    p = sigma.shape[0]
    n_levels = p - 1 if n_levels is None else n_levels
    if int(n_levels) != n_levels or not 1 <= n_levels <= p - 1:
        raise ValueError(f"n_levels must be an integer in [1, {p - 1}], got {n_levels}")
    n_levels = int(n_levels)
    basis = np.eye(p)
    active = np.ones(p, dtype=bool)
    bases, covs, masks = [basis.copy()], [sigma.copy()], [active.copy()]
    merges, angles, sims = [], [], []
    for _ in range(n_levels):
        a, b, sim = _most_similar_pair(sigma, active)
        theta = _jacobi_angle(sigma[a, a], sigma[b, b], sigma[a, b])
        c, s = np.cos(theta), np.sin(theta)
        rot = np.eye(p)
        rot[[a, a, b, b], [a, b, a, b]] = [c, -s, s, c]
        sigma = rot.T @ sigma @ rot
        sigma[a, b] = sigma[b, a] = 0.0  # exactly zero by construction; drop the rounding residue
        basis = basis @ rot
        keep, drop = (a, b) if sigma[a, a] >= sigma[b, b] else (b, a)
        active[drop] = False
        merges.append((keep, drop))
        angles.append(theta)
        sims.append(sim)
        bases.append(basis.copy())
        covs.append(sigma.copy())
        masks.append(active.copy())
    return TreeletTree(
        bases=np.stack(bases),
        covariances=np.stack(covs),
        merges=np.array(merges, dtype=np.int64),
        angles=np.array(angles),
        similarities=np.array(sims),
        sum_masks=np.stack(masks),
    )


def _check_data(x, name: str, n_features: int | None = None) -> np.ndarray:
    arr = np.asarray(x, dtype=float)
    if arr.ndim != 2:
        raise ValueError(f"{name}: expected shape (sample, feature), got {arr.shape}")
    check_finite(arr, name)
    if n_features is not None and arr.shape[1] != n_features:
        raise ValueError(f"{name}: expected {n_features} features, got {arr.shape[1]}")
    return arr


class TreeletTransform(TransformerMixin, BaseEstimator):
    """Treelet basis as a scikit-learn style transformer.

    `fit` estimates the covariance of the (centred) data and builds the full treelet tree;
    `transform` centres with the training mean and projects onto the `n_components` basis vectors
    of level `level` whose projections have the largest variance (energy) on the training data,
    in decreasing order of variance.

    Parameters
    ----------
    n_components : int
        Number of features K (paper: 10).
    level : int, optional
        Level of the basis to use, 0..p-1; default (None) the last level, p - 1, where every
        variable has been merged into the tree.

    Attributes
    ----------
    tree_ : TreeletTree
        Full hierarchy (all levels 0..p-1).
    mean_ : ndarray, shape (p,)
    covariance_ : ndarray, shape (p, p)
    level_ : int
        Level actually used.
    components_ : ndarray, shape (n_components, p)
        Selected basis vectors as rows.
    component_indices_ : ndarray of int, shape (n_components,)
        Their column indices in the level basis.
    explained_variance_ : ndarray, shape (n_components,)
        Variance of each selected feature on the training data.
    explained_variance_ratio_ : ndarray, shape (n_components,)
        Same, divided by the total variance (trace of the covariance).
    """

    def __init__(self, n_components: int = 10, level: int | None = None):
        self.n_components = n_components
        self.level = level

    def fit(self, X, y=None):
        """Fit the treelet tree to data X of shape (sample, feature); y is ignored."""
        x = _check_data(X, "X")
        n, p = x.shape
        if n < 2:
            raise ValueError(f"X: a covariance needs at least 2 samples, got {n}")
        if p < 2:
            raise ValueError(f"X: the treelet transform needs at least 2 features, got {p}")
        k = self.n_components
        if int(k) != k or not 1 <= k <= p:
            raise ValueError(f"n_components must be an integer in [1, {p}], got {k}")
        level = p - 1 if self.level is None else self.level
        if int(level) != level or not 0 <= level <= p - 1:
            raise ValueError(f"level must be an integer in [0, {p - 1}] or None, got {self.level}")
        constant = np.flatnonzero(np.ptp(x, axis=0) == 0)
        if constant.size:
            raise ValueError(
                f"X: features {constant.tolist()} are constant; correlation is undefined"
            )
        self.mean_ = x.mean(axis=0)
        self.covariance_ = np.cov(x, rowvar=False)
        self.tree_ = treelet_decomposition(self.covariance_)
        self.level_ = int(level)
        energy = np.diag(self.tree_.covariances[self.level_])
        # stable sort: equal variances keep coordinate order, so the choice is reproducible.
        order = np.argsort(-energy, kind="stable")[: int(k)]
        self.component_indices_ = order
        self.components_ = self.tree_.bases[self.level_][:, order].T
        self.explained_variance_ = energy[order]
        self.explained_variance_ratio_ = energy[order] / np.trace(self.covariance_)
        return self

    def transform(self, X) -> np.ndarray:
        """Project X (sample, feature) onto the selected basis vectors: returns (sample, K)."""
        if not hasattr(self, "components_"):
            raise ValueError("TreeletTransform: call fit before transform")
        x = _check_data(X, "X", n_features=self.mean_.size)
        return (x - self.mean_) @ self.components_.T
