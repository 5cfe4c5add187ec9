import numpy as np
import pytest
from scipy.stats import norm

from motorloop.errors import InputError
from motorloop.preprocess.spikes import (
    PreprocessOptions,
    bin_spikes,
    gaussian_smooth,
    keep_units_above,
    mean_centre,
    mean_rates_hz,
    resample_cubic,
    select_reach_count,
    soft_normalise,
    sqrt_transform,
    trial_average,
)


def test_bin_spikes_counts_hand_made_trains_per_bin():
    # unit 0: spikes at 0.005, 0.015, 0.016 s; unit 1: 0.025 s; trial aligned at 0 and at 1 s
    times = np.array([0.005, 0.015, 0.016, 0.025, 1.001, 1.029])
    units = np.array([0, 0, 0, 1, 0, 1])
    counts, centres = bin_spikes(times, units, 2, [0.0, 1.0], 0.0, 0.03, 0.01)
    assert counts.shape == (2, 3, 2)
    np.testing.assert_array_equal(counts[0, :, 0], [1, 2, 0])
    np.testing.assert_array_equal(counts[0, :, 1], [0, 0, 1])
    np.testing.assert_array_equal(counts[1, :, 0], [1, 0, 0])
    np.testing.assert_array_equal(counts[1, :, 1], [0, 0, 1])
    np.testing.assert_allclose(centres, [0.005, 0.015, 0.025])


def test_bin_edges_are_closed_on_the_left():
    counts, _ = bin_spikes([0.01, 0.02], [0, 0], 1, [0.0], 0.0, 0.03, 0.01)
    np.testing.assert_array_equal(counts[0, :, 0], [0, 1, 1])


def test_bin_spikes_rejects_non_positive_bin():
    with pytest.raises(ValueError, match="bin_s must be > 0"):
        bin_spikes([0.1], [0], 1, [0.0], 0.0, 1.0, -0.01)


def test_sqrt_transform_rejects_negative_values():
    np.testing.assert_allclose(sqrt_transform([0.0, 4.0, 9.0]), [0.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="non-negative"):
        sqrt_transform([-1.0])


def test_gaussian_kernel_has_unit_area_and_the_requested_sigma():
    bin_s, sigma_s = 0.01, 0.05
    impulse = np.zeros((1, 201, 1))
    impulse[0, 100, 0] = 1.0
    response = gaussian_smooth(impulse, sigma_s, bin_s, axis=1)[0, :, 0]
    assert response.sum() == pytest.approx(1.0, abs=1e-9)
    lags = (np.arange(201) - 100) * bin_s
    assert np.sqrt(np.sum(response * lags**2)) == pytest.approx(sigma_s, rel=1e-3)
    expected = norm.pdf(lags, scale=sigma_s) * bin_s
    np.testing.assert_allclose(response, expected / expected.sum(), atol=1e-3)


def test_gaussian_smoothing_keeps_a_constant():
    x = np.full((2, 50, 3), 7.0)
    np.testing.assert_allclose(gaussian_smooth(x, 0.05, 0.03, axis=1), 7.0)


def test_one_hz_rule_keeps_units_at_or_above_threshold():
    # 100 s recording: unit 0 has 99 spikes (0.99 Hz), unit 1 100 (1 Hz), unit 2 none
    units = np.r_[np.zeros(99, int), np.ones(100, int)]
    rates = mean_rates_hz(units, 3, 100.0)
    np.testing.assert_allclose(rates, [0.99, 1.0, 0.0])
    np.testing.assert_array_equal(keep_units_above(rates, 1.0), [False, True, False])


def test_trial_average_groups_by_label():
    x = np.arange(12, dtype=float).reshape(4, 3, 1)
    conditions, avg, counts = trial_average(x, ["b", "a", "b", "a"])
    assert list(conditions) == ["a", "b"]
    np.testing.assert_allclose(avg[0, :, 0], (x[1, :, 0] + x[3, :, 0]) / 2)
    np.testing.assert_array_equal(counts, [2, 2])


def test_cubic_spline_resampling_is_exact_for_a_cubic():
    t = np.linspace(-0.5, 0.5, 34)
    t_new = np.linspace(-0.45, 0.45, 91)
    cubic = lambda s: 2 * s**3 - s**2 + 0.5 * s + 1  # noqa: E731
    x = cubic(t)[None, :, None]
    np.testing.assert_allclose(resample_cubic(x, t, t_new, axis=1)[0, :, 0], cubic(t_new),
                               atol=1e-2)
    with pytest.raises(ValueError, match="extrapolate"):
        resample_cubic(x, t, np.array([0.6]), axis=1)


def test_soft_normalisation_divides_by_range_plus_5hz():
    x = np.zeros((2, 3, 2))
    x[..., 0] = [[0, 10, 20], [5, 5, 5]]  # range 20
    x[..., 1] = 1.0  # range 0
    out = soft_normalise(x, 5.0)
    np.testing.assert_allclose(out[..., 0], x[..., 0] / 25.0)
    np.testing.assert_allclose(out[..., 1], 1.0 / 5.0)


def test_mean_centre_gives_zero_mean_per_unit():
    x = np.random.default_rng(0).normal(3.0, 1.0, (4, 5, 6))
    np.testing.assert_allclose(mean_centre(x).reshape(-1, 6).mean(axis=0), 0.0, atol=1e-12)


def test_rtt_selection_keeps_exactly_four_reaches():
    np.testing.assert_array_equal(select_reach_count([3, 4, 5, 4], 4), [False, True, False, True])


def test_negative_bin_size_in_config_is_an_input_error_naming_the_key():
    with pytest.raises(InputError, match="preprocess.bin_ms: must be > 0"):
        PreprocessOptions(bin_ms=-30, align_event="move_onset_time",
                          condition_column="trial_type", window_ms=(-500, 500))


def test_a_trial_mask_keeps_the_sessions_units_and_averages_only_its_trials(co_nwb, config):
    from motorloop.cross_paradigm.scores import trial_halves
    from motorloop.io.nwb import read_nwb_session
    from motorloop.preprocess.spikes import PreprocessOptions, preprocess_session, usable_trials

    options = PreprocessOptions.from_config(config["preprocess"]["co"])
    session = read_nwb_session(co_nwb)
    usable = usable_trials(session, options, "co")
    whole = preprocess_session(session, options)
    np.testing.assert_array_equal(preprocess_session(session, options, trials=usable)["rates"],
                                  whole["rates"])
    first, _ = trial_halves(session[options.condition_column].values[usable])
    half = np.zeros_like(usable)
    half[np.flatnonzero(usable)[first]] = True
    out = preprocess_session(session, options, trials=half)
    np.testing.assert_array_equal(out["unit"], whole["unit"])
    assert int(out["n_trials"].sum()) == int(half.sum()) < int(whole["n_trials"].sum())
    assert not np.allclose(out["rates"], whole["rates"])
