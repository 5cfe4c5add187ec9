"""P2 rotational dynamics (§3.15, Fig. 2k-l): jPCA of cycling activity per speed and pooled."""

import numpy as np
import pytest
import xarray as xr

from motorloop.musim.dynamics import JPCA_SCORES, cycling_jpca, soft_normalised

DT = 0.01
SPEEDS = [0.5, 1.0, 1.5, 2.0]
SPLITS = ["train", "interpolated", "train", "extrapolated"]
FAST_HZ, SLOW_HZ = 2.0, 0.7
WINDOWS = [0.15, 0.62]


def _embedded(states: np.ndarray, n_units: int = 10, seed: int = 0) -> xr.DataArray:
    """(condition, time, k) latent states on ``n_units`` orthonormal unit-space directions."""
    rng = np.random.default_rng(seed)
    basis, _ = np.linalg.qr(rng.normal(size=(n_units, states.shape[2])))
    time = np.arange(states.shape[1]) * DT + DT / 2
    return xr.DataArray(states @ basis.T, dims=("condition", "time", "unit"),
                        coords={"condition": np.arange(states.shape[0]),
                                "time": ("time", time, {"units": "s"})})


def rotation(n_conditions: int = 4, n_time: int = 80) -> xr.DataArray:
    """Pure rotations: plane 1 (amplitude 2) at FAST_HZ, plane 2 (amplitude 1) at SLOW_HZ, each
    condition starting at its own phase."""
    t = np.arange(n_time) * DT + DT / 2
    start = 2 * np.pi * np.arange(n_conditions)[:, None] / n_conditions
    fast, slow = start + 2 * np.pi * FAST_HZ * t, 3 * start + 2 * np.pi * SLOW_HZ * t
    return _embedded(np.stack([2 * np.cos(fast), 2 * np.sin(fast), np.cos(slow), np.sin(slow)],
                              axis=-1))


def decay(n_conditions: int = 4, n_time: int = 80) -> xr.DataArray:
    """No rotation: each latent dimension decays towards 0 at its own rate (real eigenvalues)."""
    start = np.random.default_rng(1).normal(size=(n_conditions, 1, 4))
    t = np.arange(n_time)[None, :, None] * DT
    return _embedded(start * np.exp(-t / np.array([0.2, 0.3, 0.45, 0.7])), seed=2)


def _fit(sources, **options):
    settings = {"onset": 0.0, "windows": WINDOWS, "n_pcs": 4, "soft_norm_offset": None,
                "angle_bins": 24}
    return cycling_jpca(sources, SPEEDS, SPLITS, **{**settings, **options})


def test_pure_rotation_fills_the_pc_state_rotates_at_its_frequency_and_at_right_angles():
    table, _ = _fit({"model": rotation()})
    pooled = table[table.fit == "pooled"]
    np.testing.assert_allclose(pooled.pc_variance, 1.0, atol=1e-9)
    np.testing.assert_allclose(pooled.r2_best, 1.0, atol=1e-9)
    # forward differences of a rotation by theta per step: 1 - R2_skew = (1 - cos theta) / 2
    theta = 2 * np.pi * FAST_HZ * DT
    assert (pooled.r2_skew > 1 - (1 - np.cos(theta)) / 2 - 2e-3).all()
    np.testing.assert_allclose(pooled.frequency_hz, FAST_HZ, rtol=1e-2)
    # the forward-difference step of a rotation leads the state by pi/2 + theta/2
    np.testing.assert_allclose(pooled.angle_mean, np.pi / 2 + theta / 2, atol=0.02)
    assert (pooled.mean_cos_to_pi_over_2 > 0.99).all()
    # the fast plane holds amplitude 2 of the 2 + 1 (variance 4 of 5)
    np.testing.assert_allclose(pooled.jpc1_share_of_pcs, 0.8, atol=0.05)


def test_decay_towards_the_origin_gives_angles_near_pi_not_rotation():
    table, _ = _fit({"model": decay()})
    pooled = table[table.fit == "pooled"]
    # PCA centres on the window's mean, not on the fixed point: near pi, not at it
    assert (np.abs(pooled.angle_mean) > 3 * np.pi / 4).all()
    assert (pooled.mean_cos_to_pi_over_2 < 0.3).all()
    assert (pooled.r2_skew < 0.1).all() and (pooled.r2_best > 0.8).all()


def test_one_row_per_source_window_and_fit_with_each_speeds_speed_and_split():
    table, _ = _fit({"model": rotation(), "recorded": decay()})
    assert len(table) == 2 * len(WINDOWS) * (1 + len(SPEEDS))
    assert set(JPCA_SCORES) <= set(table.columns)
    speed_rows = table[(table.source == "recorded") & (table.window_ms == 620)
                       & (table.fit == "speed")]
    assert speed_rows.speed_hz.tolist() == SPEEDS and speed_rows.split.tolist() == SPLITS
    assert speed_rows.condition.tolist() == ["0", "1", "2", "3"]
    pooled = table[table.fit == "pooled"]
    assert pooled.window_ms.tolist() == [150, 620, 150, 620] and pooled.speed_hz.isna().all()
    # a single speed's arc is a pure rotation too
    single = table[(table.source == "model") & (table.fit == "speed")]
    np.testing.assert_allclose(single.pc_variance, 1.0, atol=1e-9)


def test_plot_data_hold_the_pooled_planes_padded_after_each_window_and_angle_densities():
    _, plot = _fit({"model": rotation(), "recorded": decay()})
    assert plot["projection"].dims == ("source", "window_ms", "condition", "time", "plane_axis")
    short = plot["projection"].sel(window_ms=150)
    inside = plot["time"].values <= 0.15
    assert np.isfinite(short.values[:, :, inside]).all()
    assert np.isnan(short.values[:, :, ~inside]).all()
    assert np.isfinite(plot["projection"].sel(window_ms=620)).all()
    widths = np.diff(np.linspace(-np.pi, np.pi, 25))
    np.testing.assert_allclose((plot["angle_density"] * widths).sum("angle_bin"), 1.0)
    peak = plot["angle_bin"][plot["angle_density"].sel(source="model").argmax("angle_bin")]
    assert (np.abs(peak - np.pi / 2) < 2 * np.pi / 24).all()


def test_the_windows_start_at_onset_and_end_inclusively():
    _, plot = _fit({"model": rotation()}, onset=0.1, windows=[0.15])
    # bin centres 0.105 ... 0.245: 15 points
    assert plot["time"].values[0] == pytest.approx(0.105)
    assert plot["time"].values[-1] == pytest.approx(0.245)


def test_soft_normalisation_divides_each_unit_by_its_range_plus_the_offset():
    rates = rotation()
    normalised = soft_normalised(rates, 1.0)
    span = rates.max(("condition", "time")) - rates.min(("condition", "time"))
    xr.testing.assert_allclose(normalised, (rates / (span + 1.0)).transpose(*normalised.dims))
    xr.testing.assert_identical(soft_normalised(rates, None), rates)


def test_a_window_outside_the_data_or_an_odd_pc_count_is_a_value_error():
    # 80 bins of 10 ms: the data cover 0 to 0.8 s
    with pytest.raises(ValueError, match="windows: onset \\+ 0.62 = 0.82 ends after the data"):
        _fit({"model": rotation()}, onset=0.2)
    with pytest.raises(ValueError, match="onset: -0.1 lies before the data"):
        _fit({"model": rotation()}, onset=-0.1)
    with pytest.raises(ValueError, match="n_pcs: expected an even number"):
        _fit({"model": rotation()}, n_pcs=3)
