"""jPCA: rotational structure of population dynamics (Churchland et al. 2012).

The population state ``x(t, c)`` (top PCs of the activity) is fitted by the linear dynamics
``dx/dt = M x`` twice: with an unconstrained ``M_best`` and with a skew-symmetric ``M_skew``,
whose dynamics are pure rotations. The jPC planes are the invariant planes of ``M_skew``, ordered
by rotation frequency. Conventions follow Churchland's reference code: forward differences
``(x(t+1) - x(t)) / dt`` paired with ``x(t)``, and R² = 1 - SSE / sum(dx²) (not mean-centred).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
import xarray as xr

from motorloop.validation import (
    as_matrix,
    as_neural_data,
    check_at_least,
    check_bool,
    check_finite,
    check_integer,
    check_positive_real,
    check_rank,
    check_real,
    labels_from_one,
    stack_samples,
    time_units,
    uniform_time_step,
)
from motorloop.analysis.pca import PCAFit, fit_pca
from motorloop.preprocess import spikes

PLANE_AXES = ("x", "y")


def jpca(
    data: xr.DataArray | np.ndarray,
    n_pcs: int = 12,
    epoch_start: float | None = None,
    epoch_stop: float | None = None,
    subtract_cross_condition_mean: bool = False,
    soft_normalise: bool = False,
    soft_norm_offset: float = 5.0,
) -> xr.Dataset:
    """Fit jPCA to condition-averaged population activity.

    Parameters
    ----------
    data : xarray.DataArray or numpy.ndarray
        Activity with dims ``("condition", "time", "unit")``; the time coordinate must be evenly
        spaced (numpy input: time in bins).
    n_pcs : int
        Number of principal components to fit the dynamics in; even, >= 2 (P1: 12, P2: 4).
    epoch_start, epoch_stop : float, optional
        Inclusive time window analysed, in the units of the time coordinate. Default: all times.
    subtract_cross_condition_mean : bool
        Remove the mean over conditions at each time and unit before PCA (standard jPCA). P1
        keeps it (default False). Either way PCA centres each unit on its window mean.
    soft_normalise : bool
        Divide each unit by ``range + soft_norm_offset`` (range over all conditions and times of
        ``data``) first. Default False, because the preprocessing step already normalises rates.
    soft_norm_offset : float
        Offset of the soft normalisation, in the units of ``data`` (5 Hz in P1); >= 0.

    Returns
    -------
    xarray.Dataset
        ``projection`` (condition, time, plane, plane_axis): PC states in the jPC planes;
        ``jpc_basis`` (pc, plane, plane_axis): orthonormal plane axes in PC space;
        ``pc_components`` (pc, unit), ``pc_scores`` (condition, time, pc);
        ``frequency`` (plane): rotation frequency in rad per time unit, non-increasing;
        ``eigenvalue_real``, ``eigenvalue_imag`` (eigen): eigenvalues of ``M_skew`` in plane
        order (+i w, -i w per plane); ``m_skew``, ``m_best`` (pc, pc_in);
        ``r2_skew``, ``r2_best``: fit quality in all ``n_pcs`` dims; ``r2_skew_top_plane``,
        ``r2_best_top_plane``: in the first plane; ``variance_captured`` (plane) and
        ``pc_variance_captured`` (pc): fractions of the windowed data's total variance;
        ``state_derivative_angle``, ``state_radius`` (condition, derivative_time): see
        :func:`state_derivative_angles` (top plane); ``angle_circular_mean`` (radius-weighted)
        and ``mean_cos_to_pi_over_2`` (1 for pure rotation, about 0 for none).
    """
    activity = as_neural_data(data, "data")
    n_pcs = check_integer(n_pcs, "n_pcs", 2)
    if n_pcs % 2:
        raise ValueError(f"n_pcs: expected an even number (jPC planes pair PCs), got {n_pcs}")
    subtract_mean = check_bool(subtract_cross_condition_mean, "subtract_cross_condition_mean")
    soft_normalise = check_bool(soft_normalise, "soft_normalise")
    soft_norm_offset = check_positive_real(soft_norm_offset, "soft_norm_offset", allow_zero=True)
    dt = uniform_time_step(activity, "data")
    prepared = _prepare(activity, soft_normalise, soft_norm_offset, subtract_mean)
    window = _select_epoch(prepared, epoch_start, epoch_stop, dt)
    _check_enough_samples(window, n_pcs)
    check_rank(stack_samples(window), n_pcs, "data")

    fit = fit_pca(stack_samples(window), n_pcs)
    states = fit.scores.reshape(window.sizes["condition"], window.sizes["time"], n_pcs)
    pre_state = states[:, :-1].reshape(-1, n_pcs)
    derivative = (np.diff(states, axis=1) / dt).reshape(-1, n_pcs)
    m_skew = fit_skew_symmetric_dynamics(pre_state, derivative)
    basis, frequency = rotation_planes(m_skew)
    # one condition has no spread of initial states: its trajectory's spread decides instead
    spread = states[:, 0] if states.shape[0] > 1 else states[0]
    basis = canonical_plane_axes(basis, spread, fit.components)
    projection = np.einsum("ctk,kpa->ctpa", states, basis)

    result = xr.merge([
        _geometry_variables(window, fit, states, basis, projection),
        _dynamics_variables(pre_state, derivative, m_skew, basis, frequency, time_units(activity)),
        _angle_variables(state_derivative_angles(projection[:, :, 0, :]), window),
    ])
    result.attrs = {
        "analysis": "jpca",
        "n_pcs": n_pcs,
        "epoch_start": float(window["time"].values[0]),
        "epoch_stop": float(window["time"].values[-1]),
        "dt": dt,
        "time_units": time_units(activity),
        "subtract_cross_condition_mean": int(subtract_mean),
        "soft_normalise": int(soft_normalise),
        "soft_norm_offset": soft_norm_offset,
    }
    return result


def _geometry_variables(
    window: xr.DataArray, fit: PCAFit, states: np.ndarray, basis: np.ndarray,
    projection: np.ndarray,
) -> xr.Dataset:
    n_pcs = states.shape[2]
    total_variance = np.sum((stack_samples(window) - fit.mean) ** 2)
    return xr.Dataset(
        {
            "projection": (("condition", "time", "plane", "plane_axis"), projection),
            "jpc_basis": (("pc", "plane", "plane_axis"), basis),
            "pc_components": (("pc", "unit"), fit.components),
            "pc_scores": (("condition", "time", "pc"), states),
            "variance_captured": ("plane", np.sum(projection**2, axis=(0, 1, 3)) / total_variance),
            "pc_variance_captured": ("pc", fit.explained_variance_ratio),
        },
        coords={
            "condition": window["condition"],
            "time": window["time"],
            "unit": window["unit"],
            "pc": labels_from_one(n_pcs),
            "plane": labels_from_one(n_pcs // 2),
            "plane_axis": list(PLANE_AXES),
        },
    )


def _dynamics_variables(
    pre_state: np.ndarray, derivative: np.ndarray, m_skew: np.ndarray, basis: np.ndarray,
    frequency: np.ndarray, units: str,
) -> xr.Dataset:
    m_best = fit_linear_dynamics(pre_state, derivative)
    top_plane = basis[:, 0, :]
    eigen_real, eigen_imag = _plane_ordered_eigenvalues(m_skew)
    labels = labels_from_one(m_skew.shape[0])
    return xr.Dataset(
        {
            "frequency": ("plane", frequency, {"units": f"rad/{units}"}),
            "eigenvalue_real": ("eigen", eigen_real, {"units": f"1/{units}"}),
            "eigenvalue_imag": ("eigen", eigen_imag, {"units": f"rad/{units}"}),
            "m_skew": (("pc", "pc_in"), m_skew),
            "m_best": (("pc", "pc_in"), m_best),
            "r2_skew": fit_r2(pre_state, derivative, m_skew),
            "r2_best": fit_r2(pre_state, derivative, m_best),
            "r2_skew_top_plane": fit_r2(pre_state, derivative, m_skew, top_plane),
            "r2_best_top_plane": fit_r2(pre_state, derivative, m_best, top_plane),
        },
        coords={"pc": labels, "pc_in": labels, "plane": labels_from_one(labels.size // 2)},
    )


def fit_linear_dynamics(state: np.ndarray, derivative: np.ndarray) -> np.ndarray:
    """Least-squares ``M`` of any form with ``derivative ≈ state @ M.T`` (``dx/dt = M x``).

    Parameters
    ----------
    state, derivative : numpy.ndarray
        Matrices shaped ``(samples, k)`` with at least ``k`` samples.

    Returns
    -------
    numpy.ndarray
        ``M_best``, shape ``(k, k)``.
    """
    state, derivative = _check_regression_pair(state, derivative)
    solution, *_ = np.linalg.lstsq(state, derivative, rcond=None)
    return solution.T


def fit_skew_symmetric_dynamics(state: np.ndarray, derivative: np.ndarray) -> np.ndarray:
    """Least-squares skew-symmetric ``M`` with ``derivative ≈ state @ M.T``.

    Minimises ``||state @ M.T - derivative||_F`` over ``M = -M.T`` exactly. With
    ``C = X^T X`` and ``B = X^T dX``, the gradient of the objective projected onto the skew
    matrices vanishes iff ``M C + C M = B^T - B``, a Sylvester equation with a unique solution
    (necessarily skew) when ``X`` has full column rank. This equals the vectorised
    skew-symmetric regression of Churchland's code without building its large design matrix.

    Parameters
    ----------
    state, derivative : numpy.ndarray
        Matrices shaped ``(samples, k)``; ``state`` must have rank ``k``.

    Returns
    -------
    numpy.ndarray
        ``M_skew``, shape ``(k, k)``, exactly skew-symmetric.
    """
    state, derivative = _check_regression_pair(state, derivative)
    gram = state.T @ state
    cross = state.T @ derivative
    m_skew = scipy.linalg.solve_sylvester(gram, gram, cross.T - cross)
    return 0.5 * (m_skew - m_skew.T)  # remove rounding asymmetry


def rotation_planes(m_skew: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Invariant planes of a skew-symmetric matrix, ordered by rotation frequency.

    Uses the real Schur form, which is block diagonal for a skew matrix and stays orthonormal
    when frequencies repeat; zero eigenvalues are paired into planes of frequency 0.

    Parameters
    ----------
    m_skew : numpy.ndarray
        Skew-symmetric matrix, shape ``(k, k)`` with ``k`` even.

    Returns
    -------
    basis : numpy.ndarray
        Shape ``(k, k // 2, 2)``: orthonormal axes (x, y) of each plane, oriented so that the
        dynamics rotate counter-clockwise from x to y.
    frequency : numpy.ndarray
        Shape ``(k // 2,)``: rotation frequency ``|Im(eigenvalue)|`` of each plane, non-increasing.
    """
    m_skew = as_matrix(m_skew, "m_skew", min_rows=2)
    k = m_skew.shape[0]
    if m_skew.shape != (k, k) or k % 2:
        raise ValueError(f"m_skew: expected a square matrix of even size, got {m_skew.shape}")
    if not np.allclose(m_skew, -m_skew.T, atol=1e-10 * max(1.0, np.abs(m_skew).max())):
        raise ValueError("m_skew: expected a skew-symmetric matrix (M == -M.T)")
    schur_form, vectors = scipy.linalg.schur(m_skew, output="real")
    planes, frequencies, still_axes = [], [], []
    i = 0
    while i < k:
        if i + 1 < k and schur_form[i + 1, i] != 0.0:
            axes = vectors[:, i : i + 2].copy()
            if schur_form[i + 1, i] < 0:  # flip y so that dy/dt = +w x (counter-clockwise)
                axes[:, 1] *= -1
            planes.append(axes)
            frequencies.append(abs(schur_form[i + 1, i]))
            i += 2
        else:
            still_axes.append(vectors[:, i])
            i += 1
    for j in range(0, len(still_axes), 2):
        planes.append(np.column_stack(still_axes[j : j + 2]))
        frequencies.append(0.0)
    order = np.argsort(-np.asarray(frequencies), kind="stable")
    basis = np.stack([planes[p] for p in order], axis=1)
    return basis, np.asarray(frequencies)[order]


def canonical_plane_axes(
    basis: np.ndarray, states: np.ndarray, components: np.ndarray
) -> np.ndarray:
    """Turn each jPC plane's axes within the plane to a position fixed by the data alone.

    The invariant planes of ``M_skew`` fix each plane but not where its x axis points in it: the
    Schur solver returns an arbitrary in-plane rotation that changes with the CPU's LAPACK
    kernels. As in Churchland's jPCA code, the x axis is put along the largest spread of the
    initial states (the first time of the window, over conditions) in that plane. Its sign
    makes the largest unit loading of the axis (``components.T @ x``) positive, as scikit-learn
    signs principal axes, and y is x turned by +90 degrees, so the counter-clockwise
    orientation of :func:`rotation_planes` is kept.

    Parameters
    ----------
    basis : numpy.ndarray
        Shape ``(k, k // 2, 2)``: orthonormal (x, y) axes of each plane in PC space, x to y
        counter-clockwise (:func:`rotation_planes`).
    states : numpy.ndarray
        Shape ``(samples, k)``: the PC states whose spread orients the planes, e.g. those at
        the first time of the window, one per condition.
    components : numpy.ndarray
        Shape ``(k, units)``: the principal axes as rows, to sign the x axes in unit space.

    Returns
    -------
    numpy.ndarray
        The basis with each plane's axes turned within the plane, same shape.
    """
    basis = np.asarray(basis, dtype=np.float64)
    turned = np.empty_like(basis)
    for p in range(basis.shape[1]):
        axes = basis[:, p, :]
        in_plane = states @ axes
        in_plane = in_plane - in_plane.mean(axis=0)
        # principal axis of the initial states in plane coordinates (eigh sorts ascending)
        direction = np.linalg.eigh(in_plane.T @ in_plane)[1][:, -1]
        x_axis = axes @ direction
        loadings = components.T @ x_axis
        if loadings[np.argmax(np.abs(loadings))] < 0:
            direction = -direction
        turn = np.array([[direction[0], -direction[1]], [direction[1], direction[0]]])
        turned[:, p, :] = axes @ turn  # a rotation (det +1): x to y stays counter-clockwise
    return turned


def fit_r2(
    state: np.ndarray, derivative: np.ndarray, m: np.ndarray, plane: np.ndarray | None = None
) -> float:
    """Fit quality ``1 - SSE / sum(derivative²)`` of ``dx/dt = M x``, optionally in a subspace.

    Parameters
    ----------
    state, derivative : numpy.ndarray
        Matrices shaped ``(samples, k)``.
    m : numpy.ndarray
        Dynamics matrix, shape ``(k, k)``.
    plane : numpy.ndarray, optional
        Orthonormal columns ``(k, d)``; residual and derivative are projected onto them first
        (Churchland's 2-D R² uses the first jPC plane).

    Returns
    -------
    float
        R² (not mean-centred, as in Churchland's code).
    """
    residual = derivative - state @ m.T
    target = derivative
    if plane is not None:
        residual = residual @ plane
        target = target @ plane
    return float(1.0 - np.sum(residual**2) / np.sum(target**2))


def state_derivative_angles(plane_projection: xr.DataArray | np.ndarray) -> xr.Dataset:
    """Angle between the state and its derivative within one plane, at every time step.

    The derivative at ``t`` is the forward difference ``x(t+1) - x(t)``; the angle is the phase of
    the derivative minus the phase of the state, wrapped to ``(-pi, pi]``: ``+pi/2`` for
    counter-clockwise rotation about the origin, 0 for expansion, ``pi`` for contraction.

    Parameters
    ----------
    plane_projection : xarray.DataArray or numpy.ndarray
        Shape ``(condition, time, 2)`` (a DataArray with dims ``condition, time, plane_axis``),
        at least 2 time points.

    Returns
    -------
    xarray.Dataset
        ``angle`` and ``state_radius`` (the norm of the state), dims ``(condition, step)``.
    """
    if isinstance(plane_projection, xr.DataArray):
        plane_projection = plane_projection.transpose("condition", "time", "plane_axis").values
    values = np.asarray(plane_projection, dtype=np.float64)
    if values.ndim != 3 or values.shape[2] != 2:
        raise ValueError(
            f"plane_projection: expected shape (condition, time, 2), got {values.shape}"
        )
    check_at_least(values.shape[1], 2, "time points", "plane_projection")
    check_finite(values, "plane_projection")
    state = values[:, :-1]
    step = np.diff(values, axis=1)
    angle = np.arctan2(step[..., 1], step[..., 0]) - np.arctan2(state[..., 1], state[..., 0])
    wrapped = np.pi - np.mod(np.pi - angle, 2 * np.pi)
    return xr.Dataset(
        {
            "angle": (("condition", "step"), wrapped, {"units": "rad"}),
            "state_radius": (("condition", "step"), np.hypot(state[..., 0], state[..., 1])),
        }
    )


def _angle_variables(angles: xr.Dataset, window: xr.DataArray) -> xr.Dataset:
    angle = angles["angle"].values
    radius = angles["state_radius"].values
    weighted = np.sum(radius * np.exp(1j * angle))
    return xr.Dataset(
        {
            "state_derivative_angle": (("condition", "derivative_time"), angle, {"units": "rad"}),
            "state_radius": (("condition", "derivative_time"), radius),
            "angle_circular_mean": ((), float(np.angle(weighted)), {"units": "rad"}),
            "mean_cos_to_pi_over_2": ((), float(np.mean(np.cos(angle - np.pi / 2)))),
        },
        coords={"condition": window["condition"], "derivative_time": window["time"].values[:-1]},
    )


def _plane_ordered_eigenvalues(m_skew: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    eigenvalues = np.linalg.eigvals(m_skew)
    order = np.lexsort((-eigenvalues.imag, -np.abs(eigenvalues.imag)))
    eigenvalues = eigenvalues[order]
    return eigenvalues.real, eigenvalues.imag


def _prepare(
    activity: xr.DataArray, soft_normalise: bool, offset: float, subtract_mean: bool
) -> xr.DataArray:
    prepared = activity
    if soft_normalise:
        constant = activity.max(("condition", "time")) == activity.min(("condition", "time"))
        if offset == 0 and bool(constant.any()):
            raise ValueError(
                "data: soft normalisation divides by zero (a unit is constant and "
                "soft_norm_offset is 0)"
            )
        prepared = activity.copy(data=spikes.soft_normalise(activity.values, offset))
    if subtract_mean:
        check_at_least(activity.sizes["condition"], 2, "conditions to subtract their mean", "data")
        prepared = prepared - prepared.mean("condition")
    return prepared.transpose("condition", "time", "unit")


def _select_epoch(
    activity: xr.DataArray, start: float | None, stop: float | None, dt: float
) -> xr.DataArray:
    times = activity["time"].values
    lower = times[0] if start is None else check_real(start, "epoch_start")
    upper = times[-1] if stop is None else check_real(stop, "epoch_stop")
    if lower > upper:
        raise ValueError(f"epoch_start: expected <= epoch_stop ({upper}), got {lower}")
    tolerance = 1e-6 * dt  # window edges given in ms-rounded seconds must still include the bin
    inside = (times >= lower - tolerance) & (times <= upper + tolerance)
    check_at_least(int(inside.sum()), 2, "time points inside the epoch", "data")
    return activity.isel(time=np.nonzero(inside)[0])


def _check_enough_samples(window: xr.DataArray, n_pcs: int) -> None:
    check_at_least(window.sizes["unit"], n_pcs, f"units for n_pcs = {n_pcs}", "data")
    transitions = window.sizes["condition"] * (window.sizes["time"] - 1)
    check_at_least(transitions, n_pcs + 1, f"state transitions (condition x (time - 1)) for "
                   f"n_pcs = {n_pcs}", "data")


def _check_regression_pair(state: np.ndarray, derivative: np.ndarray) -> tuple[np.ndarray, ...]:
    state = as_matrix(state, "state")
    derivative = as_matrix(derivative, "derivative")
    if derivative.shape != state.shape:
        raise ValueError(
            f"derivative: expected the shape of state {state.shape}, got {derivative.shape}"
        )
    k = state.shape[1]
    check_at_least(state.shape[0], k, f"samples for {k} dimensions", "state")
    if np.linalg.matrix_rank(state) < k:
        raise ValueError(f"state: expected full column rank {k} (independent dimensions)")
    return state, derivative
