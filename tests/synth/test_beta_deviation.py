"""The recovery design of the synthetic betas (synth.betas.deviation_model): each subject's
rotation deviation is sized from its behavioural errors with given R² and t."""

import numpy as np
import pytest
from scipy import stats

from motorloop.synth.betas import ROTATION_CONDITION, deviation_targets, simulate_beta_table
from motorloop.synth.lift import draw_subjects

PAPER_R2 = [0.44, 0.46, 0.55]  # TDM, CVaR, DTDM (P3 Fig 7)
PAPER_T = -8.73572              # lift bins (P3 §3.3)


def _errors(n=16, seed=0):
    """Three positive errors that move together, as a subject's TDM, CVaR and DTDM errors do."""
    rng = np.random.default_rng(seed)
    common = rng.gamma(4.0, 1.0, n)
    return np.column_stack([common + rng.normal(0, s, n) for s in (0.8, 1.0, 1.2)]) + 5.0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_sizes_have_the_target_r2_with_each_error_and_the_target_t(seed):
    e = _errors(seed=seed)
    sizes = deviation_targets(e, PAPER_R2, PAPER_T, seed=seed)
    assert sizes.shape == (16,) and np.all(sizes >= 0.1 * sizes.mean())
    # the least-squares R² of each error on the sizes is the target, in this very sample
    r2 = [stats.linregress(sizes, column).rvalue ** 2 for column in e.T]
    np.testing.assert_allclose(r2, PAPER_R2, atol=1e-10)
    # a one-sample t of the sizes is |t| (the P3 paired t of a deviation proportional to them)
    np.testing.assert_allclose(stats.ttest_1samp(sizes, 0.0).statistic, -PAPER_T, rtol=1e-10)
    # and scaling the sizes (rotation_effect does) changes neither
    np.testing.assert_allclose(stats.ttest_1samp(3.0 * sizes, 0.0).statistic, -PAPER_T,
                               rtol=1e-10)


def test_one_error_gets_the_known_construction():
    # with one error, z = rho * e_std + sqrt(1 - rho²) u, u orthogonal to e: the residual of z
    # on e has variance exactly 1 - R²
    e = _errors()[:, :1]
    sizes = deviation_targets(e, [0.3], -6.0, seed=4)
    fit = stats.linregress(e[:, 0], sizes)
    residual = sizes - (fit.intercept + fit.slope * e[:, 0])
    np.testing.assert_allclose(residual.var(ddof=1) / sizes.var(ddof=1), 0.7, rtol=1e-10)
    assert fit.slope > 0  # a larger error, a larger deviation


def test_different_seeds_draw_different_sizes_with_the_same_statistics():
    e = _errors()
    a, b = (deviation_targets(e, PAPER_R2, PAPER_T, seed=s) for s in (0, 1))
    assert not np.allclose(a, b)
    np.testing.assert_allclose(a.mean() / a.std(ddof=1), b.mean() / b.std(ddof=1))


def test_correlations_the_errors_rule_out_are_refused():
    rng = np.random.default_rng(1)
    x = rng.normal(size=16)
    e = np.column_stack([x, x + rng.normal(0, 0.01, 16)])  # two errors correlated at ~1
    with pytest.raises(ValueError, match="C\\^-1 rho"):
        deviation_targets(e, [0.05, 0.9], PAPER_T, seed=0)


@pytest.mark.parametrize("kwargs, match", [
    (dict(r2=[0.44, 0.46, 1.0]), "R²"),
    (dict(t=-0.5), "larger \\|t\\|"),
])
def test_bad_targets_are_refused(kwargs, match):
    args = dict(errors=_errors(), r2=PAPER_R2, t=PAPER_T, seed=0) | kwargs
    with pytest.raises(ValueError, match=match):
        deviation_targets(**args)


def _params(config, **overrides):
    return dict(config["synth"]["betas"], n_structures=8, n_fir_bins=6, **overrides)


def test_without_deviations_the_table_is_the_default_designs(config):
    # deviation=None sizes by the roll jump; the jumps given as deviations give the same table
    subjects = draw_subjects(3, 1)
    params = _params(config)
    default = simulate_beta_table(subjects, 2, params, seed=2)
    given = simulate_beta_table(subjects, 2, params, seed=2,
                                deviation=[2.0 * s.jump_deg for s in subjects])
    np.testing.assert_allclose(given["beta"].values, default["beta"].values, rtol=1e-12)


def test_the_rotation_deviation_of_each_subject_is_proportional_to_its_size(config):
    # noise-free: a subject's rotation betas minus its pre/post betas are its size x the lift
    # response x the pattern, so their norms stand in the ratio of the sizes
    sizes = np.array([1.0, 2.0, 4.5])
    params = _params(config, noise_sd=0.0, rotation_effect=2.0)
    table = simulate_beta_table(draw_subjects(3, 1), 1, params, seed=3, deviation=sizes)
    beta = table.set_index(["subject", "condition", "fir_bin", "roi"])["beta"]
    norms = []
    for s in range(3):
        sub = beta.xs(f"sub-{s + 1:02d}", level="subject")
        diff = (sub.xs(ROTATION_CONDITION, level="condition")
                - sub.xs("pre_2_4", level="condition")).to_numpy()
        norms.append(np.linalg.norm(diff))
    np.testing.assert_allclose(np.array(norms) / norms[0], sizes / sizes[0], rtol=1e-9)
    # and their mean size is rotation_effect: the mean subject's deviation is the default's
    mean_subject = simulate_beta_table(draw_subjects(3, 1), 1, params, seed=3,
                                       deviation=np.ones(3))
    one = mean_subject.set_index(["subject", "condition", "fir_bin", "roi"])["beta"].xs(
        "sub-01", level="subject")
    ref = np.linalg.norm((one.xs(ROTATION_CONDITION, level="condition")
                          - one.xs("pre_2_4", level="condition")).to_numpy())
    np.testing.assert_allclose(np.mean(norms), ref, rtol=1e-9)


def test_deviations_must_be_one_positive_size_per_subject(config):
    with pytest.raises(ValueError, match="positive sizes"):
        simulate_beta_table(draw_subjects(3, 1), 1, _params(config), seed=0,
                            deviation=[1.0, -1.0, 2.0])
