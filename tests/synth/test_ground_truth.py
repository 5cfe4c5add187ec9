"""The built-in generator's ground truth is recoverable from the preprocessed data."""

import numpy as np
import pytest

from motorloop.io.nwb import read_nwb_session
from motorloop.preprocess.spikes import PreprocessOptions, preprocess_session


@pytest.fixture(scope="module")
def co_rates(co_nwb, config):
    options = PreprocessOptions.from_config(config["preprocess"]["co"])
    return preprocess_session(read_nwb_session(co_nwb), options)


def test_preprocessing_finds_the_generated_conditions(co_rates, co_session):
    assert co_rates.sizes["condition"] == co_session.truth["n_conditions"] == 8
    assert co_rates["n_trials"].sum() == len(co_session.trials)


def test_the_one_hz_rule_drops_exactly_the_generated_silent_units(co_rates, co_session):
    assert co_rates.attrs["n_units_dropped"] == co_session.truth["n_low_rate_units"] > 0


def test_output_is_mean_centred_on_a_10ms_grid(co_rates):
    x = co_rates["rates"].values.reshape(-1, co_rates.sizes["unit"])
    np.testing.assert_allclose(x.mean(axis=0), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.diff(co_rates["time"].values), 0.01)
    assert co_rates["time"].values[0] == pytest.approx(-0.495)
    assert co_rates.sizes["time"] == 100


def test_top_pcs_rotate_at_the_generated_frequency(co_rates, co_session):
    # Linear dynamics fitted by least squares in the top-2 PC plane during the rotation epoch
    # must have complex eigenvalues at the slow plane's frequency (1.5 Hz).
    x = co_rates["rates"]
    window = x.sel(time=slice(-0.05, 0.35)).values
    flat = window.reshape(-1, window.shape[-1])
    _, _, vt = np.linalg.svd(flat - flat.mean(0), full_matrices=False)
    z = (window - flat.mean(0)) @ vt[:4].T
    dt = 0.01
    dz = np.diff(z, axis=1) / dt
    zc = (z[:, 1:] + z[:, :-1]) / 2
    m, *_ = np.linalg.lstsq(zc.reshape(-1, 4), dz.reshape(-1, 4), rcond=None)
    freqs = np.sort(np.abs(np.linalg.eigvals(m.T).imag) / (2 * np.pi))
    slow = co_session.truth["rotation_hz"][0]
    assert np.min(np.abs(freqs - slow)) < 0.35 * slow


def test_the_same_seed_gives_the_same_session(config):
    from motorloop.synth.sessions import simulate_session
    from tests.conftest import task_params

    a = simulate_session("x", "dr", "C", 20, 15, task_params(config, "dr"), seed=3)
    b = simulate_session("x", "dr", "C", 20, 15, task_params(config, "dr"), seed=3)
    for sa, sb in zip(a.spike_times, b.spike_times):
        np.testing.assert_array_equal(sa, sb)
    assert a.trials.drop(columns="target_pos").equals(b.trials.drop(columns="target_pos"))


@pytest.mark.parametrize("task", ["rtt", "dr", "cycling"])
def test_every_task_preprocesses_with_its_config(task, config, tmp_path):
    from motorloop.synth.nwb import write_session_nwb
    from motorloop.synth.sessions import simulate_session
    from tests.conftest import task_params

    session = simulate_session(f"s_{task}", task, "X", 40, 20, task_params(config, task), seed=5)
    path = write_session_nwb(session, tmp_path / f"{task}.nwb", seed=5)
    out = preprocess_session(read_nwb_session(path),
                             PreprocessOptions.from_config(config["preprocess"][task]))
    assert out["rates"].dims == ("condition", "time", "unit")
    assert np.isfinite(out["rates"].values).all()
    if task == "rtt":
        n_four = int((session.trials["target_pos"].map(len) == 4).sum())
        assert out.sizes["condition"] == n_four
    if task == "cycling":
        assert out.sizes["condition"] == len(config["synth"]["layouts"]["cycling"]["speeds_hz"])
        assert "emg" in out


def test_spike_times_are_sorted_across_trial_boundaries(config):
    # at 2 kHz every 1 ms bin holds spikes, so a trial whose last bin reached past its stop
    # time would interleave its spikes with the next trial's
    from motorloop.synth.sessions import simulate_session
    from tests.conftest import task_params

    params = task_params(config, "co")
    params["population"] = dict(params["population"], median_rate_hz=2000.0, rate_log_sd=0.0)
    session = simulate_session("x", "co", "M", 30, 3, params, seed=11)
    for times in session.spike_times:
        assert np.all(np.diff(times) >= 0)


@pytest.fixture(scope="module")
def state_model():
    """The state model calibrated to the paper's distance Weibulls (§3.1)."""
    from motorloop.synth.lift import calibrate_state_model

    return calibrate_state_model((1.062, 2.047), (1.504, 4.947), floor_deg=1.0, seed=0)


def test_calibrated_states_have_distances_with_the_target_weibulls(state_model):
    from motorloop.analysis.weibull import fit_weibull
    from motorloop.synth.lift import calibrate_state_model

    model = state_model
    rng = np.random.default_rng(1)  # fresh draws: independent pairs, as many as in a pipeline run

    def prepost(n):
        return model.floor_deg + rng.gamma(model.prepost_shape, model.prepost_scale, n)

    rot = model.floor_deg + rng.gamma(model.rot_shape, model.rot_scale, 50_000)
    ideal = fit_weibull(np.abs(prepost(50_000) - prepost(50_000)))
    error = fit_weibull(np.abs(prepost(50_000) - rot))
    np.testing.assert_allclose([ideal.shape, ideal.scale], [1.062, 2.047], rtol=0.03)
    np.testing.assert_allclose([error.shape, error.scale], [1.504, 4.947], rtol=0.03)
    assert calibrate_state_model((1.062, 2.047), (1.504, 4.947), seed=0) == model  # seeded


def test_subject_state_scales_have_the_given_log_spread_and_geometric_mean_one():
    from scipy import stats

    from motorloop.synth.lift import subject_state_scales

    scales = subject_state_scales(16, 0.3, 0.5, seed=0)
    assert scales.shape == (2, 16)
    z = stats.norm.ppf((np.arange(16) + 0.5) / 16)
    for row, sd in ((0, 0.3), (1, 0.5)):
        np.testing.assert_allclose(np.sort(np.log(scales[row])), sd * z, atol=1e-12)
    assert not np.array_equal(np.argsort(scales[0]), np.argsort(scales[1]))  # own orders
    np.testing.assert_array_equal(subject_state_scales(16, 0.0, 0.0, seed=0), 1.0)
    np.testing.assert_array_equal(subject_state_scales(16, 0.3, 0.5, seed=0), scales)  # seeded
    with pytest.raises(ValueError, match="prepost_scale_sd"):
        subject_state_scales(16, -0.1, 0.0, seed=0)


def _subject_states(model, scales, n_prepost, n_rot, rng):
    """Each subject's pre/post and rotation states under ``model`` and its ``scales``."""
    prepost = model.floor_deg + scales[0][:, None] * rng.gamma(
        model.prepost_shape, model.prepost_scale, (scales.shape[1], n_prepost))
    rot = model.floor_deg + scales[1][:, None] * rng.gamma(
        model.rot_shape, model.rot_scale, (scales.shape[1], n_rot))
    return prepost, rot


@pytest.fixture(scope="module")
def differing_subjects():
    """16 subjects' state scales (sd 0.3 of their logs, the recovery profile's) and the state
    model calibrated with them to the paper's distance Weibulls."""
    from motorloop.synth.lift import calibrate_state_model, subject_state_scales

    scales = subject_state_scales(16, 0.3, 0.3, seed=0)
    return scales, calibrate_state_model((1.062, 2.047), (1.504, 4.947), 1.0, scales, seed=0)


def test_calibrated_states_of_differing_subjects_pool_to_the_target_weibulls(differing_subjects):
    from motorloop.analysis.weibull import fit_weibull

    scales, model = differing_subjects
    rng = np.random.default_rng(1)
    a, b = _subject_states(model, scales, 3000, 0, rng)[0], _subject_states(
        model, scales, 3000, 0, rng)[0]
    prepost, rot = _subject_states(model, scales, 3000, 3000, rng)
    ideal, error = fit_weibull(np.abs(a - b).ravel()), fit_weibull(np.abs(prepost - rot).ravel())
    np.testing.assert_allclose([ideal.shape, ideal.scale], [1.062, 2.047], rtol=0.03)
    np.testing.assert_allclose([error.shape, error.scale], [1.504, 4.947], rtol=0.03)
    # the spread is real: the subjects' own ideal distances differ in scale as their factors
    own = [fit_weibull(np.abs(a[i] - b[i])).scale for i in range(16)]
    assert np.corrcoef(np.log(own), np.log(scales[0]))[0, 1] > 0.95


def test_a_spread_too_wide_for_the_target_weibull_stops_the_calibration():
    # the pooled distances of subjects this differently scaled are more spread than any gamma
    # states make them
    from motorloop.synth.lift import calibrate_state_model, subject_state_scales

    with pytest.raises(ValueError, match="weibull_ideal: no gamma states reach"):
        calibrate_state_model((1.062, 2.047), (1.504, 4.947), 1.0,
                              subject_state_scales(16, 0.8, 0.0, seed=0), n_samples=2000)


def test_differing_subjects_make_the_three_errors_less_collinear(differing_subjects):
    # why the recovery profile spreads the subjects' scales: with one distribution for all, the
    # 16 subjects' TDM, CVaR and DTDM errors differ by sampling noise only and no deviation has
    # the paper's three R² (rho' C^-1 rho > 1); with the spread the errors share a factor, the
    # bound falls to about 1 and about half the designs admit them (the profile's: 0.59)
    from motorloop.analysis.weibull import (cvar_error, dtdm_error, fit_weibull,
                                            pairwise_distances, tdm_error)
    from motorloop.synth.lift import calibrate_state_model

    rho = np.sqrt([0.44, 0.46, 0.55])

    def explained(scales, model, n_designs=3):
        rng = np.random.default_rng(7)
        out = []
        for _ in range(n_designs):
            prepost, rot = _subject_states(model, scales, 194, 11, rng)
            e = []
            for x, y in zip(prepost, rot):
                wi, we = fit_weibull(pairwise_distances(x)), fit_weibull(pairwise_distances(x, y))
                e.append([tdm_error(wi, we), cvar_error(wi, we, 0.1), dtdm_error(wi, we)])
            z = (np.array(e) - np.mean(e, axis=0)) / np.std(e, axis=0, ddof=1)
            out.append(rho @ np.linalg.solve(z.T @ z / 15, rho))
        return np.array(out)

    alike = explained(np.ones((2, 16)),
                      calibrate_state_model((1.062, 2.047), (1.504, 4.947), 1.0, seed=0))
    differing = explained(*differing_subjects)
    assert np.all(alike > 1.0), alike
    assert np.median(differing) < 0.6 * np.median(alike), (alike, differing)
    assert np.any(differing < 1.0), differing


def test_the_measured_gain_makes_the_measured_state_the_drawn_one():
    from motorloop.preprocess.kinematics import LiftCriteria, lift_state
    from motorloop.synth.lift import lift_trace, measured_gain

    params = {"trial_duration_s": 3.0, "rate_hz": 150.0, "lift_height_mm": 50.0}
    for onset in (0.8, 1.07):
        peak = 4.0 / measured_gain(onset, params)
        _, h, r = lift_trace(peak, onset, 3.0, 150.0, 50.0, None, noise=False)
        assert lift_state(h, r, LiftCriteria()).state_deg == pytest.approx(4.0, rel=1e-9)


def _pooled_a2(model, q, n_prepost, n_rot, rng):
    from motorloop.stats.rank_tests import _ad_tabulated

    shift = model.floor_deg + model.subject_offset_deg * np.asarray(q)[:, None]
    prepost = shift + rng.gamma(model.prepost_shape, model.prepost_scale, (len(q), n_prepost))
    rot = shift + rng.gamma(model.rot_shape, model.rot_scale, (len(q), n_rot))
    return _ad_tabulated(prepost.ravel(), rot.ravel())[0]


def test_the_subject_offset_gives_the_target_state_a2_and_keeps_the_distances(state_model):
    from motorloop.synth.lift import calibrate_subject_offset

    model = state_model
    q = np.arange(16) / 16
    offset = calibrate_subject_offset(model, 89.2, q, 214, 12, seed=0)
    assert offset.subject_offset_deg > 0
    assert (offset.prepost_shape, offset.rot_scale) == (model.prepost_shape, model.rot_scale)
    rng = np.random.default_rng(3)  # fresh draws of the same design
    a2 = np.mean([_pooled_a2(offset, q, 214, 12, rng) for _ in range(40)])
    assert a2 == pytest.approx(89.2, rel=0.05)
    # without offsets the same design's A² is far above (the gamma alone sets it)
    assert np.mean([_pooled_a2(model, q, 214, 12, rng) for _ in range(10)]) > 2 * 89.2
    # a larger target than the offset-free A² cannot be reached
    with pytest.raises(ValueError, match="above the A"):
        calibrate_subject_offset(model, 5000.0, q, 214, 12)
    assert calibrate_subject_offset(model, 89.2, q, 214, 12, seed=0) == offset  # seeded


def test_the_analysed_state_counts_follow_the_configured_conditions(config):
    from motorloop.dtdm.conditions import ConditionDesign
    from motorloop.synth.lift import SWITCH_EVERY, analysed_state_counts

    design = ConditionDesign.from_config(config["dtdm"]["conditions"],
                                         config["dtdm"]["block_trials"])
    labels = design.label_trials(np.arange(40) % design.block_trials + 1)
    groups = np.array([design.group_of(c) if c else "" for c in labels])
    assert analysed_state_counts(40, 6) == (6 * np.sum((groups != "") & (groups != "rot")),
                                            6 * np.sum(groups == "rot"))
    # the generator's rotation draws (every SWITCH_EVERY trials) include each analysed one
    assert np.all(np.arange(40)[groups == "rot"] % SWITCH_EVERY == 0)
