"""The DTDM model-update objective KL(W_i || W_e) (P3 eq. 7) and the re-adaptation count."""

import numpy as np
import pytest
import torch
from scipy import stats

from motorloop.analysis.weibull import fit_weibull, weibull_kl
from motorloop.train.adaptation import (adapt_threshold, dtdm_objective, trials_to_adapt,
                                        windowed_error)


def _weibull_sample(shape, scale, n, seed):
    return stats.weibull_min(shape, scale=scale).rvs(n, random_state=seed)


def test_dtdm_objective_equals_the_closed_form_kl_of_the_fitted_weibulls():
    d = _weibull_sample(1.5, 2.0, 400, seed=1)
    value = dtdm_objective(torch.tensor(d), 2.0, 1.0)
    # scipy.stats.weibull_min.fit stops at a looser tolerance than the Newton fit.
    assert float(value) == pytest.approx(weibull_kl((2.0, 1.0), fit_weibull(d)), rel=1e-3)


def test_dtdm_objective_is_lower_for_matched_distributions():
    ideal = (1.8, 1.0)
    matched = _weibull_sample(*ideal, 500, seed=2)
    shifted = _weibull_sample(1.8, 2.5, 500, seed=3)   # errors grew after the change
    wider = _weibull_sample(0.9, 1.0, 500, seed=4)     # same scale, heavier tail
    kl_matched = float(dtdm_objective(torch.tensor(matched), *ideal))
    assert kl_matched < 0.02
    assert kl_matched < float(dtdm_objective(torch.tensor(shifted), *ideal))
    assert kl_matched < float(dtdm_objective(torch.tensor(wider), *ideal))


def test_dtdm_objective_is_differentiable_in_the_distances():
    d = torch.tensor(_weibull_sample(1.5, 2.0, 50, seed=5), requires_grad=True)
    loss = dtdm_objective(d, 1.5, 1.0)
    (grad,) = torch.autograd.grad(loss, d)
    assert torch.isfinite(grad).all()
    # Finite differences along a random direction agree with the gradient.
    v = torch.tensor(np.random.default_rng(0).normal(size=50))
    eps = 1e-6
    with torch.no_grad():
        up, down = dtdm_objective(d + eps * v, 1.5, 1.0), dtdm_objective(d - eps * v, 1.5, 1.0)
        fd = (up - down) / (2 * eps)
    assert float(grad @ v) == pytest.approx(float(fd), rel=1e-4, abs=1e-8)


def test_gradient_descent_on_dtdm_brings_errors_back_to_the_ideal_distribution():
    # Distances 3x too large; a learnable scale on them plays the model's role.
    base = torch.tensor(_weibull_sample(2.0, 1.0, 300, seed=6))
    log_gain = torch.tensor(np.log(3.0), requires_grad=True)
    opt = torch.optim.Adam([log_gain], lr=0.05)
    first = None
    for _ in range(300):
        loss = dtdm_objective(base * torch.exp(log_gain), 2.0, 1.0)
        first = float(loss.detach()) if first is None else first
        opt.zero_grad()
        loss.backward()
        opt.step()
    assert float(loss.detach()) < 0.05 * first
    assert float(torch.exp(log_gain.detach())) == pytest.approx(1.0, abs=0.1)


def test_dtdm_objective_rejects_non_positive_distances():
    with pytest.raises(ValueError, match="positive"):
        dtdm_objective(torch.tensor([0.0, 1.0, 2.0]), 1.0, 1.0)


def test_trials_to_adapt_is_the_first_window_back_at_the_reference_level():
    errors = [5.0, 4.0, 2.0, 1.0, 50.0, 1.0, 1.0]
    # Windows of 3: medians 4, 2, 2, 1, 1 -> from index 3 on all <= 1.1; the one bad trial
    # (50) inside a window does not hide the recovery.
    assert trials_to_adapt(errors, threshold=1.1, window=3) == 3.0
    assert np.isnan(trials_to_adapt([5.0, 5.0, 5.0], threshold=1.1, window=2))


def test_trials_to_adapt_needs_the_error_to_stay_below_the_threshold():
    # windows of 1: below at 1, above again at 2, below from 3 on -> 3, not 1
    assert trials_to_adapt([3.0, 1.0, 3.0, 1.0, 1.0], threshold=1.5, window=1) == 3.0
    # below at first, above at the end: never adapted
    assert np.isnan(trials_to_adapt([1.0, 1.0, 3.0], threshold=1.5, window=1))
    assert trials_to_adapt([1.0, 1.0], threshold=1.5, window=1) == 0.0


def test_the_threshold_is_the_largest_pre_switch_window_with_its_tolerance():
    pre = [1.0, 3.0, 2.0, 1.0, 1.0]
    # windows of 2 (medians of pairs): 2.0, 2.5, 1.5, 1.0 -> 2.5 x 1.2
    assert adapt_threshold(pre, window=2, tolerance=0.2) == pytest.approx(3.0)
    np.testing.assert_allclose(windowed_error(pre, 2), [2.0, 2.5, 1.5, 1.0])
    with pytest.raises(ValueError, match="window"):
        adapt_threshold([1.0], window=2, tolerance=0.1)
    with pytest.raises(ValueError, match="tolerance"):
        adapt_threshold(pre, window=2, tolerance=-0.1)
