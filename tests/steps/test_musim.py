"""P2 µSim stage steps: speed splits, the kinematics table, bad inputs, train -> simulate -> score."""

import numpy as np
import pandas as pd
import pytest
import xarray as xr
from snakemake.iocontainers import Namedlist

from motorloop.errors import InputError
from motorloop.io.artifacts import read_artifact, write_artifact
from motorloop.steps._common import attrs_for
from motorloop.steps.musim import evaluate_musim, simulate_musim, train_musim
from motorloop.musim.cycling import kinematics_table, speed_splits

SPEEDS = [0.5, 1.0, 1.5]
ENV = {"model": "arm26", "reward": "musim", "w_d": 5.0, "reward_base": 1000.0,
       "reset_pose": "on_path", "terminate_distance": 0.08, "delay_ms": 0.0, "frame_skip": 5,
       "kinematics_units": "mm", "scale": 1.0, "channels": {"hand_target_difference": True,
                                                           "task": True}}
SAC = {"n_rounds": 2, "n_envs": 2, "updates_per_round": 1, "batch_episodes": 2,
       "buffer_episodes": 4, "gamma": 0.99, "tau": 0.02, "lr": 1e-3, "init_temperature": 0.05,
       "critic": "feedforward", "n_ff": 8, "n_rnn": 8, "critic_hidden": 8, "seed": 3,
       "checkpoint_every": 1, "log_every": 1, "eval_every": 1}
TASK = {"train_speeds": [0, 2], "speeds_hz": SPEEDS}


def test_speeds_between_training_speeds_are_interpolated_and_outside_extrapolated():
    speeds = [0.5, 0.8, 1.1, 1.4, 1.7, 2.0, 2.3, 2.6]
    assert speed_splits(speeds, [1, 2, 4, 5]) == [
        "extrapolated", "train", "train", "interpolated", "train", "train", "extrapolated",
        "extrapolated"]


@pytest.mark.parametrize("train", [[0, 8], [1, 1], []])
def test_a_bad_training_speed_index_names_the_config_key(train):
    with pytest.raises(InputError, match="musim.task.train_speeds: need distinct indices"):
        speed_splits(np.arange(8) + 1.0, train)


def _run(offset_cm, start_cm):
    """Two conditions of 4 steps, the hand ``offset_cm`` off the target along x and starting
    ``start_cm`` from the target along y."""
    target = np.zeros((2, 4, 2))
    hand = target + [offset_cm / 100, 0.0]
    return xr.Dataset({"hand": (("condition", "time", "axis"), hand),
                       "target": (("condition", "time", "axis"), target),
                       "hand_start": (("condition", "axis"), np.tile([0.0, start_cm / 100],
                                                                      (2, 1)))})


def test_kinematics_table_gives_squared_offsets_in_cm2_per_speed_and_split():
    table = kinematics_table(_run(1.0, 2.0), _run(3.0, 2.0), [0.5, 2.0], ["train",
                                                                          "extrapolated"])
    assert list(zip(table.level, table.split)) == [
        ("speed", "train"), ("speed", "extrapolated"), ("split", "train"),
        ("split", "extrapolated")]
    np.testing.assert_allclose(table.trained, 1.0)
    np.testing.assert_allclose(table.hold_still, 4.0)
    np.testing.assert_allclose(table.untrained, 9.0)
    np.testing.assert_allclose(table.trained_vs_hold_still, 0.25)
    np.testing.assert_allclose(table.trained_vs_untrained, 1 / 9)
    assert table.speed_hz[:2].tolist() == [0.5, 2.0] and table.speed_hz[2:].isna().all()


def _recordings(path, nan_at=None):
    """A preprocessed cycling session: one 40 mm circle per speed, 10 ms bins, 0.3 s."""
    t = np.arange(30) * 0.01 + 0.005
    phase = 2 * np.pi * np.asarray(SPEEDS)[:, None] * (t - 0.005)
    pos = 40.0 * np.stack([np.cos(phase) - 1.0, np.sin(phase)], -1)
    if nan_at is not None:
        pos[nan_at] = np.nan
    rng = np.random.default_rng(0)
    ds = xr.Dataset({"hand_pos": (("condition", "time", "hand_pos_channel"), pos, {"units": "mm"}),
                     "rates": (("condition", "time", "unit"), rng.random((3, 30, 5)))},
                    coords={"condition": [0, 1, 2], "time": ("time", t, {"units": "s"})})
    write_artifact(ds, path, attrs_for("preprocess_session", {}, []))
    return path


def _train(tmp_path, recordings, sac=SAC, nusim=None, pretrained=None, name="musim"):
    tmp_path.mkdir(exist_ok=True)
    inputs = {"recordings": str(recordings)}
    if pretrained is not None:
        inputs["pretrained"] = str(pretrained)
    outputs = Namedlist(fromdict={"model": str(tmp_path / f"{name}.pt"),
                                  "curves": str(tmp_path / f"{name}_curves.nc")})
    train_musim(Namedlist(fromdict=inputs), outputs,
                {"session": "D_cycling", "controller": name, "env": ENV, "task": TASK,
                 "sac": sac, "nusim": nusim})
    return outputs


def test_kinematics_with_nan_stop_training_naming_the_file_and_field(tmp_path):
    path = _recordings(tmp_path / "D_cycling.nc", nan_at=(1, 7, 0))
    with pytest.raises(InputError, match=rf"{path}: hand_pos: condition 1: 1 NaN/inf values, "
                                         "first at sample 7, axis 0"):
        _train(tmp_path, path)
    assert not (tmp_path / "musim.pt").exists()


def test_an_impossible_sac_setting_names_the_config_block(tmp_path):
    path = _recordings(tmp_path / "D_cycling.nc")
    with pytest.raises(InputError, match="config: musim.sac: sac.buffer_episodes"):
        _train(tmp_path, path, {**SAC, "buffer_episodes": 1})


def test_train_simulate_evaluate_write_the_stage_outputs_and_repeat_exactly(tmp_path):
    recordings = _recordings(tmp_path / "D_cycling.nc")
    trained = _train(tmp_path, recordings)
    curves = read_artifact(trained.curves)
    assert curves.sizes["round"] == 2
    assert not list((tmp_path / "resume").glob("*.pt"))  # the running checkpoint is gone
    inputs = Namedlist(fromdict={"model": trained.model, "recordings": str(recordings)})
    params = {"session": "D_cycling", "controller": "musim", "env": ENV, "task": TASK, "seed": 3}
    activity = [tmp_path / f"activity{k}.nc" for k in range(2)]
    for path in activity:
        simulate_musim(inputs, Namedlist([str(path)]), params)
    first, second = (read_artifact(p, dims={"rates": ("condition", "time", "unit")})
                     for p in activity)
    xr.testing.assert_identical(first.drop_attrs(), second.drop_attrs())
    assert first.sizes == {"condition": 3, "time": 30, "unit": 8, "axis": 2, "muscle": 6,
                           "hand_pos_channel": 2, "feature": 3}  # hand - target (2), speed
    np.testing.assert_allclose(first.time, np.arange(30) * 0.01 + 0.005)
    assert first.split.values.tolist() == ["train", "interpolated", "train"]
    # hand_pos: the simulated hand in the recordings' frame (mm); its error is the model's
    rec = read_artifact(recordings)
    err_mm = np.linalg.norm(first.hand_pos - rec.hand_pos, axis=-1)
    np.testing.assert_allclose(err_mm, first.distance * 1000, rtol=1e-6)
    out = Namedlist(fromdict={"csv": str(tmp_path / "k.csv"), "nc": str(tmp_path / "k.nc")})
    controllers = {"musim": {"env": ENV, "sac": SAC, "nusim": None},
                   "again": {"env": ENV, "sac": SAC, "nusim": None}}
    # as Snakemake flattens expand(): activity, curves, recordings
    inputs = Namedlist([*map(str, activity), trained.curves, trained.curves, str(recordings)])
    inputs._set_name("activity", 0, 2)
    inputs._set_name("curves", 2, 4)
    inputs._set_name("recordings", 4)
    evaluate_musim(inputs, out,
                   {"controllers": controllers, "task": TASK, "last_k": 8})
    table = pd.read_csv(out.csv)
    assert table.controller.tolist() == ["musim"] * 5 + ["again"] * 5
    # the training evaluations stand on the row of the training speeds only
    evaluations = table[table.eval_n.notna()]
    assert list(zip(evaluations.controller, evaluations.level, evaluations.split)) == [
        ("musim", "split", "train"), ("again", "split", "train")]
    row = evaluations.iloc[0]
    assert row.kept_round == 2 and row.eval_n == 2 and row.eval_last_k == 2  # keep: last
    # the kept controller's evaluation is the simulation the table reports on those speeds
    # (same env, policy and seed): what makes keep: best a choice on a reported number
    assert row.eval_mse_kept == pytest.approx(row.trained, rel=1e-5)
    np.testing.assert_allclose(row.eval_mse_median, curves.eval_mse.median(), rtol=1e-5)
    np.testing.assert_allclose(row.eval_mse_last_k, curves.eval_mse.mean(), rtol=1e-5)
    below = float((curves.eval_mse < row.hold_still).mean())
    assert row.eval_below_hold_still == pytest.approx(below)
    assert row.solved == ("yes" if below > 0.5 else "no")
    assert table.solved[table.eval_n.isna()].isna().all()  # empty in the CSV
    again = table[table.controller == "again"].drop(columns=["controller", "row"])
    table = table[table.controller == "musim"].drop(columns=["controller", "row"])
    pd.testing.assert_frame_equal(table, again.set_index(table.index))  # same activity, same scores
    assert table.split.tolist() == ["train", "interpolated", "train", "train", "interpolated"]
    assert np.isfinite(table[["trained", "hold_still", "untrained"]].values).all()
    expected = (first.distance ** 2).mean("time").values * 1e4
    np.testing.assert_allclose(table.trained[:3], expected, rtol=1e-5)


def test_a_killed_training_resumes_from_its_checkpoint_and_ends_as_an_uninterrupted_one(
        tmp_path, kill_sac_training, caplog):
    import torch

    recordings = _recordings(tmp_path / "D_cycling.nc")
    whole = _train(tmp_path / "whole", recordings)
    kill_sac_training.at(1)
    with pytest.raises(kill_sac_training.error):
        _train(tmp_path / "resumed", recordings)
    assert len(list((tmp_path / "resumed/resume").glob("musim-*.pt"))) == 1
    kill_sac_training.off()
    with caplog.at_level("INFO", logger="motorloop"):
        resumed = _train(tmp_path / "resumed", recordings)
    assert "resumed from" in caplog.text and "at round 1" in caplog.text
    a, b = (torch.load(o.model, weights_only=True)["agent"]["policy"] for o in (whole, resumed))
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def test_a_killed_training_rerun_with_more_rounds_continues_from_its_checkpoint(
        tmp_path, kill_sac_training, caplog):
    recordings = _recordings(tmp_path / "D_cycling.nc")
    kill_sac_training.at(1)
    with pytest.raises(kill_sac_training.error):
        _train(tmp_path / "run", recordings)
    kill_sac_training.off()
    with caplog.at_level("INFO", logger="motorloop"):  # another step size: a fresh start
        _train(tmp_path / "run", recordings, sac={**SAC, "lr": SAC["lr"] / 2})
    assert "resumed from" not in caplog.text
    caplog.clear()
    with caplog.at_level("INFO", logger="motorloop"):
        _train(tmp_path / "run", recordings, sac={**SAC, "n_rounds": SAC["n_rounds"] + 1})
    assert "resumed from" in caplog.text and "at round 1" in caplog.text


# --- ηµSim and committed controllers -------------------------------------------------------------

def test_nusim_targets_scale_each_neuron_to_0_1_over_the_training_speeds(tmp_path):
    from motorloop.musim.nusim import nusim_targets

    rates = xr.DataArray(np.arange(3 * 4 * 2, dtype=float).reshape(3, 4, 2),
                         dims=("condition", "time", "unit"))
    rates[..., 1] *= -2.0
    scaled = nusim_targets(xr.Dataset({"rates": rates}), [0, 2], None, "rec.nc")
    train = scaled.isel(condition=[0, 2])
    np.testing.assert_allclose(train.min(("condition", "time")), 0.0)
    np.testing.assert_allclose(train.max(("condition", "time")), 1.0)
    # mapped back with low/high, the scaled rates are the recording again (test speed too)
    back = scaled.attrs["low"] + (scaled.attrs["high"] - scaled.attrs["low"]) * scaled.values
    np.testing.assert_allclose(back, rates.values)
    assert nusim_targets(xr.Dataset({"rates": rates}), [0, 2], 1, "rec.nc").sizes["unit"] == 1
    with pytest.raises(InputError, match="config: musim.nusim.n_units: 3 units, the recording "
                                         "rec.nc has 2"):
        nusim_targets(xr.Dataset({"rates": rates}), [0, 2], 3, "rec.nc")
    flat = rates.copy()
    flat[..., 0] = 1.0
    with pytest.raises(InputError, match=r"rec.nc: rates: units \[0\] do not vary"):
        nusim_targets(xr.Dataset({"rates": flat}), [0, 2], None, "rec.nc")


def test_nusim_training_ties_the_first_units_to_the_recorded_neurons(tmp_path, caplog):
    recordings = _recordings(tmp_path / "D_cycling.nc")
    with caplog.at_level("INFO", logger="motorloop"):
        trained = _train(tmp_path, recordings, nusim={"n_units": None}, name="nusim")
    assert "RNN units 0-4 follow the 5 recorded neurons" in caplog.text
    curves = read_artifact(trained.curves)
    assert (curves.loss_nusim.dropna("round") > 0).all()
    with pytest.raises(InputError, match=r"config: musim.nusim.n_units: 5 recorded neurons .* "
                                         r"the 4 RNN units"):
        _train(tmp_path / "small", recordings, {**SAC, "n_rnn": 4}, nusim={"n_units": None})


def test_a_committed_controller_is_taken_as_it_is_and_only_with_the_same_settings(tmp_path):
    recordings = _recordings(tmp_path / "D_cycling.nc")
    trained = _train(tmp_path / "here", recordings)
    loaded = _train(tmp_path / "loaded", recordings, pretrained=trained.model)
    assert open(loaded.model, "rb").read() == open(trained.model, "rb").read()
    xr.testing.assert_identical(read_artifact(loaded.curves).drop_attrs(),
                                read_artifact(trained.curves).drop_attrs())
    with pytest.raises(InputError, match=rf"{trained.model}: settings.lr: trained with 0.001, "
                                         "this run has 0.0003; train it here"):
        _train(tmp_path / "other", recordings, {**SAC, "lr": 3e-4}, pretrained=trained.model)
    with pytest.raises(InputError, match=rf"{trained.model}: meta.nusim: trained with None"):
        _train(tmp_path / "other", recordings, nusim={"n_units": None}, pretrained=trained.model)
    assert not (tmp_path / "other" / "musim.pt").exists()
