"""SPM canonical HRF (spm_hrf, 6/16/1/1/6/0/32) and the P3 lift-bin selection."""

import numpy as np
import pytest
from scipy import stats

from motorloop.analysis import hrf


def _reference_hrf(tr, p=(6, 16, 1, 1, 6, 0, 32)):
    """SPM's published formula evaluated directly in seconds with scipy's gamma density.

    spm_Gpdf(u, p1/p3, dt/p3) on the grid u = t/dt is dt times the gamma density of shape p1/p3
    and scale p3 seconds at t; the common factor dt cancels in the normalisation.
    """
    t = np.arange(int(np.floor(p[6] / tr)) + 1) * tr - p[5]
    response = stats.gamma.pdf(t, p[0] / p[2], scale=p[2])
    undershoot = stats.gamma.pdf(t, p[1] / p[3], scale=p[3])
    h = response - undershoot / p[4]
    return h / h.sum()


@pytest.mark.parametrize("tr", [1.0, 0.4, 2.0, 0.72])
def test_spm_hrf_equals_reference_sample_for_sample(tr):
    expected = _reference_hrf(tr)
    got = hrf.spm_hrf(tr)
    assert got.shape == expected.shape
    np.testing.assert_allclose(got, expected, rtol=1e-10, atol=1e-15)


def test_spm_hrf_at_400ms_has_81_samples_over_32s():
    assert hrf.spm_hrf(0.4).size == 81


def test_spm_hrf_sums_to_one():
    assert hrf.spm_hrf(0.4).sum() == pytest.approx(1.0, abs=1e-14)


def test_spm_hrf_starts_at_zero():
    assert hrf.spm_hrf(1.0)[0] == 0.0


def test_spm_hrf_peaks_near_five_seconds():
    h = hrf.spm_hrf(0.1)
    assert np.argmax(h) * 0.1 == pytest.approx(5.0, abs=0.2)
    assert np.argmax(hrf.spm_hrf(1.0)) == 5


def test_spm_hrf_has_undershoot_after_the_peak():
    h = hrf.spm_hrf(1.0)
    assert h[10:25].min() < 0
    assert np.argmin(h) in range(13, 18)


def test_spm_hrf_partial_parameters_override_defaults_like_spm():
    np.testing.assert_allclose(
        hrf.spm_hrf(1.0, (5.0,)),
        _reference_hrf(1.0, (5, 16, 1, 1, 6, 0, 32)),
        rtol=1e-10,
        atol=1e-15,
    )


def test_spm_hrf_onset_parameter_delays_the_response():
    h = hrf.spm_hrf(1.0, (6, 16, 1, 1, 6, 2, 32))
    np.testing.assert_allclose(
        h, _reference_hrf(1.0, (6, 16, 1, 1, 6, 2, 32)), rtol=1e-10, atol=1e-15
    )
    assert np.all(h[:3] == 0) and np.argmax(h) == 7


def test_spm_hrf_rejects_nonpositive_tr():
    with pytest.raises(ValueError, match="tr must be a positive finite"):
        hrf.spm_hrf(0.0)


def test_spm_hrf_rejects_nan_tr():
    with pytest.raises(ValueError, match="tr must be a positive finite"):
        hrf.spm_hrf(np.nan)


def test_spm_hrf_rejects_nan_params():
    with pytest.raises(ValueError, match="params: contains NaN"):
        hrf.spm_hrf(1.0, (6, np.nan))


def test_spm_hrf_rejects_too_many_params():
    with pytest.raises(ValueError, match="expected 1 to 7 HRF parameters"):
        hrf.spm_hrf(1.0, tuple(range(1, 9)))


def test_spm_hrf_rejects_fractional_microtime():
    with pytest.raises(ValueError, match="microtime must be a positive integer"):
        hrf.spm_hrf(1.0, microtime=2.5)


def test_lift_bins_of_the_paper_design_are_15_and_16():
    np.testing.assert_array_equal(hrf.select_lift_bins(), [15, 16])


def test_lift_response_peaks_inside_the_selected_bins():
    responses = hrf.fir_bin_responses()
    assert responses.attrs["lift_peak_bin"] in hrf.select_lift_bins()


def test_lift_posterior_is_zero_before_lift_and_rises_after():
    p = hrf.fir_bin_responses()["p_lift"].values
    assert np.all(p[:4] == 0)
    assert np.all(np.diff(p[4:]) > 0)


def test_responses_are_the_hrf_shifted_to_each_event():
    ds = hrf.fir_bin_responses()
    h = hrf.spm_hrf(0.4)
    np.testing.assert_allclose(ds["hrf_pre_lift"].values, h[:17])
    np.testing.assert_allclose(ds["hrf_lift"].values, np.concatenate([np.zeros(3), h[:14]]))
    np.testing.assert_allclose(ds["time"].values, np.arange(17) * 0.4)


def test_lower_threshold_selects_more_bins():
    np.testing.assert_array_equal(hrf.select_lift_bins(threshold=0.45), [13, 14, 15, 16])


def test_later_lift_onset_leaves_no_lift_dominated_bin_in_window():
    assert hrf.select_lift_bins(hrf.fir_bin_responses(lift_onset_bin=10)).size == 0


def test_lift_bins_reject_lift_before_pre_lift_event():
    with pytest.raises(ValueError, match="pre_lift_onset_bin < lift_onset_bin"):
        hrf.fir_bin_responses(pre_lift_onset_bin=3, lift_onset_bin=3)


def test_lift_bins_reject_fractional_bins():
    with pytest.raises(ValueError, match="lift_onset_bin must be an integer"):
        hrf.fir_bin_responses(lift_onset_bin=2.5)


def test_lift_bins_reject_a_dataset_without_posterior():
    with pytest.raises(ValueError, match="expected a Dataset from fir_bin_responses"):
        hrf.select_lift_bins(hrf.fir_bin_responses().drop_vars("p_lift"))


def test_lift_bins_reject_threshold_outside_unit_interval():
    with pytest.raises(ValueError, match=r"threshold must lie in \[0, 1\)"):
        hrf.select_lift_bins(threshold=1.0)


def test_lift_bins_reject_nan_bin_width():
    with pytest.raises(ValueError, match="bin_width_s must be a positive finite"):
        hrf.fir_bin_responses(bin_width_s=np.nan)
