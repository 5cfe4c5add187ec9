"""E/I RNN: initialisation, Dale's law, readout from E units, update rule, noise scaling."""

import math

import pytest
import torch
from scipy.stats import norm

from motorloop.models.ei_rnn import EIRNN


def test_spectral_radius_at_init_is_1_5():
    for seed in range(3):
        assert EIRNN(seed=seed).spectral_radius() == pytest.approx(1.5, rel=1e-5)


def test_init_signs_follow_dale_and_masks():
    rnn = EIRNN(seed=0)
    w = rnn.w_rec.detach().numpy()
    assert (w[:, :80] >= 0).all() and (w[:, 80:] <= 0).all()
    assert (rnn.w_in.detach().numpy() >= 0).all() and (rnn.w_out.detach().numpy() >= 0).all()
    assert rnn.dale_violations() == 0


def test_inhibitory_to_excitatory_mean_ratio_matches_the_blocks():
    # E entries ~ max(N(0.1, 0.1^2), 0), I entries ~ N(0.4, 0.1^2): the rescaling keeps the ratio
    rnn = EIRNN(n_units=200, seed=1)
    w = rnn.w_rec.detach().numpy()
    mu, sd = 1 / math.sqrt(200), 1 / math.sqrt(200)
    e_mean = mu * norm.cdf(mu / sd) + sd * norm.pdf(mu / sd)
    i_mean = 4 * mu  # mu_I = (Ne / Ni) / sqrt(N); clipping at 0 is negligible 4 sd out
    assert (-w[:, 160:].mean()) / w[:, :160].mean() == pytest.approx(i_mean / e_mean, rel=0.05)


def test_readout_bias_starts_at_0_6_and_w_out_reads_e_units_only():
    rnn = EIRNN(seed=0)
    assert torch.all(rnn.b_out == 0.6)
    assert tuple(rnn.w_out.shape) == (6, 80)


def test_readout_ignores_inhibitory_units():
    rnn = EIRNN(seed=0)
    h = torch.randn(5, 100)
    h2 = h.clone()
    h2[:, 80:] = torch.randn(5, 20) * 10
    assert torch.equal(rnn.readout(h), rnn.readout(h2))
    h3 = h.clone()
    h3[:, 0] += 1.0
    assert not torch.equal(rnn.readout(h), rnn.readout(h3))


def _push_weights_negative(rnn, steps=5):
    opt = torch.optim.SGD(rnn.parameters(), lr=1.0)
    for _ in range(steps):
        opt.zero_grad()
        (rnn.w_rec.abs().sum() * 0 + rnn.w_rec.sum() + rnn.w_in.sum() + rnn.w_out.sum()
         - rnn.w_rec[:, 80:].sum() * 2).backward()  # E columns and W_in/W_out down, I columns up
        opt.step()
        rnn.project_()


def test_dale_holds_after_training_steps_when_enforced():
    rnn = EIRNN(seed=0, enforce_dale=True)
    _push_weights_negative(rnn)
    w = rnn.w_rec.detach().numpy()
    assert (w[:, :80] >= 0).all() and (w[:, 80:] <= 0).all()
    assert rnn.dale_violations() == 0


def test_dale_not_enforced_lets_signs_flip():
    rnn = EIRNN(seed=0, enforce_dale=False)
    _push_weights_negative(rnn)
    assert rnn.dale_violations() > 0


def test_update_rule_known_answer():
    rnn = EIRNN(n_inputs=3, n_units=10, seed=0, sigma_rec=0.0)
    with torch.no_grad():
        rnn.w_rec.zero_()
        rnn.w_in.zero_()
        rnn.b.fill_(0.5)
    h = torch.zeros(2, 10)
    _, h1 = rnn(torch.ones(2, 3), h)
    assert torch.allclose(h1, torch.full((2, 10), 0.2 * math.tanh(0.5)))


@pytest.mark.parametrize("scaling, gain", [("song", math.sqrt(2 / 0.2)),
                                          ("authors", math.sqrt(2 * 0.2))])
def test_recurrent_noise_gain(scaling, gain):
    rnn = EIRNN(n_inputs=3, n_units=10, seed=0, sigma_rec=0.15, noise_scaling=scaling)
    assert rnn.noise_gain == pytest.approx(gain)
    with torch.no_grad():
        rnn.w_rec.zero_()
        rnn.w_in.zero_()
    xi = torch.full((1, 10), 0.3)
    h1 = rnn.step(torch.zeros(1, 10), torch.zeros(1, 10), xi)
    assert torch.allclose(h1, torch.full((1, 10), 0.2 * math.tanh(gain * 0.15 * 0.3)))


def test_initial_state_sd_is_0_1():
    rnn = EIRNN(seed=0)
    h0 = rnn.initial_state(4000, torch.Generator().manual_seed(0))
    assert float(h0.std()) == pytest.approx(0.1, rel=0.02)
    assert torch.equal(rnn.initial_state(3, random=False), torch.zeros(3, 100))


@pytest.mark.parametrize("n_units", [9, 1])
def test_fewer_than_10_units_is_a_value_error(n_units):
    with pytest.raises(ValueError, match="n_units"):
        EIRNN(n_units=n_units)


def test_bad_noise_scaling_is_a_value_error():
    with pytest.raises(ValueError, match="noise_scaling"):
        EIRNN(noise_scaling="other")


def test_same_seed_same_weights():
    a, b = EIRNN(seed=4), EIRNN(seed=4)
    assert all(torch.equal(x, y) for x, y in zip(a.state_dict().values(), b.state_dict().values()))
    assert not torch.equal(a.w_rec, EIRNN(seed=5).w_rec)
