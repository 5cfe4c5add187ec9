import numpy as np
import pytest
from sklearn.linear_model import Ridge
from sklearn.metrics import r2_score

from motorloop.analysis.lra import ridge_lra


def _network(seed=0, n_condition=6, n_time=100, n_unit=8):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n_condition, n_time, n_unit)).cumsum(axis=1)


def _linear_readout(network, n_out=5, noise=0.01, seed=1):
    rng = np.random.default_rng(seed)
    weights = rng.normal(size=(network.shape[2], n_out))
    return network @ weights + 1.5 + noise * rng.normal(size=network.shape[:2] + (n_out,))


@pytest.mark.parametrize("mode", ["leave_one_condition_out", "per_condition"])
def test_linear_map_with_small_noise_is_explained(mode):
    network = _network()

    result = ridge_lra(network, _linear_readout(network), mode=mode)

    assert np.all(result["r2"].values > 0.99)
    assert np.all(result["r2_per_neuron"].values > 0.99)
    assert float(result["r2_pooled"]) > 0.99


def test_independent_targets_are_not_explained_out_of_condition():
    network = _network(seed=2, n_unit=5, n_time=200)
    target = np.random.default_rng(3).normal(size=(6, 200, 4))

    result = ridge_lra(network, target, mode="leave_one_condition_out")

    assert np.all(result["r2"].values < 0.05)


def test_independent_targets_are_barely_explained_within_condition():
    network = _network(seed=4, n_unit=5, n_time=200)
    target = np.random.default_rng(5).normal(size=(6, 200, 4))

    result = ridge_lra(network, target, mode="per_condition")

    assert np.all(result["r2"].values < 0.1)


def test_per_neuron_r2_has_one_entry_per_recorded_unit():
    network = _network()

    result = ridge_lra(network, _linear_readout(network, n_out=7))

    assert result.sizes["unit"] == 7
    assert result["r2_per_neuron"].dims == ("condition", "unit")
    assert result["r2_per_neuron_pooled"].shape == (7,)


def test_r2_matches_scikit_learn_r2_score():
    network = _network(seed=6)
    target = _linear_readout(network, noise=5.0)

    result = ridge_lra(network, target)

    prediction = result["prediction"].values
    for condition in range(6):
        per_neuron = r2_score(target[condition], prediction[condition], multioutput="raw_values")
        weighted = r2_score(target[condition], prediction[condition],
                            multioutput="variance_weighted")
        np.testing.assert_allclose(result["r2_per_neuron"].values[condition], per_neuron)
        assert float(result["r2"][condition]) == pytest.approx(weighted)
    pooled = r2_score(target.reshape(-1, 5), prediction.reshape(-1, 5),
                      multioutput="variance_weighted")
    assert float(result["r2_pooled"]) == pytest.approx(pooled)


def test_held_out_prediction_equals_ridge_fitted_on_the_other_conditions():
    network = _network(seed=7)
    target = _linear_readout(network, noise=1.0)
    others = np.arange(6) != 2
    model = Ridge(alpha=5e-2).fit(network[others].reshape(-1, 8), target[others].reshape(-1, 5))

    result = ridge_lra(network, target, mode="leave_one_condition_out")

    np.testing.assert_allclose(result["prediction"].values[2], model.predict(network[2]))


def test_held_out_condition_with_its_own_mapping_is_predicted_by_the_others_mapping():
    network = _network(seed=8)
    target = _linear_readout(network)
    target[4] = _linear_readout(network[4:5], seed=99)[0]  # condition 4 reads out differently

    held_out = ridge_lra(network, target, mode="leave_one_condition_out")
    within = ridge_lra(network, target, mode="per_condition")

    assert float(held_out["r2"][4]) < 0.5
    assert float(within["r2"][4]) > 0.99


def test_held_out_targets_never_reach_their_own_prediction():
    network = _network(seed=9)
    target = _linear_readout(network)
    altered = target.copy()
    altered[3] = np.random.default_rng(10).normal(size=altered[3].shape)

    original = ridge_lra(network, target)["prediction"].values[3]
    changed = ridge_lra(network, altered)["prediction"].values[3]

    np.testing.assert_array_equal(original, changed)


def test_per_condition_fit_uses_only_its_own_condition():
    network = _network(seed=11)
    target = _linear_readout(network)
    altered = target.copy()
    altered[0] += 10.0 * np.random.default_rng(12).normal(size=altered[0].shape)

    original = ridge_lra(network, target, mode="per_condition")["prediction"].values[1:]
    changed = ridge_lra(network, altered, mode="per_condition")["prediction"].values[1:]

    np.testing.assert_array_equal(original, changed)


def test_unit_without_variance_gets_nan_and_no_weight():
    network = _network(seed=13)
    target = _linear_readout(network, n_out=3)
    target[:, :, 2] = 4.0

    result = ridge_lra(network, target, mode="per_condition")

    assert np.all(np.isnan(result["r2_per_neuron"].values[:, 2]))
    assert np.all(np.isfinite(result["r2"].values))


def test_rejects_unequal_condition_counts():
    network = _network()
    with pytest.raises(ValueError, match=r"target: expected as many condition entries as source"):
        ridge_lra(network, _linear_readout(network)[:-1])


def test_rejects_unknown_mode():
    network = _network()
    with pytest.raises(ValueError, match=r"mode: expected one of"):
        ridge_lra(network, _linear_readout(network), mode="cross_validated")


@pytest.mark.parametrize("alpha", [0.0, -1.0, np.nan])
def test_rejects_non_positive_alpha(alpha):
    network = _network()
    with pytest.raises(ValueError, match=r"alpha: expected"):
        ridge_lra(network, _linear_readout(network), alpha=alpha)


def test_rejects_leave_one_out_with_a_single_condition():
    network = _network(n_condition=1)
    with pytest.raises(ValueError, match=r"source: expected at least 2 conditions"):
        ridge_lra(network, _linear_readout(network))


def test_rejects_single_time_point():
    network = _network(n_time=1)
    with pytest.raises(ValueError, match=r"source: expected at least 2 time points"):
        ridge_lra(network, _linear_readout(network), mode="per_condition")


def test_rejects_nan():
    network = _network()
    target = _linear_readout(network)
    target[0, 0, 0] = np.nan
    with pytest.raises(ValueError, match=r"target: expected finite values"):
        ridge_lra(network, target)


def test_rejects_wrong_shape():
    with pytest.raises(ValueError, match=r"source: expected a 3-D array"):
        ridge_lra(np.ones((100, 8)), np.ones((100, 5)))
