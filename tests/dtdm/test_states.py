"""P3 behaviour: lift states per trial, exclusions, state and distance distributions and their
tests, W_i / W_e per subject (motorloop.dtdm.states)."""

import numpy as np
import pytest
import xarray as xr

from motorloop.analysis.weibull import distributional_errors, pairwise_distances
from motorloop.dtdm.states import (
    STATE_COMPARISONS,
    distance_histograms,
    error_distributions,
    included_subjects,
    state_distribution_tests,
    state_histograms,
    state_samples,
    states_and_exclusions,
    subject_error_distributions,
    subject_state_distances,
    subsample,
    trial_states,
)
from motorloop.errors import InputError
from motorloop.preprocess.kinematics import LiftCriteria, lift_state

N_SAMPLES = 300
ONSET = 100


def _traces(peak_deg, lifted=True):
    i = np.arange(N_SAMPLES, dtype=float)
    height = np.clip(1.0 + 50.0 * np.tanh((i - (ONSET - 0.5)) / 1000.0), 0.0, None)
    if not lifted:
        height = np.zeros(N_SAMPLES)
    roll = peak_deg * np.exp(-0.5 * ((i - (ONSET + 20)) / 40.0) ** 2)
    return height, roll


def _lift(trials):
    """Ingested-lift Dataset from (subject, run, trial_in_block, peak_deg, lifted, grasp) rows."""
    heights, rolls = zip(*(_traces(t[3], t[4]) for t in trials))
    column = lambda k: np.array([t[k] for t in trials])
    return xr.Dataset(
        {
            "height_mm": (("trial", "sample"), np.array(heights)),
            "roll_deg": (("trial", "sample"), np.array(rolls)),
            "n_samples": ("trial", np.full(len(trials), N_SAMPLES)),
            "subject": ("trial", column(0)), "run": ("trial", column(1)),
            "block": ("trial", np.ones(len(trials), dtype=int)),
            "trial_number": ("trial", column(2)), "trial_in_block": ("trial", column(2)),
            "grasp": ("trial", column(5)),
        },
        coords={"trial": np.arange(len(trials))},
    )


def _block(subject, peaks, run=1, lifted=None, grasp="unconstrained"):
    lifted = lifted or {}
    return [(subject, run, k + 1, peaks[k], lifted.get(k + 1, True), grasp)
            for k in range(len(peaks))]


def test_trial_states_equal_lift_state_of_each_trial(design):
    peaks = np.linspace(1.0, 20.0, 20)
    lift = _lift(_block("s1", peaks))
    states, _ = trial_states(lift, LiftCriteria(), design)
    for k, peak in enumerate(peaks):
        expected = lift_state(*_traces(peak))
        assert states["state_deg"].values[k] == pytest.approx(expected.state_deg)
        assert states["error"].values[k] == expected.error


def test_trial_states_flag_conditions_and_validity(design):
    lift = _lift(_block("s1", np.full(20, 3.0), lifted={5: False}))
    states, counts = trial_states(lift, LiftCriteria(), design)
    assert states["condition"].values[10] == "rot_11"
    assert states["group"].values[10] == "rot"
    assert not states["valid"].values[0]  # trial 1: outside the conditions
    assert not states["valid"].values[4]  # trial 5: no lift
    assert np.isnan(states["state_deg"].values[4])
    c = counts.sel(subject="s1")
    assert (int(c.n_trials), int(c.n_no_lift), int(c.n_outside_conditions),
            int(c.n_valid), int(c.n_rot), int(c.n_prepost)) == (20, 1, 1, 18, 1, 17)


def test_other_grasp_trials_are_counted_not_analysed(design):
    trials = _block("s1", np.full(20, 3.0)) + _block("s1", np.full(20, 3.0), run=2,
                                                      grasp="constrained")
    states, counts = trial_states(_lift(trials), LiftCriteria(), design)
    assert states.sizes["trial"] == 20
    assert int(counts["n_other_grasp"].sel(subject="s1")) == 20
    assert int(counts["n_trials"].sel(subject="s1")) == 40


def test_no_trial_of_the_analysed_grasp_is_an_input_error(design):
    lift = _lift(_block("s1", np.full(20, 3.0), grasp="constrained"))
    with pytest.raises(InputError, match="no trial has grasp 'unconstrained'"):
        trial_states(lift, LiftCriteria(), design, source="lift.nc")


def test_a_subject_without_valid_trials_is_excluded_with_a_reason(design):
    never = {k: False for k in range(1, 21)}
    trials = _block("good", np.linspace(1, 5, 20)) + _block("bad", np.full(20, 3.0), lifted=never)
    _, counts = trial_states(_lift(trials), LiftCriteria(), design)
    reasons = included_subjects(counts, min_prepost=3, min_rot=1)
    assert reasons.sel(subject="good").item() == ""
    assert reasons.sel(subject="bad").item() == ("no valid trials (20 of 20 without a "
                                                 "detectable lift)")
    assert int(counts["n_no_lift"].sel(subject="bad")) == 20


def test_states_and_exclusions_marks_who_enters_the_per_subject_analyses(design):
    never = {k: False for k in range(1, 21)}
    trials = _block("good", np.linspace(1, 5, 20)) + _block("bad", np.full(20, 3.0), lifted=never)
    states, counts = states_and_exclusions(_lift(trials), LiftCriteria(), design,
                                           "unconstrained", min_prepost=3, min_rot=1)
    expected, _ = trial_states(_lift(trials), LiftCriteria(), design)
    xr.testing.assert_identical(states, expected)
    assert counts["included"].values.tolist() == [False, True]  # bad, good
    assert counts["excluded_because"].sel(subject="good").item() == ""
    assert "no valid trials" in counts["excluded_because"].sel(subject="bad").item()


def test_a_subject_with_too_few_rotation_trials_is_excluded(design):
    _, counts = trial_states(_lift(_block("s1", np.full(20, 3.0))), LiftCriteria(), design)
    reasons = included_subjects(counts, min_prepost=3, min_rot=2)
    assert reasons.sel(subject="s1").item() == "1 valid rotation trials (need 2)"


def test_a_trace_that_ends_before_the_state_window_names_the_trial(design):
    lift = _lift(_block("s1", np.full(20, 3.0)))
    lift["n_samples"][:] = ONSET + 30  # the 250 ms window needs 37 samples after onset
    with pytest.raises(InputError, match=r"lift.nc: trace: trial s1/run1/trial1/roll_deg: trace ends 29 samples"):
        trial_states(lift, LiftCriteria(), design, source="lift.nc")


def _states(subject, values, groups):
    n = len(values)
    return xr.Dataset({
        "subject": ("trial", np.full(n, subject)), "state_deg": ("trial", np.array(values)),
        "group": ("trial", np.array(groups)), "valid": ("trial", np.ones(n, dtype=bool)),
        "condition": ("trial", np.array(["rot_11" if g == "rot" else
                                         ("pre_2_4" if g == "pre" else "post_12_14")
                                         for g in groups])),
    })


def test_subject_distances_are_pairs_within_pre_post_and_with_rotation():
    states = _states("s", [1.0, 2.0, 4.0, 10.0], ["pre", "post", "pre", "rot"])
    ideal, error = subject_state_distances(states, "s")
    np.testing.assert_allclose(np.sort(ideal), [1.0, 2.0, 3.0])
    np.testing.assert_allclose(np.sort(error), [6.0, 8.0, 9.0])


def test_subject_errors_are_the_weibull_errors_of_their_distances():
    rng = np.random.default_rng(3)
    values = np.r_[rng.uniform(0, 3, 30), rng.uniform(8, 12, 4)]
    groups = ["pre"] * 15 + ["post"] * 15 + ["rot"] * 4
    states = xr.concat([_states("a", values, groups), _states("b", values * 2, groups)], "trial")
    fits, distances = subject_error_distributions(states, ["a", "b"], alpha=0.2)
    expected = distributional_errors(*distances["a"], alpha=0.2)
    assert float(fits["dtdm_error"].sel(subject="a")) == pytest.approx(float(
        expected["dtdm_error"]))
    assert float(fits["cvar_error"].sel(subject="a")) == pytest.approx(float(
        expected["cvar_error"]))
    # KL is scale free, TDM scales with the distances
    assert float(fits["dtdm_error"].sel(subject="b")) == pytest.approx(float(
        fits["dtdm_error"].sel(subject="a")), rel=1e-4)
    assert float(fits["tdm_error"].sel(subject="b")) == pytest.approx(2 * float(
        fits["tdm_error"].sel(subject="a")), rel=1e-4)
    pooled = distances["pooled"]
    assert pooled[0].size == 2 * pairwise_distances(values[:30]).size


def test_no_included_subject_is_an_input_error():
    with pytest.raises(InputError, match="no subject has enough valid trials"):
        subject_error_distributions(_states("s", [1.0, 2.0], ["pre", "rot"]), [], 0.1)


def test_tied_states_give_a_clear_error_not_a_dropped_distance():
    states = _states("s", [1.0, 1.0, 2.0, 9.0, 10.0], ["pre", "post", "pre", "rot", "rot"])
    with pytest.raises(InputError, match="s ideal distances: 1 of 3 distances are <= 0"):
        subject_error_distributions(states, ["s"], 0.1)


def test_state_histograms_count_each_condition(design):
    states = _states("s", [0.5, 1.5, 1.6, 9.5], ["pre", "pre", "post", "rot"])
    hist = state_histograms(states, design, n_bins=10, seed=0)
    np.testing.assert_allclose(hist["edges"].values, np.arange(11.0))
    assert hist["count"].sel(condition="pre_2_4").values.tolist() == [1, 1] + [0] * 8
    assert hist["count"].sel(condition="rot_11").values[9] == 1
    assert int(hist["n"].sel(condition="pre_5_7")) == 0


def test_resampled_histograms_have_the_rotation_sample_size(design):
    rng = np.random.default_rng(0)
    values = np.r_[rng.uniform(0, 3, 60), rng.uniform(8, 12, 5)]
    states = _states("s", values, ["pre"] * 30 + ["post"] * 30 + ["rot"] * 5)
    hist = state_histograms(states, design, n_bins=12, seed=1)
    assert int(hist["resampled_count"].sel(condition="pre_2_4").sum()) == 5
    assert int(hist["count"].sel(condition="pre_2_4").sum()) == 30
    again = state_histograms(states, design, n_bins=12, seed=1)
    xr.testing.assert_identical(hist, again)


def test_state_samples_pool_pre_and_post():
    states = _states("s", [1.0, 2.0, 3.0, 9.0], ["pre", "post", "post", "rot"])
    samples = state_samples(states)
    assert samples["prepost"].tolist() == [1.0, 2.0, 3.0]
    assert samples["rot"].tolist() == [9.0]
    assert samples["post"].tolist() == [2.0, 3.0]


def test_distance_histograms_are_densities_on_one_grid():
    rng = np.random.default_rng(0)
    distances = {"a": (rng.uniform(0, 2, 50), rng.uniform(3, 5, 20)),
                 "b": (rng.uniform(0, 1, 50), rng.uniform(2, 6, 20))}
    distances["pooled"] = tuple(np.r_[distances["a"][k], distances["b"][k]] for k in (0, 1))
    hist = distance_histograms(distances, n_bins=20)
    width = np.diff(hist["distance_edges"].values)
    np.testing.assert_allclose((hist["density"] * width).sum("distance_bin"), 1.0)
    top = max(d.max() for pair in distances.values() for d in pair)
    assert hist["distance_edges"].values[-1] == top


def test_subsample_draws_without_replacement_only_when_needed():
    rng = np.random.default_rng(0)
    x = np.arange(100.0)
    np.testing.assert_array_equal(subsample(x[:5], 10, rng), x[:5])
    drawn = subsample(x, 10, rng)
    assert drawn.size == 10 and np.unique(drawn).size == 10


def _seed_of(name):
    return len(name)  # a distinct, fixed seed per stream name


def _two_subjects():
    rng = np.random.default_rng(3)
    values = np.r_[rng.uniform(0, 3, 30), rng.uniform(8, 12, 4)]
    groups = ["pre"] * 15 + ["post"] * 15 + ["rot"] * 4
    return xr.concat([_states("a", values, groups), _states("b", values * 2, groups)], "trial")


def test_state_distribution_tests_compare_the_pooled_groups(design):
    states = _two_subjects()
    out = state_distribution_tests(states, design, histogram_bins=8, n_resamples=19,
                                   n_repeats=5, seed_of=_seed_of)
    assert out["comparison"].values.tolist() == [name for name, _, _ in STATE_COMPARISONS]
    assert out["ad_n"].sel(comparison="prepost_vs_rot").values.tolist() == [60, 8]
    assert out["ad_n"].sel(comparison="pre_vs_post").values.tolist() == [30, 30]
    assert out.sizes["repeat"] == 5 and out.attrs["n_rotation"] == 8
    pre_post, rot = (out["ad_statistic"].sel(comparison=c) for c in ("pre_vs_post",
                                                                     "prepost_vs_rot"))
    assert float(rot) > float(pre_post)
    again = state_distribution_tests(states, design, histogram_bins=8, n_resamples=19,
                                     n_repeats=5, seed_of=_seed_of)
    xr.testing.assert_identical(out, again)


def test_error_distributions_test_at_most_max_test_samples_distances():
    out = error_distributions(_two_subjects(), ["a", "b"], cvar_alpha=0.2, histogram_bins=10,
                              n_mc_samples=19, n_resamples=19, max_test_samples=50,
                              seed_of=_seed_of)
    fits, _ = subject_error_distributions(_two_subjects(), ["a", "b"], 0.2)
    xr.testing.assert_identical(out["dtdm_error"], fits["dtdm_error"])
    assert out["gof_n"].values.tolist() == [50, 50]
    assert int(out["pooled_n_distances"].sel(distribution="error")) == 2 * 30 * 4
    assert np.isfinite(float(out["distance_ad_statistic"]))
    assert out.attrs["test_samples"].startswith("at most 50 distances per set")
    assert out.attrs["alpha"] == 0.2
