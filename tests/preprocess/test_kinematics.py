"""Lift kinematics: zero-phase 5 Hz low-pass, lift onset, roll state and error flag."""

import numpy as np
import pytest

from motorloop.preprocess import kinematics as km

FS = 150.0


def _sine(freq_hz, seconds=4.0):
    t = np.arange(int(seconds * FS)) / FS
    return np.sin(2 * np.pi * freq_hz * t)


def _smooth_trial(onset=150, peak_offset=20, peak_deg=8.0, n=600):
    """Height crossing 1 mm between samples onset - 1 and onset; a roll bump at a known sample.

    Both traces vary slowly (well below 5 Hz), so the filter leaves them nearly unchanged.
    """
    i = np.arange(n, dtype=float)
    # 1 mm is crossed half-way between samples onset - 1 and onset, with 0.05 mm/sample slope there.
    height = 1.0 + 50.0 * np.tanh((i - (onset - 0.5)) / 1000.0)
    height = np.clip(height, 0.0, None)
    roll = -peak_deg * np.exp(-0.5 * ((i - (onset + peak_offset)) / 40.0) ** 2)
    return height, roll


def test_lowpass_attenuates_20hz_sine():
    filtered = km.lowpass(_sine(20.0))
    middle = slice(100, -100)
    assert np.max(np.abs(filtered[middle])) < 1e-3


def test_lowpass_passes_1hz_sine():
    x = _sine(1.0)
    middle = slice(100, -100)
    np.testing.assert_allclose(km.lowpass(x)[middle], x[middle], atol=1e-3)


def test_lowpass_is_zero_phase():
    x = _sine(2.0)
    filtered = km.lowpass(x)
    lag = np.argmax(np.correlate(filtered[150:-150], x[150:-150], mode="full")) - (x.size - 301)
    assert lag == 0


def test_lowpass_matches_scipy_sosfiltfilt():
    from scipy import signal

    x = np.random.default_rng(0).normal(size=300)
    sos = signal.butter(4, 5.0, fs=FS, output="sos")
    np.testing.assert_allclose(km.lowpass(x), signal.sosfiltfilt(sos, x))


def test_lowpass_too_short_trace_names_the_trace():
    with pytest.raises(ValueError, match=r"run1/trial3/height_mm: 15 samples is too short"):
        km.lowpass(np.zeros(15), name="run1/trial3/height_mm")


def test_lowpass_rejects_nan():
    x = _sine(1.0)
    x[10] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        km.lowpass(x)


def test_lowpass_rejects_2d():
    with pytest.raises(ValueError, match="1-D"):
        km.lowpass(np.zeros((2, 100)))


def test_lowpass_rejects_cutoff_above_nyquist():
    with pytest.raises(ValueError, match="Nyquist"):
        km.lowpass(_sine(1.0), cutoff_hz=80.0)


def test_lift_onset_is_first_sample_of_first_long_run():
    h = np.zeros(100)
    h[10:25] = 2.0  # 15 samples: too short to count
    h[40:70] = 1.0  # exactly at threshold, 30 samples
    assert km.lift_onset(h) == 40


def test_lift_onset_accepts_run_of_exactly_min_samples():
    h = np.zeros(60)
    h[30:50] = 1.5
    assert km.lift_onset(h, min_samples=20) == 30


def test_lift_onset_rejects_run_one_short():
    h = np.zeros(60)
    h[30:49] = 1.5
    assert km.lift_onset(h, min_samples=20) is None


def test_lift_onset_none_when_never_lifted():
    assert km.lift_onset(np.full(100, 0.5)) is None


def test_lift_onset_thresholds_are_parameters():
    h = np.zeros(60)
    h[10:20] = 3.0
    h[30:60] = 1.5
    assert km.lift_onset(h, threshold_mm=2.0, min_samples=5) == 10


def test_lift_onset_rejects_fewer_samples_than_run():
    with pytest.raises(ValueError, match="fewer than min_samples"):
        km.lift_onset(np.ones(10))


def test_lift_onset_rejects_nan():
    with pytest.raises(ValueError, match="NaN"):
        km.lift_onset(np.array([0.0, np.nan] + [2.0] * 30))


def test_peak_roll_counts_onset_and_37_samples_after_at_150hz():
    roll = np.zeros(200)
    roll[50 + 37] = -7.0  # 246.7 ms after onset: inside
    roll[50 + 38] = 20.0  # 253.3 ms: outside
    roll[49] = 30.0  # before onset: outside
    assert km.peak_roll(roll, 50) == (87, 7.0)


def test_peak_roll_rejects_window_past_trace_end():
    with pytest.raises(ValueError, match="roll_deg: trace ends 19 samples after lift onset"):
        km.peak_roll(np.zeros(70), 50)


def test_peak_roll_rejects_onset_outside_trace():
    with pytest.raises(ValueError, match="not a sample index"):
        km.peak_roll(np.zeros(70), 80)


def test_lift_state_finds_known_onset_and_peak_after_filtering():
    height, roll = _smooth_trial(onset=150, peak_offset=20, peak_deg=8.0)
    result = km.lift_state(height, roll)
    assert result.onset == 150
    assert result.peak_sample == 170
    assert result.state_deg == pytest.approx(8.0, abs=1e-3)
    assert result.error is True


def test_lift_state_small_roll_is_not_an_error():
    height, roll = _smooth_trial(peak_deg=4.0)
    assert km.lift_state(height, roll).error is False


def test_lift_state_error_threshold_is_strict_and_a_parameter():
    height, roll = _smooth_trial(peak_deg=4.0)
    state = km.lift_state(height, roll).state_deg
    at_state = km.LiftCriteria(error_deg=state)
    below_state = km.LiftCriteria(error_deg=state - 0.01)
    assert km.lift_state(height, roll, at_state).error is False
    assert km.lift_state(height, roll, below_state).error is True


def test_lift_state_without_lift_reports_none():
    result = km.lift_state(np.zeros(300), np.zeros(300))
    assert (
        result.onset is None
        and result.peak_sample is None
        and np.isnan(result.state_deg)
        and result.error is False
    )


def test_lift_state_rejects_unequal_lengths():
    with pytest.raises(ValueError, match="height_mm has 300 samples but roll_deg has 200"):
        km.lift_state(np.zeros(300), np.zeros(200))


def test_lift_states_counts_trials_without_lift():
    height, roll = _smooth_trial()
    ds = km.lift_states([height, np.zeros(400)], [roll, np.zeros(400)], trial=["a", "b"])
    assert ds.attrs["n_no_lift"] == 1
    assert ds["onset_sample"].sel(trial="a").item() == 150
    assert ds["onset_sample"].sel(trial="b").item() == -1
    assert not ds["lifted"].sel(trial="b").item()
    assert ds["onset_time"].sel(trial="a").item() == pytest.approx(1.0)


def test_lift_states_records_criteria_in_attrs():
    height, roll = _smooth_trial()
    ds = km.lift_states([height], [roll], criteria=km.LiftCriteria(window_s=0.2))
    assert ds.attrs["window_s"] == 0.2 and ds.attrs["min_samples"] == 20


def test_lift_states_too_short_trace_names_the_trial():
    with pytest.raises(ValueError, match="trial 7/height_mm: 10 samples"):
        km.lift_states([np.zeros(10)], [np.zeros(10)], trial=[7])
