"""P2 controller variants: ηµSim's fit to the recorded neurons and the delay experiment."""

import numpy as np
import pandas as pd
import pytest
import xarray as xr
from sklearn.metrics import r2_score
from snakemake.iocontainers import Namedlist

from motorloop.errors import InputError
from motorloop.io.artifacts import write_artifact
from motorloop.musim.delay import delay_table
from motorloop.musim.nusim import nusim_fit_table
from motorloop.steps._common import attrs_for
from motorloop.steps.musim_variants import analyse_delay, compare_nusim
from motorloop.validation import r2_per_column

NEURAL = ("condition", "time", "unit")
SPLITS = ["train", "interpolated", "train", "extrapolated"]


def _per_neuron_r2(prediction, recorded):
    """The R² of each neuron as the ηµSim table takes it: over all (condition, time) samples."""
    return r2_per_column(recorded.reshape(-1, recorded.shape[-1]),
                         prediction.reshape(-1, prediction.shape[-1]))[0]


def test_per_neuron_r2_is_sklearns_r2_score_per_output():
    rng = np.random.default_rng(0)
    recorded = rng.normal(size=(3, 20, 4))
    prediction = recorded + rng.normal(scale=0.5, size=recorded.shape)
    np.testing.assert_allclose(
        _per_neuron_r2(prediction, recorded),
        r2_score(recorded.reshape(-1, 4), prediction.reshape(-1, 4), multioutput="raw_values"))
    flat = recorded.copy()
    flat[..., 2] = 1.0
    assert np.isnan(_per_neuron_r2(prediction, flat)[2])


def test_nusim_fit_table_scores_a_perfect_prediction_1_and_a_scaled_rotated_one_disparity_0():
    rng = np.random.default_rng(1)
    recorded = rng.normal(size=(4, 30, 3))
    rotation = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    noise = rng.normal(size=recorded.shape)
    table = nusim_fit_table({"perfect": recorded, "rotated": 2.0 * recorded @ rotation + 1.0,
                             "noise": noise}, recorded, SPLITS, ["a", "b", "c"])
    score = table.set_index(["analysis", "model", "split", "unit"])["score"]
    assert set(table.split) == {"seen", "unseen", "overall"}
    for split in ("seen", "unseen", "overall"):
        assert score["r2_mean", "perfect", split, ""] == pytest.approx(1.0)
        assert score["procrustes_disparity_pooled", "perfect", split, ""] == pytest.approx(0.0, abs=1e-12)
        # Procrustes forgives scaling, rotation and shift; R² does not
        assert score["procrustes_disparity_pooled", "rotated", split, ""] == pytest.approx(0.0, abs=1e-12)
        assert score["r2_mean", "rotated", split, ""] < 0.5
        assert score["r2_mean", "noise", split, ""] < 0
        assert score["procrustes_disparity_pooled", "noise", split, ""] > 0.5
    # the per-neuron rows are sklearn's R² of each neuron on the split's conditions
    rows = table[(table.model == "noise") & (table.analysis == "r2_per_neuron")
                 & (table.split == "seen")]
    assert rows.unit.tolist() == ["a", "b", "c"]
    seen = [0, 2]
    np.testing.assert_allclose(rows.score, r2_score(recorded[seen].reshape(-1, 3),
                                                    noise[seen].reshape(-1, 3),
                                                    multioutput="raw_values"))


def _activity(rates, state=None, splits=SPLITS, delay_steps=0, hand_offset=0.0):
    n_c, n_t, _ = rates.shape
    time = 0.005 + 0.01 * np.arange(n_t)
    target = np.zeros((n_c, n_t, 2))
    ds = xr.Dataset({"rates": (NEURAL, rates),
                     "hand": (("condition", "time", "axis"), target + [hand_offset, 0.0]),
                     "target": (("condition", "time", "axis"), target),
                     # 2 cm from every target point: holding still scores 4 cm^2
                     "hand_start": (("condition", "axis"), np.tile([0.0, 0.02], (n_c, 1))),
                     "split": ("condition", np.asarray(splits)),
                     "speed_hz": ("condition", [0.5, 1.0, 1.5, 2.0][:n_c])},
                    coords={"condition": np.arange(n_c), "time": time})
    if state is not None:
        ds["state"] = (("condition", "time", "feature"), state)
    ds.attrs.update(delay_steps=delay_steps, delay_ms=10.0 * delay_steps)
    return ds


def _state(rng, n_c=4, n_t=60, n_f=3):
    t = np.arange(n_t) * 0.01
    freq = np.array([0.5, 1.0, 1.5, 2.0])[:n_c, None, None]
    phase = rng.uniform(0, 2 * np.pi, size=(1, 1, n_f))
    return np.sin(2 * np.pi * freq * t[None, :, None] * 3 + phase)


def test_delay_table_finds_the_state_the_rnn_carries():
    rng = np.random.default_rng(2)
    state = _state(rng)
    lag = 6
    received = np.concatenate([np.repeat(state[:, :1], lag, 1), state[:, :-lag]], 1)
    mix = rng.normal(size=(3, 10))
    activity = {"present": _activity(state @ mix, state, delay_steps=lag, hand_offset=0.01),
                "delayed": _activity(received @ mix, state, delay_steps=lag)}
    table = delay_table(activity, {"present": lag, "delayed": lag},
                        {"present": "p.nc", "delayed": "d.nc"}, 1e-6)
    row = table.set_index(["controller", "split"])
    # an RNN that is a linear image of the present state predicts it, the received one less
    assert row.loc[("present", "overall"), "r2_present_state"] == pytest.approx(1.0, abs=1e-4)
    assert row.loc[("present", "overall"), "r2_received_state"] < 0.99
    assert row.loc[("delayed", "overall"), "r2_received_state"] == pytest.approx(1.0, abs=1e-4)
    assert row.loc[("delayed", "overall"), "r2_present_state"] < 0.99
    # 1 cm off the target all the time: 1 cm^2; the hand held 2 cm off: 4 cm^2
    assert row.loc[("present", "seen"), "kinematic_mse"] == pytest.approx(1.0)
    np.testing.assert_allclose(table.hold_still_mse, 4.0)
    assert row.loc[("delayed", "unseen"), "kinematic_mse"] == 0.0
    assert table.delay_ms.tolist() == [60.0] * 6


def _write(ds, path):
    write_artifact(ds, path, attrs_for("simulate_musim", {}, []))
    return str(path)


def _curves(path, eval_mse, kept_round):
    """Training curves as train_musim writes them (NaN: a round without an evaluation)."""
    ds = xr.Dataset({"eval_mse": ("round", np.asarray(eval_mse, dtype=float))},
                    coords={"round": np.arange(len(eval_mse))}, attrs={"kept_round": kept_round})
    write_artifact(ds, path, attrs_for("train_musim", {}, []))
    return str(path)


def _delay_outputs(path, name="delay"):
    return Namedlist(fromdict={"csv": str(path / f"{name}.csv"), "nc": str(path / f"{name}.nc"),
                               "summary": str(path / f"{name}_solved.rst")})


def test_analyse_delay_reads_the_delay_from_the_simulation_and_refuses_nan(tmp_path):
    rng = np.random.default_rng(3)
    state = _state(rng)
    mix = rng.normal(size=(3, 10))
    delayed = _write(_activity(state @ mix, state, delay_steps=6), tmp_path / "d.nc")
    undelayed = _write(_activity(state @ mix, state), tmp_path / "u.nc")
    nan = np.nan
    # holding still scores 4 cm^2: the delayed controller's last 3 evaluations are all above
    # it although its best (kept) one is below; µSim's last 3 are mostly below it
    curves = {"delayed_curves": _curves(tmp_path / "dc.nc", [nan, 2.0, nan, 9.0, 5.0, 30.0], 2),
              "undelayed_curves": _curves(tmp_path / "uc.nc", [50.0, 3.0, 1.0, 6.0], 4)}
    out = _delay_outputs(tmp_path)
    analyse_delay(Namedlist(fromdict={"delayed": delayed, "undelayed": undelayed, **curves}), out,
                  {"ridge_alpha": 1e-6, "last_k": 3})
    table = pd.read_csv(out.csv)
    assert table.delay_steps.tolist() == [6, 6, 6, 0, 0, 0]
    undelayed_rows = table[table.controller == "musim"]
    np.testing.assert_allclose(undelayed_rows.r2_present_state, undelayed_rows.r2_received_state)
    # the training evaluations on the rows of the training speeds, and only there
    assert table.split[table.eval_n.notna()].tolist() == ["seen", "seen"]
    seen = table[table.split == "seen"].set_index("controller")
    assert seen.loc["musim_delay", "kept_round"] == 2
    assert seen.loc["musim_delay", "eval_mse_kept"] == 2.0
    assert seen.loc["musim_delay", "eval_mse_median"] == 7.0          # 2, 9, 5, 30
    assert seen.loc["musim_delay", "eval_mse_last_k"] == pytest.approx(44 / 3, rel=1e-5)  # CSV: 6 digits
    assert seen.loc["musim_delay", "eval_below_hold_still"] == 0.0
    assert seen.loc["musim_delay", "solved"] == "no"
    assert seen.loc["musim", "eval_below_hold_still"] == pytest.approx(2 / 3, rel=1e-5)
    assert seen.loc["musim", "solved"] == "yes"
    # the caption's sentences, computed from the same numbers
    lines = open(out.summary, encoding="utf-8").read().splitlines()
    assert len(lines) == 2
    assert lines[0].startswith("- *musim_delay*: **no**: ") and "in 0 of its last 3" in lines[0]
    assert "below holding still (4 cm²)" in lines[0]
    assert lines[1].startswith("- *musim*: **yes**: ") and "in 2 of its last 3" in lines[1]
    bad = state.copy()
    bad[1, 5, 0] = np.nan
    broken = _write(_activity(state @ mix, bad, delay_steps=6), tmp_path / "bad.nc")
    with pytest.raises(InputError, match=r"bad.nc: state: 1 NaN/inf values, first at condition "
                                         r"position 1, time index 5"):
        analyse_delay(Namedlist(fromdict={"delayed": broken, "undelayed": undelayed, **curves}),
                      _delay_outputs(tmp_path, "x"), {"ridge_alpha": 1e-6, "last_k": 3})
    no_kept = _write(xr.Dataset({"eval_mse": ("round", [1.0])}), tmp_path / "nk.nc")
    with pytest.raises(InputError, match=r"nk.nc: kept_round: no kept round recorded"):
        analyse_delay(Namedlist(fromdict={"delayed": delayed, "undelayed": undelayed,
                                          **curves, "delayed_curves": no_kept}),
                      _delay_outputs(tmp_path, "x"), {"ridge_alpha": 1e-6, "last_k": 3})
    assert not list(tmp_path.glob("x*"))  # no partial output


def _session(tmp_path, rates, emg):
    n_c, n_t, _ = rates.shape
    ds = xr.Dataset({"rates": (NEURAL, rates),
                     "emg": (("condition", "time", "emg_channel"), emg)},
                    coords={"condition": np.arange(n_c), "time": 0.005 + 0.01 * np.arange(n_t)})
    write_artifact(ds, tmp_path / "D_cycling.nc", attrs_for("preprocess_session", {}, []))
    return str(tmp_path / "D_cycling.nc")


def test_compare_nusim_scores_units_that_are_the_scaled_recording_as_perfect(tmp_path):
    rng = np.random.default_rng(4)
    state = _state(rng, n_f=6)
    recorded = 20.0 + 10.0 * state[..., :5]            # 5 neurons in Hz
    train = [0, 2]
    low = recorded[train].min((0, 1))
    high = recorded[train].max((0, 1))
    units = np.concatenate([(recorded - low) / (high - low),  # the constrained units
                            rng.normal(size=state.shape[:2] + (3,))], -1)
    nusim = _write(_activity(units), tmp_path / "nusim.nc")
    musim = _write(_activity(rng.normal(size=units.shape)), tmp_path / "musim.nc")
    session = _session(tmp_path, recorded, state[..., 5:] ** 2)
    out = Namedlist(fromdict={"csv": str(tmp_path / "fit.csv"), "nc": str(tmp_path / "fit.nc")})
    params = {"nusim": {"n_units": None}, "task": {"train_speeds": train},
              "analysis": {"ridge_alpha": 5e-2}}
    compare_nusim(Namedlist(fromdict={"nusim": nusim, "musim": musim, "recordings": session}),
                  out, params)
    table = pd.read_csv(out.csv, keep_default_na=False)
    score = table.set_index(["analysis", "model", "split"]).score
    for split in ("seen", "unseen", "overall"):
        assert score["r2_mean", "nusim", split] == pytest.approx(1.0)
        assert score["r2_mean", "musim_lra", split] < 0.5
    assert len(table[(table.analysis == "r2_per_neuron") & (table.model == "emg_lra")]) == 5 * 3
    with pytest.raises(InputError, match="nusim.nc: split: .* the config's training speeds give"):
        compare_nusim(Namedlist(fromdict={"nusim": nusim, "musim": musim, "recordings": session}),
                      Namedlist(fromdict={"csv": str(tmp_path / "y.csv"),
                                          "nc": str(tmp_path / "y.nc")}),
                      {**params, "task": {"train_speeds": [0, 1]}})
    assert not (tmp_path / "y.csv").exists()
