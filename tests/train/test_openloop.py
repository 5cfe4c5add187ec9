"""P2 open-loop goal-driven RNN (speed scalar -> EMG): it learns a known speed-set oscillation,
is deterministic, round-trips through its file, and its step rejects bad EMG."""

import numpy as np
import pytest
import torch
import xarray as xr
from snakemake.iocontainers import Namedlist

from motorloop.errors import InputError
from motorloop.io.artifacts import read_artifact, write_artifact
from motorloop.models.openloop_rnn import OpenLoopRNN
from motorloop.steps._common import attrs_for
from motorloop.steps.musim_openloop import train_openloop
from motorloop.train.openloop import (
    OpenLoopSettings,
    emg_r2,
    fit_openloop,
    load_openloop,
    run_openloop,
    save_openloop,
    speed_inputs,
)

SPEEDS = np.array([2.0, 2.5, 3.0, 3.5, 4.0])
SPLITS = ["train", "interpolated", "train", "train", "extrapolated"]
ORDER = ("train", "interpolated", "extrapolated")
DT = 0.01


def _sinusoids(speeds=SPEEDS, n_time=60):
    """Three phase-shifted sinusoids per condition at the condition's speed (Hz)."""
    t = np.arange(n_time) * DT
    phases = np.arange(3) * 2 * np.pi / 3
    return 0.5 + 0.4 * np.sin(2 * np.pi * np.asarray(speeds)[:, None, None] * t[:, None] + phases)


def test_the_network_learns_an_oscillation_whose_frequency_the_speed_sets():
    emg = _sinusoids()
    settings = OpenLoopSettings(n_hidden=32, n_iterations=150, lr=1e-2, log_every=50)
    model, curves = fit_openloop(SPEEDS, emg, SPLITS, DT, settings, ORDER)
    r2 = emg_r2(run_openloop(model, SPEEDS, emg.shape[1])[0], emg)
    train = np.asarray(SPLITS) == "train"
    assert (r2[train] > 0.9).all()
    assert curves.emg_r2.sel(split="train").values[0] < 0  # the untrained network: no fit
    np.testing.assert_allclose(curves.emg_r2.sel(split="train").values[-1], r2[train].mean())
    assert curves.emg_mse.values[-1] < 0.05 * curves.emg_mse.values[0]
    assert curves.iteration.values.tolist() == [0, 50, 100, 150]
    assert curves.split.values.tolist() == list(ORDER)  # the given order, not the conditions'


def test_emg_r2_is_one_for_a_copy_and_zero_for_each_channels_mean():
    emg = _sinusoids()
    np.testing.assert_allclose(emg_r2(emg, emg), 1.0)
    np.testing.assert_allclose(emg_r2(np.broadcast_to(emg.mean(1, keepdims=True), emg.shape),
                                      emg), 0.0, atol=1e-12)


def test_the_units_are_leaky_integrators_of_their_input_from_rest():
    # no recurrence, identity-like input weight: x_t = (1 - a) x_{t-1} + a s, so
    # x_t = s (1 - (1 - a)^(t+1)) and the rates are tanh(x_t)
    model = OpenLoopRNN(1, 2, 1, alpha=0.25, gain=0.0)
    with torch.no_grad():
        model.w_in.copy_(torch.tensor([[1.0], [-2.0]]))
    _, rates = model(speed_inputs([0.5], 4))
    x = 0.5 * (1 - 0.75 ** np.arange(1, 5))[:, None] * [1.0, -2.0]
    np.testing.assert_allclose(rates[0].detach().numpy(), np.tanh(x), rtol=1e-6)


def _state(seed):
    settings = OpenLoopSettings(n_hidden=8, n_iterations=3, seed=seed)
    model, _ = fit_openloop(SPEEDS, _sinusoids(n_time=20), SPLITS, DT, settings, ORDER)
    return model.state_dict()


def test_the_same_seed_gives_the_same_weights_and_another_seed_others():
    first, again, other = _state(0), _state(0), _state(1)
    assert all(torch.equal(first[k], again[k]) for k in first)
    assert not torch.equal(first["w_rec"], other["w_rec"])


def test_the_model_file_gives_back_the_same_network(tmp_path):
    settings = OpenLoopSettings(n_hidden=8, n_iterations=2, log_every=1)
    model, curves = fit_openloop(SPEEDS, _sinusoids(n_time=20), SPLITS, DT, settings, ORDER)
    save_openloop(tmp_path / "openloop.pt", model, settings, curves, {"session": "x"})
    loaded, state = load_openloop(tmp_path / "openloop.pt")
    np.testing.assert_array_equal(run_openloop(loaded, SPEEDS, 20)[1],
                                  run_openloop(model, SPEEDS, 20)[1])
    assert xr.Dataset.from_dict(state["curves"]).identical(curves)
    assert state["meta"] == {"session": "x"} and state["settings"]["n_hidden"] == 8


@pytest.mark.parametrize("block, field", [
    ({"n_hidden": 0}, "musim.openloop"),
    ({"tau_ms": -1.0}, "musim.openloop"),
    ({"hidden": 8}, "musim.openloop.hidden"),
])
def test_bad_settings_name_the_config_key(tmp_path, block, field):
    inputs = _session(tmp_path)
    with pytest.raises(InputError, match=rf"^config: {field}: "):
        _train(tmp_path, inputs, {"n_iterations": 1, **block})


def test_a_time_constant_below_the_bin_is_a_config_error(tmp_path):
    with pytest.raises(InputError, match=r"^config: musim.openloop.tau_ms: .*10 ms"):
        _train(tmp_path, _session(tmp_path), {"tau_ms": 5.0})


# ---------------------------------------------------------------------------------------------
# the step: the recorded session in, the network and its activity on every speed out


def _session(tmp_path, emg_nan=None, drop_emg=False):
    emg = _sinusoids(n_time=30)
    if emg_nan is not None:
        emg[emg_nan] = np.nan
    data = {"rates": (("condition", "time", "unit"), np.ones((5, 30, 4)))}
    if not drop_emg:
        data["emg"] = (("condition", "time", "emg_channel"), emg, {"units": "a.u."})
    ds = xr.Dataset(data, coords={"condition": np.arange(5),
                                  "time": ("time", np.arange(30) * DT + 0.005, {"units": "s"})})
    path = str(tmp_path / "D_cycling.nc")
    write_artifact(ds, path, attrs_for("preprocess_session", {}, []))
    return Namedlist(fromdict={"recordings": path})


def _train(tmp_path, inputs, block=None):
    outputs = Namedlist(fromdict={"model": str(tmp_path / "openloop.pt"),
                                  "activity": str(tmp_path / "openloop.nc")})
    settings = {"n_hidden": 8, "n_iterations": 4, "lr": 1e-3, "seed": 0, "log_every": 2,
                **(block or {})}
    train_openloop(inputs, outputs, {"session": "D_cycling", "openloop": settings, "code": "t",
                                     "task": {"train_speeds": [0, 2, 3],
                                              "speeds_hz": SPEEDS.tolist()}})
    return outputs


def test_the_step_writes_rates_and_emg_on_every_speed_in_the_activity_schema(tmp_path):
    outputs = _train(tmp_path, _session(tmp_path))
    ds = read_artifact(outputs.activity, dims={"rates": ("condition", "time", "unit"),
                                               "emg": ("condition", "time", "emg_channel"),
                                               "emg_r2": ("condition",),
                                               "split": ("condition",)})
    assert dict(ds.rates.sizes) == {"condition": 5, "time": 30, "unit": 8}
    assert ds.split.values.tolist() == SPLITS and ds.speed_hz.values.tolist() == SPEEDS.tolist()
    np.testing.assert_allclose(ds.time.values, np.arange(30) * DT + 0.005)
    assert ds.attrs["model"] == "openloop" and ds.attrs["rule"] == "train_openloop"
    model, state = load_openloop(outputs.model)
    np.testing.assert_allclose(run_openloop(model, SPEEDS, 30)[1], ds.rates.values)
    np.testing.assert_allclose(emg_r2(ds.emg.values, _sinusoids(n_time=30)), ds.emg_r2.values)
    assert state["meta"]["splits"] == SPLITS


@pytest.mark.parametrize("case", [{"emg_nan": (1, 3, 0)}, {"drop_emg": True}])
def test_bad_emg_stops_with_the_file_and_field_and_writes_nothing(tmp_path, case):
    inputs = _session(tmp_path, **case)
    with pytest.raises(InputError, match=rf"^{inputs.recordings}: emg: "):
        _train(tmp_path, inputs)
    assert not list(tmp_path.glob("openloop.*"))
