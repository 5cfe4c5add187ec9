"""Tests of motorloop.analysis.dsa: known answers, invariants, and dsa-metric as the oracle."""

import numpy as np
import pytest
import xarray as xr
from scipy.linalg import block_diag, expm

from motorloop.analysis import dsa as dsa_module
from motorloop.analysis.dsa import (
    angular_score,
    delay_embed,
    dmd_operator,
    dsa,
    procrustes_over_vector_fields,
)

FREQS = np.array([0.2, 0.35, 0.5, 0.65, 0.8])  # rad / step, one per rotation plane
REFERENCE = {"n_delays": 5, "delay_interval": 2, "rank": 10, "iters": 2000, "lr": 1e-2,
             "score_method": "angular"}


def _rotation(freqs, decay):
    """Block-diagonal latent dynamics: one damped rotation per frequency."""
    return block_diag(*[decay * np.array([[np.cos(w), -np.sin(w)], [np.sin(w), np.cos(w)]])
                        for w in freqs])


def _simulate(W, seed, n_cond=4, n_time=30, n_units=8, noise=0.05):
    """Noise-driven linear latent system ``z_{t+1} = W z_t + noise``, read out by random units."""
    rng = np.random.default_rng(seed)
    readout = rng.standard_normal((W.shape[0], n_units))
    z = [rng.standard_normal((n_cond, W.shape[0]))]
    for _ in range(n_time - 1):
        z.append(z[-1] @ W.T + noise * rng.standard_normal(z[-1].shape))
    return np.stack(z, axis=1) @ readout


def _orthogonal_with_reflection(n, seed):
    Q, _ = np.linalg.qr(np.random.default_rng(seed).standard_normal((n, n)))
    if np.linalg.det(Q) > 0:
        Q[:, 0] *= -1.0
    return Q


def _system(kind, seed):
    """One of the small test systems: 4 conditions x 30 time points x 8 units, latent dim 10."""
    dynamics = {
        "rotation": _rotation(FREQS, 0.97),
        "fast_rotation": _rotation(1.6 * FREQS, 0.97),
        "node": np.diag(np.linspace(0.95, 0.6, 10)),  # decaying, no rotation
    }
    return _simulate(dynamics[kind], seed)


@pytest.fixture(scope="module")
def systems():
    return {
        "rotation": _system("rotation", seed=1),
        "rotation_again": _system("rotation", seed=2),
        "fast_rotation": _system("fast_rotation", seed=3),
        "node": _system("node", seed=4),
    }


# ---------------------------------------------------------------------------------------------
# Delay embedding and DMD
# ---------------------------------------------------------------------------------------------


def test_delay_embed_stacks_newest_block_first():
    x = np.arange(6.0).reshape(1, 6, 1)  # one condition, values 0..5, one unit

    hankel = delay_embed(x, n_delays=3, delay_interval=2)

    np.testing.assert_array_equal(hankel[0], [[4.0, 2.0, 0.0], [5.0, 3.0, 1.0]])


def test_delay_embed_matches_reference_embedding():
    reference = pytest.importorskip("DSA.dmd")
    x = np.random.default_rng(0).standard_normal((3, 20, 4))

    ours = delay_embed(x, n_delays=5, delay_interval=2)

    theirs = reference.embed_signal_torch(x, 5, 2).double().numpy()
    np.testing.assert_allclose(ours, theirs, rtol=1e-6)


def test_dmd_operator_recovers_eigenvalues_of_a_noise_free_linear_system():
    W = _rotation([0.3, 0.7], 0.9)
    rng = np.random.default_rng(0)
    z = [rng.standard_normal((5, 4))]
    for _ in range(19):
        z.append(z[-1] @ W.T)
    x = np.stack(z, axis=1)

    A = dmd_operator(x, n_delays=1, delay_interval=1, rank=4)

    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(A)),
                               np.sort_complex(np.linalg.eigvals(W)), atol=1e-8)


def test_dmd_operator_matches_reference_eigenvalues(systems):
    reference = pytest.importorskip("DSA")
    x = systems["rotation"]
    model = reference.DMD(x, n_delays=5, delay_interval=2, rank=10)
    model.fit()

    ours = np.linalg.eigvals(dmd_operator(x, n_delays=5, delay_interval=2, rank=10))

    theirs = np.linalg.eigvals(model.A_v.double().numpy())
    np.testing.assert_allclose(np.sort_complex(ours), np.sort_complex(theirs), atol=1e-4)


def test_dmd_operator_accepts_a_single_trajectory_as_one_condition(systems):
    x = systems["rotation"][:1]

    np.testing.assert_array_equal(dmd_operator(x[0]), dmd_operator(x))


# ---------------------------------------------------------------------------------------------
# Procrustes over vector fields
# ---------------------------------------------------------------------------------------------


def test_newton_model_matches_finite_differences():
    rng = np.random.default_rng(3)
    n, h = 5, 1e-4
    A, B = rng.standard_normal((n, n)), rng.standard_normal((n, n))
    C = dsa_module._haar_orthogonal(n, rng)
    basis, iu = dsa_module._skew_basis(n)
    step = np.eye(len(iu[0]))

    def f(p):
        return dsa_module._alignment(A, B, C @ expm(dsa_module._skew_from_coords(p, iu, n)))

    grad, hess = dsa_module._chart_derivatives(C.T @ A @ C, B, basis, iu)

    fd_grad = [(f(h * e) - f(-h * e)) / (2 * h) for e in step]
    fd_hess = [[(f(h * (a + b)) - f(h * (a - b)) - f(h * (b - a)) + f(-h * (a + b))) / (4 * h * h)
                for b in step] for a in step]
    np.testing.assert_allclose(grad, fd_grad, atol=1e-7)
    np.testing.assert_allclose(hess, fd_hess, atol=1e-5)


@pytest.mark.parametrize("radius", [0.05, 0.5, 5.0])
def test_trust_region_step_minimises_the_model_in_the_ball(radius):
    rng = np.random.default_rng(int(radius * 100))
    g = rng.standard_normal(6)
    H = rng.standard_normal((6, 6))
    H = H + H.T  # indefinite
    candidates = rng.standard_normal((20000, 6))
    candidates *= radius * rng.random((20000, 1)) ** (1 / 6) / np.linalg.norm(candidates, axis=1,
                                                                               keepdims=True)

    p, _ = dsa_module._trust_region_step(g, H, radius)

    def model(q):
        return q @ g + 0.5 * np.einsum("...i,ij,...j->...", q, H, q)

    assert np.linalg.norm(p) <= radius * (1 + 1e-8)
    assert model(p) <= model(candidates).min() + 1e-12


def test_trust_region_step_leaves_a_saddle_along_negative_curvature():
    H = np.diag([-1.0, 2.0, 3.0])

    p, lam_min = dsa_module._trust_region_step(np.zeros(3), H, radius=0.5)

    np.testing.assert_allclose(np.abs(p), [0.5, 0.0, 0.0], atol=1e-12)
    assert lam_min == -1.0


def test_operator_conjugated_by_a_reflection_is_recovered_exactly():
    rng = np.random.default_rng(0)
    A = rng.standard_normal((6, 6))
    Q = _orthogonal_with_reflection(6, seed=1)

    score, C, loss = procrustes_over_vector_fields(Q @ A @ Q.T, A)

    assert loss < 1e-12
    assert score < 1e-5
    assert np.linalg.det(C) < 0  # only reachable outside SO(n)


def test_alignment_is_orthogonal_and_gives_the_reported_loss():
    rng = np.random.default_rng(1)
    A, B = rng.standard_normal((7, 7)), rng.standard_normal((7, 7))

    score, C, loss = procrustes_over_vector_fields(A, B)

    An, Bn = A / np.linalg.norm(A), B / np.linalg.norm(B)
    np.testing.assert_allclose(C @ C.T, np.eye(7), atol=1e-12)
    assert loss == pytest.approx(np.sum((An - C @ Bn @ C.T) ** 2), abs=1e-12)
    assert score == pytest.approx(np.arccos(1 - loss / 2), abs=1e-9)  # unit-norm identity
    assert score == pytest.approx(angular_score(A, B, C), abs=1e-12)


def test_euclidean_score_is_the_root_of_the_loss():
    rng = np.random.default_rng(2)
    A, B = rng.standard_normal((5, 5)), rng.standard_normal((5, 5))

    score, _, loss = procrustes_over_vector_fields(A, B, score_method="euclidean")

    assert score == pytest.approx(np.sqrt(loss), rel=1e-12)


def test_procrustes_is_deterministic_given_the_seed():
    rng = np.random.default_rng(4)
    A, B = rng.standard_normal((6, 6)), rng.standard_normal((6, 6))

    first = procrustes_over_vector_fields(A, B, seed=7)
    second = procrustes_over_vector_fields(A, B, seed=7)

    assert first[0] == second[0]
    np.testing.assert_array_equal(first[1], second[1])


# ---------------------------------------------------------------------------------------------
# DSA end to end
# ---------------------------------------------------------------------------------------------


def test_orthogonally_mixed_copy_scores_near_zero(systems):
    x = systems["rotation"]
    Q = _orthogonal_with_reflection(x.shape[2], seed=5)

    result = dsa(x, x @ Q)

    assert float(result.score) < 1e-5


def test_different_dynamics_score_clearly_higher_than_a_second_sample(systems):
    same = float(dsa(systems["rotation"], systems["rotation_again"]).score)
    node = float(dsa(systems["rotation"], systems["node"]).score)
    faster = float(dsa(systems["rotation"], systems["fast_rotation"]).score)

    assert same < 0.1
    assert node > 2 * same
    assert faster > 2 * same


def test_dsa_returns_score_loss_and_parameters(systems):
    result = dsa(systems["rotation"], systems["node"], rank=6, seed=3)

    assert set(result.data_vars) == {"score", "loss", "alignment"}
    assert result.score.ndim == 0 and result.loss.ndim == 0
    assert result.alignment.shape == (6, 6)
    assert result.score.attrs["units"] == "rad"
    assert {k: result.attrs[k] for k in ("n_delays", "delay_interval", "rank", "seed")} == \
        {"n_delays": 5, "delay_interval": 2, "rank": 6, "seed": 3}
    assert result.attrs["score_method"] == "angular"


def test_dataarray_input_is_read_by_dimension_name(systems):
    x, y = systems["rotation"], systems["node"]
    transposed = xr.DataArray(x, dims=("condition", "time", "unit")).transpose("unit", "time",
                                                                              "condition")

    from_xarray = float(dsa(transposed, y).score)

    assert from_xarray == float(dsa(x, y).score)


def test_single_trajectory_dataarray_is_one_condition(systems):
    x, y = systems["rotation"][0], systems["node"]
    trajectory = xr.DataArray(x.T, dims=("unit", "time"))

    assert float(dsa(trajectory, y).score) == float(dsa(x[np.newaxis], y).score)


def test_result_survives_a_netcdf_round_trip(systems, tmp_path):
    result = dsa(systems["rotation"], systems["node"])

    result.to_netcdf(tmp_path / "dsa.nc", engine="h5netcdf")

    with xr.open_dataset(tmp_path / "dsa.nc", engine="h5netcdf") as loaded:
        xr.testing.assert_identical(loaded.load(), result)


# ---------------------------------------------------------------------------------------------
# Agreement with dsa-metric (the reference: Adam, 2000 steps, about 5 s a pair)
# ---------------------------------------------------------------------------------------------


def _reference_dsa(x, y):
    """Score and final loss of dsa-metric at the settings that reproduce the paper."""
    reference = pytest.importorskip("DSA")
    torch = pytest.importorskip("torch")
    torch.manual_seed(0)  # its optimiser initialises layers from torch's global RNG
    model = reference.DSA(x, y, **REFERENCE)
    score = model.fit_score()
    return score, model.simdist.losses[-1]


# Pairs on which the reference's optimiser converges (on others it stops short: see below).
@pytest.mark.parametrize(
    ("kind_x", "seed_x", "kind_y", "seed_y"),
    [("rotation", 1, "node", 2), ("node", 11, "fast_rotation", 12),
     ("rotation", 21, "fast_rotation", 22)],
)
def test_matches_reference_score_with_no_higher_loss(kind_x, seed_x, kind_y, seed_y):
    x, y = _system(kind_x, seed_x), _system(kind_y, seed_y)
    ref_score, ref_loss = _reference_dsa(x, y)

    ours = dsa(x, y)

    assert float(ours.loss) <= ref_loss + 1e-5
    assert abs(float(ours.score) - ref_score) < 2e-3


def test_reaches_a_lower_loss_where_reference_stalls(systems):
    # On an exactly mixed copy the reference's first-order optimiser stops short of the
    # zero-loss alignment (score ~0.02); ours must find it.
    x = systems["rotation"]
    y = x @ _orthogonal_with_reflection(x.shape[2], seed=5)
    ref_score, ref_loss = _reference_dsa(x, y)

    ours = dsa(x, y)

    assert float(ours.loss) <= ref_loss + 1e-5
    assert float(ours.score) <= ref_score + 1e-6


# ---------------------------------------------------------------------------------------------
# Input validation
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"x": xr.DataArray(np.zeros((2, 30, 3)), dims=("trial", "time", "unit"))},
         "x: expected a DataArray with dims"),
        ({"x": np.full((2, 30, 3), np.nan)}, "x: expected finite values"),
        ({"x": np.zeros((2, 30, 3, 1))}, "x: expected a 3-D array"),
        ({"y": np.ones((2, 8, 3))}, r"y: expected at least 9 time points .* got 8"),
        ({"y": np.ones((2, 9, 3))}, r"y: expected at least 10 time points .* got 9"),
        ({"rank": 16}, "rank: expected at most the embedding dimension of x, .* = 15, got 16"),
        ({"rank": 0}, "rank: expected an integer >= 1"),
        ({"n_delays": 2.5}, "n_delays: expected an integer >= 1"),
        ({"seed": -1}, "seed: expected an integer >= 0"),
        ({"score_method": "wasserstein"}, "score_method: expected one of"),
    ],
)
def test_bad_input_raises_value_error(kwargs, match):
    rng = np.random.default_rng(0)
    args = {"x": rng.standard_normal((2, 30, 3)), "y": rng.standard_normal((2, 30, 3))}
    args.update(kwargs)

    with pytest.raises(ValueError, match=match):
        dsa(**args)


@pytest.mark.parametrize(
    ("A", "B", "match"),
    [
        (np.eye(3), np.eye(4), r"B: expected the shape of A, \(3, 3\)"),
        (np.ones((3, 2)), np.eye(3), "A: expected a square matrix"),
        (np.eye(3), np.zeros((3, 3)), "B: expected a non-zero matrix"),
        (np.eye(3), np.diag([1.0, np.inf, 1.0]), "B: expected finite values"),
    ],
)
def test_bad_operators_raise_value_error(A, B, match):
    with pytest.raises(ValueError, match=match):
        procrustes_over_vector_fields(A, B)
