"""P2 Fig. 2m: stacked elliptical trajectories recovered from constructed circles."""

import numpy as np
import pytest
import xarray as xr

from motorloop.analysis.ellipses import cycle_average, stacked_ellipses

DT = 0.01
# whole numbers of 10 ms samples per cycle: every phase bin averages evenly spaced phases
SPEEDS = np.array([0.5, 1.0, 1.25, 2.5])
RADII = np.array([1.0, 1.2, 1.4, 1.6])
STACK = 3.0  # offset along the speed direction per Hz


def circles(noise: float = 0.0, seed: int = 0, n_units: int = 12, duration: float = 2.0):
    """Each speed a circle of its radius in the plane (u1, u2), its centre STACK * speed along
    u3, all in ``n_units`` units by a random orthonormal map; 10 ms bin centres from onset 0."""
    rng = np.random.default_rng(seed)
    basis, _ = np.linalg.qr(rng.normal(size=(n_units, 3)))
    t = np.arange(round(duration / DT)) * DT + DT / 2
    phase = 2 * np.pi * SPEEDS[:, None] * t
    latent = np.stack([RADII[:, None] * np.cos(phase), RADII[:, None] * np.sin(phase),
                       np.broadcast_to(STACK * SPEEDS[:, None], phase.shape)], axis=-1)
    values = latent @ basis.T + 0.4 + noise * rng.normal(size=(*phase.shape, n_units))
    rates = xr.DataArray(values, dims=("condition", "time", "unit"),
                         coords={"time": ("time", t, {"units": "s"})})
    return rates, basis


def test_cycle_average_keeps_complete_cycles_only():
    rates, _ = circles()
    averaged = cycle_average(rates, SPEEDS, onset=0.0, n_bins=20)
    # 2 s: 1 cycle at 0.5 Hz, 2 at 1 Hz, 2 at 1.25 Hz (2.5), 5 at 2.5 Hz
    assert averaged["n_cycles"].values.tolist() == [1, 2, 2, 5]
    assert averaged["cycle_mean"].dims == ("condition", "phase", "unit")
    np.testing.assert_allclose(averaged["phase"], (np.arange(20) + 0.5) / 20)


def test_cycle_average_of_a_phase_locked_unit_is_its_bin_mean():
    t = np.arange(200) * DT + DT / 2
    rates = xr.DataArray(np.cos(2 * np.pi * 1.0 * t)[None, :, None], dims=("condition", "time",
                                                                          "unit"),
                         coords={"time": t})
    averaged = cycle_average(rates, [1.0], n_bins=10)["cycle_mean"].values[0, :, 0]
    # 10 samples per bin at phases (j + 0.05) / 100: the bin mean of cos is its centre's cos
    # times sin(pi/10) / (10 sin(pi/100))
    centres = (np.arange(10) + 0.5) / 10
    shrink = np.sin(np.pi / 10) / (10 * np.sin(np.pi / 100))
    np.testing.assert_allclose(averaged, shrink * np.cos(2 * np.pi * centres), atol=1e-12)


def test_circles_stacked_along_speed_give_back_their_plane_axis_radii_and_centres():
    rates, basis = circles()
    result = stacked_ellipses(rates, SPEEDS, onset=0.0, n_bins=20)
    u1, u2, u3 = basis.T
    assert abs(result["speed_axis"].values @ u3) == pytest.approx(1.0, abs=1e-9)
    assert result["speed_axis"].values @ u3 > 0  # oriented towards faster speeds
    # the plane spans (u1, u2): all its principal cosines are 1
    cosines = np.linalg.svd(result["plane_basis"].values @ np.column_stack([u1, u2]),
                            compute_uv=False)
    np.testing.assert_allclose(cosines, 1.0, atol=1e-9)
    assert float(result["speed_r2"]) == pytest.approx(1.0, abs=1e-12)
    assert float(result["plane_variance"]) == pytest.approx(1.0, abs=1e-12)
    # bin averaging shrinks a circle by sinc(pi / n_bins) (about 0.4 % for 20 bins)
    np.testing.assert_allclose(result["radius"], RADII, rtol=1e-2)
    np.testing.assert_allclose(result["centre"], STACK * (SPEEDS - SPEEDS.mean()), atol=1e-9)
    plane = result["projection"].sel(ellipse_axis=["plane_x", "plane_y"])
    np.testing.assert_allclose(np.hypot(*plane.transpose("ellipse_axis", ...).values).mean(1),
                               RADII, rtol=1e-2)


def test_noisy_circles_still_stack_along_speed():
    rates, basis = circles(noise=0.3)
    result = stacked_ellipses(rates, SPEEDS, onset=0.0, n_bins=20)
    assert abs(result["speed_axis"].values @ basis[:, 2]) > 0.95
    assert float(result["speed_r2"]) > 0.9
    assert np.all(np.diff(result["centre"].values) > 0)


def test_activity_without_a_speed_trend_has_little_speed_r2():
    rates, _ = circles()
    # the same centre for every speed but one: the centres do not follow speed linearly
    shifted = rates.copy()
    shifted[1] += 5.0 * np.random.default_rng(3).normal(size=rates.sizes["unit"])
    result = stacked_ellipses(shifted, SPEEDS, onset=0.0, n_bins=20)
    assert float(result["speed_r2"]) < 0.5


@pytest.mark.parametrize("speeds, bins, message", [
    (SPEEDS / 10, 20, "covers less than one cycle"),
    (SPEEDS, 300, "phase bins without samples"),  # 2.5 Hz: 200 samples in 5 cycles
    (SPEEDS[:3], 20, "one speed per condition"),
    (np.full(4, 1.0), 20, "at least 2 distinct speeds"),
])
def test_impossible_settings_are_value_errors(speeds, bins, message):
    rates, _ = circles()
    with pytest.raises(ValueError, match=message):
        stacked_ellipses(rates, speeds, onset=0.0, n_bins=bins)
