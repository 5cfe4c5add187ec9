"""CCA for a 10-session x 8-model comparison: ours (QR + SVD, as MATLAB canoncorr) vs
scikit-learn's iterative CCA on the same PCA-reduced data.

Prints ours, the reference, the ratio and the largest difference in canonical correlations.

    python bench/bench_cca.py
"""

import time
import warnings

import numpy as np
from sklearn.cross_decomposition import CCA
from sklearn.decomposition import PCA

from motorloop.analysis.cca import cca_alignment

N_SESSIONS, N_MODELS, M = 10, 8, 10
SHAPE_SESSION = (8, 100, 50)  # condition, time, unit (CO after preprocessing)
SHAPE_MODEL = (8, 100, 100)   # an N = 100 RNN


def _sklearn_ccs(a, b):
    xa = PCA(M, svd_solver="full").fit_transform(a.reshape(-1, a.shape[-1]))
    xb = PCA(M, svd_solver="full").fit_transform(b.reshape(-1, b.shape[-1]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        u, v = CCA(n_components=M, max_iter=2000, tol=1e-10, scale=False).fit_transform(xa, xb)
    return np.array([np.corrcoef(u[:, k], v[:, k])[0, 1] for k in range(M)])


def main():
    rng = np.random.default_rng(0)
    latent = rng.normal(size=(8, 100, 12)).cumsum(axis=1)
    sessions = [latent @ rng.normal(size=(12, SHAPE_SESSION[2]))
                + rng.normal(size=SHAPE_SESSION) for _ in range(N_SESSIONS)]
    models = [np.tanh(latent @ rng.normal(size=(12, SHAPE_MODEL[2])) / 4)
              + 0.1 * rng.normal(size=SHAPE_MODEL) for _ in range(N_MODELS)]
    pairs = [(s, m) for s in sessions for m in models]

    start = time.perf_counter()
    ours = [cca_alignment(s, m, n_components=M)["canonical_correlation"].values
            for s, m in pairs]
    t_ours = time.perf_counter() - start
    start = time.perf_counter()
    reference = [_sklearn_ccs(s, m) for s, m in pairs]
    t_ref = time.perf_counter() - start
    diff = max(np.max(np.abs(np.sort(o) - np.sort(r))) for o, r in zip(ours, reference))
    print(f"CCA {N_SESSIONS} sessions x {N_MODELS} models ({len(pairs)} pairs): ours "
          f"{t_ours:.3f} s, scikit-learn {t_ref:.3f} s, ratio {t_ref / t_ours:.1f}x; "
          f"max |CC difference| {diff:.2e}")


if __name__ == "__main__":
    main()
