"""The P1 rule steps on tiny settings: committed-checkpoint starts, bad input, Table 3."""

import copy

import numpy as np
import pandas as pd
import pytest
import torch
import xarray as xr
import yaml
from snakemake.iocontainers import Namedlist
from tests.conftest import ROOT

from motorloop.errors import InputError
from motorloop.io.artifacts import provenance, write_artifact
from motorloop.steps import pretrain as steps
from motorloop.pretrain.registry import model_specs, task_settings


def _named(**groups):
    """A Namedlist laid out as Snakemake lays out a rule's input: flat, lists under one name."""
    named = Namedlist()
    for name, value in groups.items():
        start = len(named)
        named.extend(value if isinstance(value, list) else [value])
        named._set_name(name, start, len(named) if isinstance(value, list) else None)
    return named


def _p1():
    p1 = yaml.safe_load((ROOT / "config.yaml").read_text())["pretrain"]
    p1["model"]["n_units"] = 12
    p1["tasks"]["densities"] = {"dense": 35.0}
    return p1


def _train_params(p1, name, n_batches):
    spec = model_specs(p1)[name]
    training = copy.deepcopy(p1["training"])
    training["tasks"][spec.task] = {"n_batches": n_batches, "batch_size": 4}
    training["checkpoint_every"] = 1
    return {"spec": vars(spec).copy(), "model": p1["model"], "training": training,
            "tasks": task_settings(spec, p1["tasks"]), "pretrained_batches": 0, "device": "cpu",
            "code": "test"}


def _train(tmp_path, params, tag, **inputs):
    out = Namedlist(fromdict={"model": str(tmp_path / f"{tag}.pt"),
                              "curves": str(tmp_path / f"{tag}_curves.nc")})
    steps.train_model(_named(**inputs), out, params)
    return torch.load(out.model, weights_only=True)


def test_a_committed_checkpoint_continues_exactly_where_it_stopped(tmp_path):
    p1 = _p1()
    straight = _train(tmp_path, _train_params(p1, "sr_dense", 3), "straight")
    _train(tmp_path, _train_params(p1, "sr_dense", 1), "first")
    params = _train_params(p1, "sr_dense", 0)
    params["pretrained_batches"] = 2
    continued = _train(tmp_path, params, "continued", pretrained=str(tmp_path / "first.pt"))
    assert continued["batch"] == straight["batch"] == 3
    for name, tensor in straight["model"].items():
        assert torch.equal(tensor, continued["model"][name]), name
    assert continued["curves"]["loss"] == straight["curves"]["loss"]


def test_a_committed_checkpoint_of_another_shape_or_setting_is_refused(tmp_path):
    p1 = _p1()
    _train(tmp_path, _train_params(p1, "sr_dense", 1), "small")
    bigger = _p1()
    bigger["model"]["n_units"] = 16
    with pytest.raises(InputError, match=r"small\.pt: model: .*shape"):
        _train(tmp_path, _train_params(bigger, "sr_dense", 0), "big",
               pretrained=str(tmp_path / "small.pt"))
    noisier = _p1()
    noisier["model"]["sigma_rec"] = 0.3
    with pytest.raises(InputError, match=r"small\.pt: meta\.model"):
        _train(tmp_path, _train_params(noisier, "sr_dense", 0), "noisy",
               pretrained=str(tmp_path / "small.pt"))


def test_fine_tuning_keeps_the_parent_rnn_and_trains_the_task_net(tmp_path):
    p1 = _p1()
    parent = _train(tmp_path, _train_params(p1, "sr_dense", 1), "sr_dense")
    child = _train(tmp_path, _train_params(p1, "co_tuned", 2), "co_tuned",
                   parent=str(tmp_path / "sr_dense.pt"))
    rnn = [k for k in parent["model"] if k.startswith("rnn.")]
    assert rnn and all(torch.equal(parent["model"][k], child["model"][k]) for k in rnn)
    assert not torch.equal(parent["model"]["task_net.output.weight"],
                           child["model"]["task_net.output.weight"])


def test_centre_out_targets_out_of_reach_are_one_config_error(tmp_path):
    p1 = _p1()
    p1["tasks"]["co_single"]["radii_m"] = [0.5]
    with pytest.raises(InputError, match=r"config: pretrain\.tasks\.co_single: .*outside"):
        _train(tmp_path, _train_params(p1, "co_single", 1), "co")


def _rates(path, n_units, subject, session, seed=0):
    rng = np.random.default_rng(seed)
    ds = xr.Dataset({"rates": (("condition", "time", "unit"), rng.normal(size=(8, 30, n_units)))},
                    coords={"time": np.arange(30) * 0.01})
    ds.attrs.update(subject=subject, session=session, model=session, family="SR")
    write_artifact(ds, path, provenance("test"))
    return str(path)


def test_a_recording_with_fewer_than_ten_units_is_refused(tmp_path):
    inputs = _named(activity=_rates(tmp_path / "model.nc", 20, "model", "m"),
                    sessions=[_rates(tmp_path / "few.nc", 6, "C", "C_co_1")])
    out = [str(tmp_path / "out.nc")]
    with pytest.raises(InputError, match=r"few\.nc: rates: 6 units, at least 10"):
        steps.compare_model_monkey(inputs, out, {"method": "cca", "options": {}})
    assert not (tmp_path / "out.nc").exists()


def _scores(path, model, sessions, scores):
    ds = xr.Dataset({"score": ("session", scores), "subject": ("session", [s[0] for s in sessions])},
                    coords={"session": sessions})
    ds.attrs.update(model=model, method="cca", family="SR")
    write_artifact(ds, path, provenance("test"))
    return str(path)


def test_table3_deltas_are_paired_against_the_monkey_row(tmp_path):
    sessions = {"C": ["C_1", "C_2", "C_3"], "M": ["M_1", "M_2", "M_3"]}
    rng = np.random.default_rng(1)
    pair_scores = {(a, b): rng.uniform(6, 8) for a in sessions["C"] for b in sessions["M"]}
    pairs = xr.Dataset({"a": ("pair", [a for a, _ in pair_scores]),
                        "b": ("pair", [b for _, b in pair_scores]),
                        "subject_a": ("pair", ["C"] * 9), "subject_b": ("pair", ["M"] * 9),
                        "score": ("pair", list(pair_scores.values()))})
    pairs.attrs["method"] = "cca"
    write_artifact(pairs, tmp_path / "pairs.nc", provenance("test"))
    monkey = {s: np.mean([v for (a, b), v in pair_scores.items() if s in (a, b)])
              for s in sessions["C"] + sessions["M"]}
    offsets = {"better": 0.5, "close": 0.2, "worse": -1.0}
    models = [_scores(tmp_path / f"{m}.nc", m, sessions["C"] + sessions["M"],
                      [monkey[s] + d for s in sessions["C"] + sessions["M"]])
              for m, d in offsets.items()]
    out = Namedlist(fromdict={"csv": str(tmp_path / "t3.csv"), "nc": str(tmp_path / "t3.nc")})
    steps.make_table3(_named(monkey_pairs=str(tmp_path / "pairs.nc"), models=models), out,
                      {"rows": list(offsets), "bootstrap": {"n_boot": 200, "confidence_level": 0.95,
                                                            "seed": 0}})
    table = xr.load_dataset(out.nc)
    for monkey_name in ("C", "M"):
        row = table.sel(monkey=monkey_name)
        for model, delta in offsets.items():
            assert float(row["delta"].sel(model=model)) == pytest.approx(delta)
        assert float(row["mean"].sel(model="monkey")) == pytest.approx(
            np.mean([monkey[s] for s in sessions[monkey_name]]))
        # constant offsets: every bootstrap delta has the observed sign, so p = 0, which with
        # 200 resamples means p < 2 / 200; Holm over 3 rows then means p_holm < 3 x 2 / 200
        assert np.all(row["p"].sel(model=list(offsets)).values == 0.0)
        assert np.all(row["p_holm"].sel(model=list(offsets)).values == 0.0)
        assert float(row["p_min"]) == 0.01 and float(row["p_holm_min"]) == pytest.approx(0.03)
        assert set(row["p_text"].sel(model=list(offsets)).values) == {"< 0.01"}
        assert set(row["p_holm_text"].sel(model=list(offsets)).values) == {"< 0.03"}
        assert float(row["delta"].sel(model="monkey")) == 0.0
        assert float(row["p"].sel(model="monkey")) == 1.0
        assert str(row["p_text"].sel(model="monkey").values) == "1"
        assert str(row["p_holm_text"].sel(model="monkey").values) == ""  # not in the family
        assert int(row["n_sessions"]) == 3
    csv = pd.read_csv(out.csv)
    assert set(csv.p_text[csv.model != "monkey"]) == {"< 0.01"} and (csv.p_min == 0.01).all()


def test_table4_p_below_the_resolution_is_printed_as_a_bound(tmp_path):
    # scores per seed (one RTT session): sr_dense always below scratch, sr_sparse equal to it
    seeds = {"sr_dense": [0.10, 0.12, 0.11], "sr_sparse": [0.50, 0.55, 0.52],
             "scratch": [0.50, 0.55, 0.52]}
    paths, rows = [], {}
    for row, scores in seeds.items():
        rows[row] = [f"rtt_{row}_{seed}" for seed in range(len(scores))]
        paths += [_scores(tmp_path / f"{name}.nc", name, ["I_rtt"], [score])
                  for name, score in zip(rows[row], scores)]
    out = Namedlist(fromdict={"csv": str(tmp_path / "t4.csv"), "nc": str(tmp_path / "t4.nc")})
    steps.make_table4(_named(comparisons=paths), out, {
        "rows": rows, "bootstrap": {"n_boot": 500, "confidence_level": 0.95, "seed": 0}})
    table = xr.load_dataset(out.nc)
    assert float(table["p"].sel(row="sr_dense")) == 0.0  # every resampled delta is negative
    assert float(table["p_min"]) == 2 / 500
    assert str(table["p_text"].sel(row="sr_dense").values) == "< 0.004"
    assert str(table["p_text"].sel(row="sr_sparse").values) == "1"  # the same scores: delta 0


def test_reverse_transfer_table_averages_each_monkeys_sessions(tmp_path):
    sessions = ["C_1", "C_2", "M_1", "M_2", "M_3"]
    subjects = ["C", "C", "M", "M", "M"]
    scores = {("dsa", "co_from_dr_multi"): [0.08, 0.10, 0.09, 0.07, 0.11],
              ("dsa", "co_tuned"): [0.04, 0.06, 0.05, 0.05, 0.05],
              ("cca", "co_from_dr_multi"): [5.0, 6.0, 4.0, 5.0, 6.0],
              ("cca", "co_tuned"): [7.0, 7.5, 7.0, 7.0, 7.0]}
    paths = {"dsa": [], "cca": []}
    for (method, model), values in scores.items():
        ds = xr.Dataset({"subject": ("session", subjects), "score": ("session", values)},
                        coords={"session": sessions})
        ds.attrs.update(model=model, method=method)
        path = tmp_path / f"{model}_{method}.nc"
        write_artifact(ds, path, provenance("test"))
        paths[method].append(str(path))
    out = Namedlist(fromdict={"csv": str(tmp_path / "r.csv"), "nc": str(tmp_path / "r.nc")})
    steps.make_reverse_table(_named(**paths), out, {
        "models": {"reverse": ["co_from_dr_multi"], "reference": ["co_tuned"]}})
    table = xr.load_dataset(out.nc)
    # a dict: `method` is also a keyword of .sel
    row = table.sel({"model": "co_from_dr_multi", "monkey": "M", "method": "dsa"})
    assert float(row["mean"]) == pytest.approx(0.09)
    assert float(row["sd"]) == pytest.approx(0.02)
    assert int(row["n_sessions"]) == 3 and str(row["role"].values) == "reverse"
    reference = table.sel({"model": "co_tuned", "monkey": "C", "method": "cca"})
    assert float(reference["mean"]) == 7.25 and str(reference["role"].values) == "reference"
