"""Binning and smoothing on real MC_Maze spike trains (shared/data, skipped when absent)."""

import numpy as np
import pandas as pd
import pytest

from motorloop.preprocess.spikes import bin_spikes, gaussian_smooth
from tests.conftest import ROOT

TRIALS = ROOT.parent / "shared" / "data" / "mc_maze_trials"


@pytest.fixture(scope="module", params=["trial_748_data.csv", "trial_1356_data.csv"])
def real_trial(request):
    path = TRIALS / request.param
    if not path.is_file():
        pytest.skip(f"{path} not available")
    return pd.read_csv(path)


def test_binned_counts_of_real_spike_trains_match_the_1ms_indicators(real_trial):
    units = [c for c in real_trial.columns if c.startswith("unit_")]
    indicators = real_trial[units].to_numpy()
    t0 = real_trial["timestamp"].iloc[0]
    rows, cols = np.nonzero(indicators)
    # a spike flagged in the 1 ms sample starting at t lies inside [t, t + 1 ms)
    spike_time = real_trial["timestamp"].to_numpy()[rows] - t0 + 0.0005
    n_bins = indicators.shape[0] // 30
    counts, _ = bin_spikes(spike_time, cols, len(units), [0.0], 0.0, n_bins * 0.03, 0.03)
    expected = indicators[: n_bins * 30].reshape(n_bins, 30, len(units)).sum(axis=1)
    np.testing.assert_array_equal(counts[0], expected)
    assert counts.sum() == expected.sum() > 1000


def test_smoothing_real_rates_preserves_the_spike_count(real_trial):
    units = [c for c in real_trial.columns if c.startswith("unit_")]
    x = real_trial[units].to_numpy(dtype=float)[None]
    # pad with zeros so no mass leaves the window, then the kernel must keep the total
    padded = np.pad(x, ((0, 0), (300, 300), (0, 0)))
    smoothed = gaussian_smooth(padded, 0.05, 0.001, axis=1)
    np.testing.assert_allclose(smoothed.sum(axis=1), padded.sum(axis=1), rtol=1e-9)
