import numpy as np
import pytest
import xarray as xr

from motorloop.analysis.activity_stats import (
    activity_stats,
    roughness,
    saturated_fraction,
    silent_fraction,
)

STATS = {"silent_relative_sd": 0.01, "saturation_level": 0.9, "saturated_time_fraction": 0.5}


def _sines(frequency_hz, dt=0.01, n_condition=2, n_time=57, n_unit=6):
    # phases evenly spaced over units: at every time the mean over units of cos^2 is 1/2
    # exactly, so the statistics hold for any number of bins, whole periods or not
    t = dt * np.arange(n_time)
    phase = 2 * np.pi * np.arange(n_condition * n_unit).reshape(n_condition, 1, n_unit) / (
        n_condition * n_unit)
    return np.sin(2 * np.pi * frequency_hz * t[None, :, None] + phase)


@pytest.mark.parametrize("frequency_hz", [1.0, 3.3, 11.0])
def test_roughness_of_a_sine_is_two_times_one_minus_cos_of_the_phase_step(frequency_hz):
    expected = 2 * (1 - np.cos(2 * np.pi * frequency_hz * 0.01))

    assert roughness(_sines(frequency_hz)) == pytest.approx(expected, rel=1e-12)


def test_roughness_of_white_noise_is_two():
    noise = np.random.default_rng(0).normal(size=(8, 2000, 50))

    assert roughness(noise) == pytest.approx(2.0, abs=0.01)


def test_roughness_of_a_ramp_is_twelve_over_n_squared_minus_one():
    n = 40
    ramp = np.broadcast_to(np.arange(n, dtype=float)[None, :, None], (3, n, 4))

    assert roughness(ramp) == pytest.approx(12 / (n**2 - 1), rel=1e-12)


def test_roughness_ignores_offset_and_scale():
    x = _sines(2.0)

    assert roughness(5.0 + 0.01 * x) == pytest.approx(roughness(x), rel=1e-9)


def test_roughness_reads_the_time_dim_by_name():
    x = xr.DataArray(_sines(5.0), dims=("condition", "time", "unit"))

    assert roughness(x.transpose("unit", "condition", "time")) == pytest.approx(roughness(x))


@pytest.mark.parametrize("data, message", [(np.zeros((2, 1, 3)), "at least 2 time bins"),
                                           (np.ones((2, 5, 3)), "every value is the same")])
def test_roughness_rejects_undefined_input(data, message):
    with pytest.raises(ValueError, match=message):
        roughness(data)


def test_a_constant_unit_is_silent_and_a_varying_one_is_not():
    x = _sines(2.0, n_unit=4)
    x[..., 0] = 0.3
    x[..., 1] *= 0.005      # below 1 % of the largest sd: silent
    x[..., 2] *= 0.02       # above: not silent

    assert silent_fraction(x, 0.01) == pytest.approx(2 / 4)


def test_saturated_units_spend_the_time_fraction_at_the_bound():
    n_time = 10
    x = np.zeros((1, n_time, 4))
    x[..., 0] = np.tanh(5.0)          # always at the bound
    x[..., 1] = -0.95                 # always at the negative bound
    x[0, :6, 2] = 0.95                # 60 % of the time: saturated at time_fraction 0.5
    x[0, :4, 3] = 0.95                # 40 %: not

    assert saturated_fraction(x, 0.9, 0.5) == pytest.approx(3 / 4)
    assert saturated_fraction(x, 0.9, 0.7) == pytest.approx(2 / 4)


def test_activity_stats_of_a_known_population():
    rng = np.random.default_rng(1)
    a, b = rng.normal(size=(2, 4 * 50))
    a, b = a - a.mean(), b - b.mean()
    b = b - a * (a @ b) / (a @ a)            # orthogonal signals
    b = b * np.linalg.norm(a) / np.linalg.norm(b)   # of equal power
    x = np.zeros((4 * 50, 5))
    x[:, 0], x[:, 1] = 0.3 * a, 0.1 * b      # variances 9 : 1, three silent units
    rates = xr.DataArray(x.reshape(4, 50, 5), dims=("condition", "time", "unit"))

    ds = activity_stats(rates, unit_mean=np.zeros(5), **STATS)

    np.testing.assert_allclose(ds["explained_variance_ratio"].values[:2], [0.9, 0.1],
                               rtol=1e-10)
    assert float(ds["top3_variance"]) == pytest.approx(1.0)
    assert float(ds["silent_fraction"]) == pytest.approx(3 / 5)
    assert float(ds["saturated_fraction"]) == 0.0
    assert float(ds["min"]) == pytest.approx(x.min())
    assert float(ds["dynamic_range"]) == pytest.approx(x.max() - x.min())
    assert float(ds["median_unit_range"]) == 0.0    # three of five units are constant
    assert int(ds["n_units"]) == 5
    assert float(ds["roughness"]) == pytest.approx(roughness(rates))


def test_activity_stats_adds_back_the_unit_mean_for_saturation():
    rates = xr.DataArray(_sines(1.0, n_unit=6) * 0.05, dims=("condition", "time", "unit"))
    offset = np.array([0.95, -0.97, 0.0, 0.0, 0.0, 0.0])

    ds = activity_stats(rates, unit_mean=offset, **STATS)

    assert float(ds["saturated_fraction"]) == pytest.approx(2 / 6)


def test_without_the_unit_mean_saturation_is_undefined():
    ds = activity_stats(xr.DataArray(_sines(1.0), dims=("condition", "time", "unit")), **STATS)

    assert np.isnan(float(ds["saturated_fraction"]))


def test_a_unit_mean_of_the_wrong_length_is_an_error():
    with pytest.raises(ValueError, match="unit_mean: expected one value per unit"):
        activity_stats(_sines(1.0, n_unit=6), unit_mean=np.zeros(4), **STATS)
