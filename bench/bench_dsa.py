"""Benchmark: our DSA vs dsa-metric 2.0.2, per pair, at the paper's settings.

Run as ``python bench/bench_dsa.py``. For a handful of pairs of realistic size (8 conditions x 50
time points x 40 units, n_delays=5, delay_interval=2, rank=10) it times the whole comparison
(delay embedding, both DMD fits, alignment, score) of ``motorloop.analysis.dsa.dsa`` and of
``DSA.DSA(..., iters=2000, lr=1e-2, score_method="angular")``, and prints the seconds per pair,
the ratio (reference / ours), both final alignment losses and the score difference.
"""

import argparse
import time

import numpy as np
import torch
from DSA import DSA
from scipy.linalg import block_diag

from motorloop.analysis.dsa import dsa, procrustes_over_vector_fields

SETTINGS = {"n_delays": 5, "delay_interval": 2, "rank": 10}
REFERENCE_OPTIMISER = {"iters": 2000, "lr": 1e-2, "score_method": "angular"}
FREQS = np.array([0.1, 0.18, 0.26, 0.34, 0.42, 0.5])  # rad / 10 ms bin


def _rotation(freqs, decay):
    return block_diag(*[decay * np.array([[np.cos(w), -np.sin(w)], [np.sin(w), np.cos(w)]])
                        for w in freqs])


def _population(W, seed, nonlinear=False, n_cond=8, n_time=50, n_units=40):
    """Noise-driven latent dynamics read out by 40 units, with observation noise.

    ``nonlinear`` passes the readout through tanh, like rate units, so that the pair is not a
    pure linear system.
    """
    rng = np.random.default_rng(seed)
    readout = rng.standard_normal((W.shape[0], n_units)) / np.sqrt(W.shape[0])
    z = [rng.standard_normal((n_cond, W.shape[0]))]
    for _ in range(n_time - 1):
        z.append(z[-1] @ W.T + 0.1 * rng.standard_normal(z[-1].shape))
    rates = np.stack(z, axis=1) @ readout
    if nonlinear:
        rates = np.tanh(rates)
    return rates + 0.05 * rng.standard_normal(rates.shape)


def _pairs():
    rotation = _rotation(FREQS, 0.97)
    x = _population(rotation, seed=1)
    Q, _ = np.linalg.qr(np.random.default_rng(9).standard_normal((40, 40)))
    if np.linalg.det(Q) > 0:
        Q[:, 0] *= -1.0  # make it a reflection: the alignment must leave SO(n)
    return {
        "mixed copy x Q, det Q = -1": (x, x @ Q),
        "rotation, second sample": (x, _population(rotation, seed=2)),
        "rotation vs decaying node": (x, _population(np.diag(np.linspace(0.97, 0.7, 12)),
                                                     seed=3)),
        "rotation vs faster rotation": (x, _population(_rotation(1.7 * FREQS, 0.97), seed=4)),
        "rotation vs tanh rotation": (x, _population(rotation, seed=5, nonlinear=True)),
        "white noise vs white noise": tuple(np.random.default_rng(s).standard_normal((8, 50, 40))
                                            for s in (6, 7)),
    }


def _time_ours(x, y, repeats):
    dsa(x, y, **SETTINGS)  # warm-up: first-call overheads are not per-pair costs
    start = time.perf_counter()
    for _ in range(repeats):
        result = dsa(x, y, **SETTINGS)
    return (time.perf_counter() - start) / repeats, float(result.score), float(result.loss)


def _time_reference(x, y):
    """Seconds, score, final loss, and the two float32 DMD operators of dsa-metric."""
    torch.manual_seed(0)  # its optimiser initialises layers from torch's global RNG
    start = time.perf_counter()
    model = DSA(x, y, **SETTINGS, **REFERENCE_OPTIMISER)
    score = model.fit_score()
    seconds = time.perf_counter() - start
    operators = [m[0].A_v.double().numpy() for m in model.dmds]
    return seconds, float(score), float(model.simdist.losses[-1]), operators


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="timed runs of ours per pair")
    args = parser.parse_args()

    print(f"torch threads: {torch.get_num_threads()}; settings: {SETTINGS}, "
          f"reference optimiser: {REFERENCE_OPTIMISER}")
    print("loss = ||A - C B C^T||_F^2 of unit-norm operators; 'on ref ops' = our optimiser on "
          "dsa-metric's own float32 DMD operators (isolates the optimiser)")
    print(f"{'pair':30s} {'ours s':>7s} {'ref s':>6s} {'ratio':>6s} {'loss ours':>10s} "
          f"{'on ref ops':>10s} {'loss ref':>10s} {'score ours':>10s} {'score ref':>10s} "
          f"{'diff':>9s}")
    pairs = _pairs()
    totals = np.zeros(2)
    for name, (x, y) in pairs.items():
        t_ours, s_ours, l_ours = _time_ours(x, y, args.repeats)
        t_ref, s_ref, l_ref, (A_ref, B_ref) = _time_reference(x, y)
        l_on_ref = procrustes_over_vector_fields(A_ref, B_ref)[2]
        totals += (t_ours, t_ref)
        print(f"{name:30s} {t_ours:7.4f} {t_ref:6.2f} {t_ref / t_ours:6.1f} {l_ours:10.6f} "
              f"{l_on_ref:10.6f} {l_ref:10.6f} {s_ours:10.6f} {s_ref:10.6f} {s_ours - s_ref:+9.2e}")
    n = len(pairs)
    print(f"{'mean per pair':30s} {totals[0] / n:7.4f} {totals[1] / n:6.2f} "
          f"{totals[1] / totals[0]:6.1f}")


if __name__ == "__main__":
    main()
