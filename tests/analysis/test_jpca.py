import numpy as np
import pytest
import scipy.linalg
import xarray as xr

from motorloop.analysis.jpca import (
    canonical_plane_axes,
    fit_linear_dynamics,
    fit_r2,
    fit_skew_symmetric_dynamics,
    jpca,
    rotation_planes,
    state_derivative_angles,
)

DT = 0.01


def _rotation_generator(frequencies, seed=0):
    """Skew-symmetric A with the given angular frequencies (rad/s) in a random orthonormal basis."""
    k = 2 * len(frequencies)
    blocks = np.zeros((k, k))
    for plane, omega in enumerate(frequencies):
        blocks[2 * plane, 2 * plane + 1] = -omega
        blocks[2 * plane + 1, 2 * plane] = omega
    basis, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(k, k)))
    return basis @ blocks @ basis.T


def _simulate(generator, n_condition=8, n_time=60, n_unit=20, t0=0.0, seed=1):
    """x(t+1) = expm(A dt) x(t), embedded orthonormally into units.

    Initial states come in +/- pairs, so the grand mean is zero and PCA's centring leaves the
    linear dynamics untouched (jPCA's skew structure holds only up to orthogonal maps).
    """
    rng = np.random.default_rng(seed)
    k = generator.shape[0]
    step = scipy.linalg.expm(generator * DT)
    initial = rng.normal(size=(n_condition // 2, k))
    states = np.empty((n_condition, n_time, k))
    states[:, 0] = np.concatenate([initial, -initial])
    for t in range(1, n_time):
        states[:, t] = states[:, t - 1] @ step.T
    embedding = np.linalg.qr(rng.normal(size=(n_unit, k)))[0].T
    times = t0 + np.arange(n_time) * DT
    return xr.DataArray(
        states @ embedding,
        dims=("condition", "time", "unit"),
        coords={"time": ("time", times, {"units": "s"})},
    )


@pytest.fixture(scope="module")
def rotational_fit():
    frequencies = 2 * np.pi * np.array([1.5, 0.6])
    return frequencies, jpca(_simulate(_rotation_generator(frequencies)), n_pcs=4)


def test_skew_fit_recovers_true_rotation_frequencies(rotational_fit):
    frequencies, result = rotational_fit

    np.testing.assert_allclose(result["frequency"].values, frequencies, rtol=1e-2)


def test_eigenvalues_of_m_skew_are_imaginary_pairs_at_plane_frequencies(rotational_fit):
    _, result = rotational_fit
    omega = result["frequency"].values

    np.testing.assert_allclose(result["eigenvalue_real"].values, 0.0, atol=1e-10)
    np.testing.assert_allclose(
        result["eigenvalue_imag"].values, [omega[0], -omega[0], omega[1], -omega[1]]
    )


def test_rotational_system_fits_skew_as_well_as_best(rotational_fit):
    _, result = rotational_fit

    assert result["r2_best"] > 0.999
    assert result["r2_skew"] > 0.99
    assert result["r2_best"] - result["r2_skew"] < 0.01
    assert result["r2_skew_top_plane"] > 0.99


def test_rotational_system_has_state_derivative_angles_near_quarter_turn(rotational_fit):
    _, result = rotational_fit

    assert result["mean_cos_to_pi_over_2"] > 0.99
    assert result["angle_circular_mean"] == pytest.approx(np.pi / 2, abs=0.1)


def test_decaying_system_has_no_rotational_fit():
    result = jpca(_simulate(-4.0 * np.eye(4)), n_pcs=4)

    assert result["r2_best"] > 0.999
    assert abs(float(result["r2_skew"])) < 1e-6


def test_symmetric_negative_definite_system_has_low_rotational_fit():
    basis, _ = np.linalg.qr(np.random.default_rng(5).normal(size=(4, 4)))
    generator = -basis @ np.diag([3.0, 5.0, 8.0, 12.0]) @ basis.T

    result = jpca(_simulate(generator), n_pcs=4)

    assert result["r2_best"] > 0.999
    assert result["r2_skew"] < 0.1


def test_planes_are_ordered_by_rotation_frequency():
    frequencies = 2 * np.pi * np.array([0.5, 2.0, 1.0])

    result = jpca(_simulate(_rotation_generator(frequencies), n_condition=12), n_pcs=6)

    np.testing.assert_allclose(result["frequency"].values, np.sort(frequencies)[::-1], rtol=2e-2)


def test_plane_variances_add_up_to_the_pc_variance(rotational_fit):
    _, result = rotational_fit
    captured = result["variance_captured"].values

    assert np.all((captured >= 0) & (captured <= 1))
    assert captured.sum() == pytest.approx(result["pc_variance_captured"].values.sum())
    # the simulated activity has exactly four dimensions, so four PCs hold all of it
    assert captured.sum() == pytest.approx(1.0)


def test_jpc_basis_is_orthonormal(rotational_fit):
    _, result = rotational_fit
    basis = result["jpc_basis"].values.reshape(4, 4)

    np.testing.assert_allclose(basis.T @ basis, np.eye(4), atol=1e-12)


def test_projection_is_pc_scores_in_the_jpc_basis(rotational_fit):
    _, result = rotational_fit

    expected = np.einsum("ctk,kpa->ctpa", result["pc_scores"].values, result["jpc_basis"].values)
    np.testing.assert_allclose(result["projection"].values, expected)


def _vectorised_skew_regression(state, derivative):
    """Churchland's parametrisation: M = sum_p m_p (E_ij - E_ji), solved by plain least squares."""
    k = state.shape[1]
    rows, cols = np.triu_indices(k, 1)
    columns = []
    for i, j in zip(rows, cols, strict=True):
        generator = np.zeros((k, k))
        generator[i, j], generator[j, i] = 1.0, -1.0
        columns.append((state @ generator.T).ravel())
    m, *_ = np.linalg.lstsq(np.column_stack(columns), derivative.ravel(), rcond=None)
    result = np.zeros((k, k))
    result[rows, cols], result[cols, rows] = m, -m
    return result


def test_skew_regression_equals_vectorised_parametrisation():
    rng = np.random.default_rng(7)
    state = rng.normal(size=(300, 6)) @ rng.normal(size=(6, 6))
    derivative = state @ rng.normal(size=(6, 6)) + rng.normal(size=(300, 6))

    m_skew = fit_skew_symmetric_dynamics(state, derivative)

    np.testing.assert_allclose(m_skew, _vectorised_skew_regression(state, derivative), atol=1e-10)
    np.testing.assert_array_equal(m_skew, -m_skew.T)


def test_skew_regression_is_at_least_as_good_as_any_other_skew_matrix():
    rng = np.random.default_rng(8)
    state = rng.normal(size=(200, 4))
    derivative = rng.normal(size=(200, 4))
    m_skew = fit_skew_symmetric_dynamics(state, derivative)
    perturbation = rng.normal(size=(4, 4))

    best = fit_r2(state, derivative, m_skew)
    moved = fit_r2(state, derivative, m_skew + 1e-3 * (perturbation - perturbation.T))

    assert best > moved


def test_unconstrained_fit_recovers_a_known_linear_map():
    rng = np.random.default_rng(9)
    truth = rng.normal(size=(5, 5))
    state = rng.normal(size=(100, 5))

    np.testing.assert_allclose(fit_linear_dynamics(state, state @ truth.T), truth, atol=1e-10)


def test_rotation_planes_rotate_counter_clockwise_at_their_frequency():
    generator = _rotation_generator([3.0, 1.0, 3.0], seed=4)  # repeated frequency

    basis, frequency = rotation_planes(generator)

    np.testing.assert_allclose(frequency, [3.0, 3.0, 1.0])
    flat = basis.reshape(6, 6)
    np.testing.assert_allclose(flat.T @ flat, np.eye(6), atol=1e-12)
    for plane, omega in enumerate(frequency):
        x_axis, y_axis = basis[:, plane, 0], basis[:, plane, 1]
        np.testing.assert_allclose(generator @ x_axis, omega * y_axis, atol=1e-10)
        np.testing.assert_allclose(generator @ y_axis, -omega * x_axis, atol=1e-10)


def _turned(basis, angles):
    """``basis`` with each plane's axes turned in the plane by its angle (radians)."""
    out = basis.copy()
    for p, a in enumerate(angles):
        turn = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
        out[:, p, :] = basis[:, p, :] @ turn
    return out


def test_canonical_plane_axes_do_not_depend_on_the_solvers_in_plane_turn():
    generator = _rotation_generator([3.0, 1.0], seed=5)
    basis, _ = rotation_planes(generator)
    rng = np.random.default_rng(6)
    initial = rng.normal(size=(8, 4)) * [3.0, 1.0, 2.0, 0.5]
    components = np.linalg.qr(rng.normal(size=(12, 4)))[0].T

    reference = canonical_plane_axes(basis, initial, components)
    for angles in ([np.pi, 0.0], [0.3, -2.0], [np.pi / 2, np.pi]):
        np.testing.assert_allclose(
            canonical_plane_axes(_turned(basis, angles), initial, components), reference,
            atol=1e-12)
    # still the rotation planes of the generator, counter-clockwise
    for plane, omega in enumerate([3.0, 1.0]):
        x_axis, y_axis = reference[:, plane, 0], reference[:, plane, 1]
        np.testing.assert_allclose(generator @ x_axis, omega * y_axis, atol=1e-10)


def test_canonical_x_axis_is_along_the_initial_spread_with_a_positive_top_loading():
    basis = np.eye(2).reshape(2, 1, 2)
    spread = np.array([[2.0, 1.6], [-2.0, -1.6], [0.1, -0.1], [-0.1, 0.1]])  # about (5, 4)
    components = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])  # unit loadings of the PCs

    axes = canonical_plane_axes(basis, spread, components)[:, 0, :]

    x_axis = axes[:, 0]
    top_eigvec = np.linalg.eigh((spread - spread.mean(0)).T @ (spread - spread.mean(0)))[1][:, -1]
    np.testing.assert_allclose(abs(x_axis @ top_eigvec), 1.0, atol=1e-12)
    loadings = components.T @ x_axis  # (x1, -x0, 0): the largest is -x0, so x0 < 0
    assert loadings[np.argmax(np.abs(loadings))] > 0
    np.testing.assert_allclose(axes[:, 1], [-x_axis[1], x_axis[0]], atol=1e-12)  # +90 deg


def test_rotation_planes_of_zero_matrix_have_zero_frequency():
    basis, frequency = rotation_planes(np.zeros((4, 4)))

    np.testing.assert_array_equal(frequency, [0.0, 0.0])
    np.testing.assert_allclose(basis.reshape(4, 4).T @ basis.reshape(4, 4), np.eye(4))


def test_angles_of_counter_clockwise_circle_are_quarter_turn_plus_half_step():
    step = 0.1
    phase = np.arange(20) * step
    circle = np.stack([np.cos(phase), np.sin(phase)], axis=-1)[None]

    angles = state_derivative_angles(circle)

    np.testing.assert_allclose(angles["angle"].values, np.pi / 2 + step / 2)
    np.testing.assert_allclose(angles["state_radius"].values, 1.0)


def test_angles_of_expansion_and_contraction_are_zero_and_pi():
    ray = np.linspace(1.0, 2.0, 5)[:, None] * np.array([0.6, 0.8])
    data = np.stack([ray, ray[::-1]])

    angles = state_derivative_angles(data)["angle"].values

    np.testing.assert_allclose(angles[0], 0.0, atol=1e-12)
    np.testing.assert_allclose(np.abs(angles[1]), np.pi)


def test_epoch_selects_inclusive_window_around_movement_onset():
    data = _simulate(_rotation_generator([4.0, 2.0]), n_time=101, t0=-0.5)

    result = jpca(data, n_pcs=4, epoch_start=-0.28, epoch_stop=0.22)

    assert result.sizes["time"] == 51
    assert result["time"].values[0] == pytest.approx(-0.28)
    assert result["time"].values[-1] == pytest.approx(0.22)
    assert result.sizes["derivative_time"] == 50
    assert result.attrs["epoch_start"] == pytest.approx(-0.28)


def test_subtracting_cross_condition_mean_removes_a_shared_signal():
    data = _simulate(_rotation_generator([6.0, 2.0]))
    shared = np.random.default_rng(3).normal(size=(1, data.sizes["time"], data.sizes["unit"]))

    clean = jpca(data, n_pcs=4, subtract_cross_condition_mean=True)
    polluted = jpca(data + shared, n_pcs=4, subtract_cross_condition_mean=True)
    kept = jpca(data + shared, n_pcs=4)

    np.testing.assert_allclose(polluted["frequency"], clean["frequency"], rtol=1e-8)
    assert kept["r2_skew"] < clean["r2_skew"] - 0.1


def test_soft_normalisation_divides_by_range_plus_offset():
    data = _simulate(_rotation_generator([6.0, 2.0])) * np.linspace(1.0, 30.0, 20)
    spread = data.max(("condition", "time")) - data.min(("condition", "time"))

    normalised = jpca(data, n_pcs=4, soft_normalise=True, soft_norm_offset=5.0)
    by_hand = jpca(data / (spread + 5.0), n_pcs=4)

    np.testing.assert_allclose(normalised["m_skew"], by_hand["m_skew"])
    assert normalised.attrs["soft_normalise"] == 1


def test_numpy_input_uses_time_in_bins():
    data = _simulate(_rotation_generator([6.0, 2.0])).values

    result = jpca(data, n_pcs=4)

    # one bin is DT seconds, so frequencies come out per bin
    np.testing.assert_allclose(result["frequency"].values, [6.0 * DT, 2.0 * DT], rtol=1e-2)
    assert result["frequency"].attrs["units"] == "rad/bin"


def test_rejects_odd_number_of_pcs():
    with pytest.raises(ValueError, match=r"n_pcs: expected an even number"):
        jpca(_simulate(_rotation_generator([6.0, 2.0])), n_pcs=3)


def test_rejects_more_pcs_than_units():
    data = _simulate(_rotation_generator([6.0, 2.0]), n_unit=4)
    with pytest.raises(ValueError, match=r"data: expected at least 6 units"):
        jpca(data, n_pcs=6)


def test_rejects_too_few_state_transitions():
    data = _simulate(_rotation_generator([6.0, 2.0]), n_condition=2, n_time=3)
    with pytest.raises(ValueError, match=r"data: expected at least 5 state transitions"):
        jpca(data, n_pcs=4)


def test_rejects_nan():
    data = _simulate(_rotation_generator([6.0, 2.0])).copy()
    data[1, 2, 3] = np.nan
    with pytest.raises(ValueError, match=r"data: expected finite values"):
        jpca(data, n_pcs=4)


def test_rejects_two_dimensional_input():
    with pytest.raises(ValueError, match=r"data: expected a 3-D array"):
        jpca(np.ones((50, 10)), n_pcs=4)


def test_rejects_epoch_with_fewer_than_two_points():
    data = _simulate(_rotation_generator([6.0, 2.0]))
    with pytest.raises(ValueError, match=r"data: expected at least 2 time points inside"):
        jpca(data, n_pcs=4, epoch_start=0.1, epoch_stop=0.1)


def test_rejects_reversed_epoch():
    data = _simulate(_rotation_generator([6.0, 2.0]))
    with pytest.raises(ValueError, match=r"epoch_start: expected <= epoch_stop"):
        jpca(data, n_pcs=4, epoch_start=0.3, epoch_stop=0.1)


def test_rejects_uneven_time_coordinate():
    data = _simulate(_rotation_generator([6.0, 2.0]))
    times = data["time"].values.copy()
    times[10:] += 0.005
    with pytest.raises(ValueError, match=r"data: expected an increasing, evenly spaced time"):
        jpca(data.assign_coords(time=times), n_pcs=4)


def test_rejects_negative_soft_norm_offset():
    with pytest.raises(ValueError, match=r"soft_norm_offset: expected a number >= 0"):
        jpca(_simulate(_rotation_generator([6.0, 2.0])), n_pcs=4, soft_norm_offset=-1.0)


def test_rejects_mean_subtraction_with_one_condition():
    data = _simulate(_rotation_generator([6.0, 2.0])).isel(condition=[0])
    with pytest.raises(ValueError, match=r"data: expected at least 2 conditions"):
        jpca(data, n_pcs=4, subtract_cross_condition_mean=True)


def test_skew_regression_rejects_mismatched_shapes():
    with pytest.raises(ValueError, match=r"derivative: expected the shape of state"):
        fit_skew_symmetric_dynamics(np.ones((20, 4)), np.ones((20, 3)))


def test_skew_regression_rejects_rank_deficient_state():
    state = np.random.default_rng(0).normal(size=(30, 3))
    state = np.column_stack([state, state[:, 0]])
    with pytest.raises(ValueError, match=r"state: expected full column rank 4"):
        fit_skew_symmetric_dynamics(state, state)


def test_skew_regression_rejects_too_few_samples():
    with pytest.raises(ValueError, match=r"state: expected at least 4 samples"):
        fit_skew_symmetric_dynamics(np.eye(3, 4), np.eye(3, 4))


def test_skew_regression_rejects_nan():
    state = np.random.default_rng(0).normal(size=(30, 2))
    derivative = state.copy()
    derivative[0, 0] = np.nan
    with pytest.raises(ValueError, match=r"derivative: expected finite values"):
        fit_skew_symmetric_dynamics(state, derivative)


def test_rotation_planes_rejects_non_skew_matrix():
    with pytest.raises(ValueError, match=r"m_skew: expected a skew-symmetric matrix"):
        rotation_planes(np.eye(4))


def test_rotation_planes_rejects_odd_size():
    with pytest.raises(ValueError, match=r"m_skew: expected a square matrix of even size"):
        rotation_planes(np.zeros((3, 3)))


def test_angles_reject_wrong_shape():
    with pytest.raises(ValueError, match=r"plane_projection: expected shape \(condition, time"):
        state_derivative_angles(np.ones((2, 10, 3)))


def test_angles_reject_single_time_point():
    with pytest.raises(ValueError, match=r"plane_projection: expected at least 2 time points"):
        state_derivative_angles(np.ones((2, 1, 2)))


def test_angles_reject_nan():
    data = np.ones((2, 5, 2))
    data[0, 0, 0] = np.nan
    with pytest.raises(ValueError, match=r"plane_projection: expected finite values"):
        state_derivative_angles(data)


def test_rejects_soft_normalising_a_constant_unit_without_offset():
    data = _simulate(_rotation_generator([6.0, 2.0])).copy()
    data[:, :, 0] = 1.0
    with pytest.raises(ValueError, match=r"data: soft normalisation divides by zero"):
        jpca(data, n_pcs=4, soft_normalise=True, soft_norm_offset=0.0)


def test_rejects_activity_of_lower_dimension_than_n_pcs():
    data = _simulate(_rotation_generator([6.0]))  # two-dimensional dynamics
    with pytest.raises(ValueError, match=r"data: expected activity spanning at least 4 dim"):
        jpca(data, n_pcs=4)


def test_rejects_non_boolean_option():
    with pytest.raises(ValueError, match=r"subtract_cross_condition_mean: expected True or False"):
        jpca(_simulate(_rotation_generator([6.0, 2.0])), n_pcs=4,
             subtract_cross_condition_mean="no")
