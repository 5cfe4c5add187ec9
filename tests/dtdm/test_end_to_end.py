"""P3 end to end on the built-in data: the generator's per-subject effect is recovered.

The built-in generator (motorloop.synth.lift, motorloop.synth.betas) gives each subject a roll
jump at every centre-of-mass switch; the same jump scales the rotation condition's deviation in
the lift-bin betas. So the *design* of the relation "error vs mean beta deviation" is the relation
of each behavioural error with the true per-subject effect: the pipeline must recover it, with an
R² equal to the design's within a tolerance.

The KL divergence is scale free, so the DTDM error follows the jump only as far as the jump changes
the *shape* of W_e relative to W_i. In the default design subjects differ only in their jump, which
then drives the DTDM error: the relation is positive with an R² above 0.8. With a spread of
adaptation rates and baseline noise across subjects (``decay_trials: [0.5, 1.5]``,
``baseline_deg: [1.0, 2.5]``) those dominate it and the design R² of the DTDM relation falls to
about 0 (TDM about 0.9, CVaR about 0.5). Both designs are checked against their own R².
"""

import numpy as np
import pytest
import xarray as xr
import yaml
from tests.conftest import ROOT

from motorloop.dtdm.betas import (
    BETA_DIMS,
    beta_distance_weibulls,
    beta_ttests,
    check_betas,
    lift_bin_selection,
    treelet_features,
)
from motorloop.dtdm.conditions import ConditionDesign
from motorloop.dtdm.relations import error_relations
from motorloop.dtdm.states import (
    included_subjects,
    state_samples,
    subject_error_distributions,
    trial_states,
)
from motorloop.preprocess.kinematics import LiftCriteria
from motorloop.stats.rank_tests import anderson_darling
from motorloop.steps._common import seed_for

CONFIG = yaml.safe_load((ROOT / "config.yaml").read_text())
P3 = CONFIG["dtdm"]
DESIGN = ConditionDesign.from_config(P3["conditions"], P3["block_trials"])
R2_TOLERANCE = 0.1


def _subjects(decay_trials=None, baseline_deg=None):
    from motorloop.synth.lift import draw_subjects

    s = CONFIG["synth"]["subjects"]
    return draw_subjects(s["n_subjects"], CONFIG["seed"], s["jump_deg"],
                         decay_trials or s["decay_trials"], baseline_deg or s["baseline_deg"])


def _lift_dataset(frame):
    """The built-in lift table as ``motorloop.io.tables.read_lift_table`` returns it (every
    built-in trace has the same length, so the traces are a reshape)."""
    frame = frame.sort_values(["subject", "run", "trial", "time"], kind="stable")
    width = int(frame.groupby(["subject", "run", "trial"]).size().iloc[0])
    first = frame.iloc[::width]
    traces = {c: (("trial", "sample"), frame[c].to_numpy().reshape(-1, width))
              for c in ("time", "height_mm", "roll_deg")}
    meta = {("trial_number" if c == "trial" else c): ("trial", first[c].to_numpy())
            for c in ("subject", "run", "block", "trial", "trial_in_block", "grasp")}
    return xr.Dataset(traces | meta | {"n_samples": ("trial", np.full(len(first), width))})


def _behaviour(subjects):
    from motorloop.synth.lift import simulate_lift_table

    s, lift = CONFIG["synth"]["subjects"], CONFIG["synth"]["lift"]
    frame = simulate_lift_table(subjects, s["n_runs"], lift["trials_per_run"], lift,
                                seed_for(CONFIG["seed"], "lift"))
    f = CONFIG["dtdm"]["lift_filter"]
    criteria = LiftCriteria(fs=f["rate_hz"], cutoff_hz=f["cutoff_hz"], order=f["order"],
                            **P3["lift"])
    states, counts = trial_states(_lift_dataset(frame), criteria, DESIGN)
    reasons = included_subjects(counts, P3["min_trials"]["prepost"], P3["min_trials"]["rot"])
    included = [str(n) for n, r in zip(reasons["subject"].values, reasons.values) if not r]
    fits, _ = subject_error_distributions(states, included, P3["cvar_alpha"])
    return states, fits


@pytest.fixture(scope="module")
def default_behaviour():
    return _behaviour(_subjects())


@pytest.fixture(scope="module")
def betas():
    """Global-ROI beta Weibulls of the built-in betas (the sensorimotor set is not needed)."""
    from motorloop.synth.betas import simulate_beta_table

    frame = simulate_beta_table(_subjects(), CONFIG["synth"]["subjects"]["n_runs"],
                                CONFIG["synth"]["betas"], seed_for(CONFIG["seed"], "betas"))
    beta = frame.set_index(list(BETA_DIMS))["beta"].to_xarray()
    beta = check_betas(beta, DESIGN, P3["betas"]["n_fir_bins"])
    features = treelet_features(beta, {"global": list(beta["roi"].values)},
                                P3["betas"]["n_features"])
    b = P3["betas"]
    bins = lift_bin_selection(b["n_fir_bins"], b["fir_bin_s"], b["pre_lift_onset_bin"],
                              b["lift_onset_bin"], b["hrf"], b["hrf_microtime"],
                              b["lift_threshold"], b["pre_lift_bins"])
    weibulls = beta_distance_weibulls(features, DESIGN)
    lift = bins["fir_bin"].values[bins["is_lift_bin"].values]
    deviation = weibulls["deviation"].sel(roi_set="global", fir_bin=lift).mean("fir_bin")
    return weibulls, bins, deviation


def _true_effect(subjects, names):
    """The generator's rotation deviation size per subject (synth.betas: effect x jump / mean)."""
    jump = np.array([s.jump_deg for s in subjects])
    effect = CONFIG["synth"]["betas"]["rotation_effect"] * jump / jump.mean()
    return xr.DataArray(effect, dims="subject",
                        coords={"subject": [f"sub-{i + 1:02d}" for i in range(jump.size)]}
                        ).sel(subject=names)


def _relations(fits, x):
    r = P3["relations"]
    return error_relations(fits, x, seed=r["ransac_seed"], max_trials=r["max_trials"])


def test_rotation_states_differ_while_pre_and_post_do_not(default_behaviour):
    states, _ = default_behaviour
    samples = state_samples(states)
    rot = anderson_darling({"prepost": samples["prepost"], "rot": samples["rot"]},
                           n_resamples=199, seed=0)
    control = anderson_darling({"pre": samples["pre"], "post": samples["post"]},
                               n_resamples=199, seed=0)
    assert float(rot["statistic"]) > 50 and float(rot["p"]) <= 0.01
    assert float(control["statistic"]) < 2 and float(control["p"]) > 0.05


def test_mean_beta_deviation_recovers_the_generated_effect(betas):
    _, _, deviation = betas
    truth = _true_effect(_subjects(), list(deviation["subject"].values))
    r = np.corrcoef(deviation.values, truth.values)[0, 1]
    assert r > 0.97


def test_lift_bins_separate_ideal_and_error_beta_weibulls_and_pre_lift_bins_do_not(betas):
    weibulls, bins, _ = betas
    tests = beta_ttests(weibulls["subject_mean"].sel(roi_set="global"), bins)
    assert float(tests["t"].sel(bin_set="lift")) < -5
    assert float(tests["p"].sel(bin_set="lift")) < 0.01
    assert float(tests["p"].sel(bin_set="pre_lift")) > 0.05


def test_tdm_and_cvar_errors_rise_with_the_mean_beta_deviation(default_behaviour, betas):
    _, fits = default_behaviour
    out = _relations(fits, betas[2])
    assert float(out["slope"].sel(relation="tdm")) > 0
    assert float(out["r2_all"].sel(relation="tdm")) > 0.6
    assert float(out["slope"].sel(relation="cvar")) > 0


@pytest.mark.parametrize("relation", ["tdm", "cvar", "dtdm"])
def test_each_relation_has_the_r2_of_the_generators_design(default_behaviour, betas, relation):
    # least-squares R²: RANSAC's inlier choice is unstable where the design has no relation
    _, fits = default_behaviour
    measured = _relations(fits, betas[2])
    design = _relations(fits, _true_effect(_subjects(), list(fits["subject"].values)))
    assert float(measured["r2_ols"].sel(relation=relation)) == pytest.approx(
        float(design["r2_ols"].sel(relation=relation)), abs=R2_TOLERANCE)


def test_when_subjects_differ_only_in_their_jump_the_dtdm_error_rises_with_it(betas):
    subjects = _subjects()
    assert len({s.decay_trials for s in subjects}) == len({s.baseline_deg for s in subjects}) == 1
    # the jumps, and so the betas, are those of the default design
    assert [s.jump_deg for s in subjects] == [s.jump_deg for s in _subjects()]
    _, fits = _behaviour(subjects)
    measured = _relations(fits, betas[2]).sel(relation="dtdm")
    design = _relations(fits, _true_effect(subjects, list(fits["subject"].values))).sel(
        relation="dtdm")
    assert float(measured["slope"]) > 0
    assert float(design["r2_all"]) > 0.8
    assert float(measured["r2_all"]) == pytest.approx(float(design["r2_all"]),
                                                      abs=R2_TOLERANCE)


def test_with_varied_adaptation_rates_each_relation_still_matches_its_design(betas):
    # the jumps (and so the betas) stay those of the default design; rates and noise now vary
    subjects = _subjects(decay_trials=[0.5, 1.5], baseline_deg=[1.0, 2.5])
    _, fits = _behaviour(subjects)
    measured = _relations(fits, betas[2])
    design = _relations(fits, _true_effect(subjects, list(fits["subject"].values)))
    np.testing.assert_allclose(measured["r2_ols"].values, design["r2_ols"].values,
                               atol=R2_TOLERANCE)
