"""CCA for a 10-session x 8-model comparison: ours (top PCs from the Gram matrix, then the SVD
of the two orthonormal bases) vs scikit-learn's iterative CCA on the same PCA-reduced data.

Prints ours, the reference, the ratio (target: 5x or more) and the largest difference in
canonical correlations from scikit-learn and from the MATLAB-exact path (full-SVD PCA, then
canoncorr's pivoted QR). BLAS threads follow the environment (OMP_NUM_THREADS); the line says
how many there were.

    python bench/bench_cca.py
"""

import time
import warnings

import numpy as np
from sklearn.cross_decomposition import CCA
from sklearn.decomposition import PCA
from threadpoolctl import threadpool_info

from motorloop.analysis.cca import canoncorr, cca_alignment
from motorloop.analysis.pca import fit_pca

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


def _exact_ccs(a, b):
    fits = [fit_pca(x.reshape(-1, x.shape[-1]), M) for x in (a, b)]
    return canoncorr(fits[0].scores, fits[1].scores).r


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
    exact = max(np.max(np.abs(o - _exact_ccs(s, m))) for o, (s, m) in zip(ours, pairs))
    threads = max((lib["num_threads"] for lib in threadpool_info()
                   if lib["user_api"] == "blas"), default=1)
    print(f"CCA {N_SESSIONS} sessions x {N_MODELS} models ({len(pairs)} pairs, {threads} BLAS "
          f"threads): ours {t_ours:.3f} s, scikit-learn {t_ref:.3f} s, ratio "
          f"{t_ref / t_ours:.1f}x; max |CC difference| {diff:.2e} from scikit-learn, "
          f"{exact:.2e} from the exact path")


if __name__ == "__main__":
    main()
