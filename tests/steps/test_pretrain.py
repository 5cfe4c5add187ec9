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
from motorloop.train.supervised import curves_dataset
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
    """The train_group rule's parameters for a group of one model."""
    spec = model_specs(p1)[name]
    training = copy.deepcopy(p1["training"])
    training["tasks"][spec.task] = {"n_batches": n_batches, "batch_size": 4}
    training["checkpoint_every"] = 1
    return {"members": {name: {"spec": vars(spec).copy(),
                               "tasks": task_settings(spec, p1["tasks"])}},
            "model": p1["model"], "training": training, "n_batches": n_batches,
            "pretrained_batches": 0, "device": "cpu", "code": "test"}


def _train(tmp_path, params, tag, pretrained=None, parent=None):
    """Train the group of ``params`` and unpack its model, as the two rules do; the model's
    checkpoint."""
    (name, member), = params["members"].items()
    inputs = {}
    if pretrained:
        inputs[f"pretrained_{name}"] = pretrained
    if parent:
        inputs[f"parent_{name}"] = parent
    group = Namedlist(fromdict={"group": str(tmp_path / "groups" / f"{tag}.pt")})
    steps.train_group(Namedlist(fromdict=inputs), group, params)
    out = Namedlist(fromdict={"model": str(tmp_path / f"{tag}.pt"),
                              "curves": str(tmp_path / f"{tag}_curves.nc")})
    steps.train_model(Namedlist(fromdict={"group": group.group}), out,
                      {"spec": member["spec"], "code": "test"})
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


def _scores(path, model, sessions, scores, method="cca", family="SR"):
    ds = xr.Dataset({"score": ("session", scores), "subject": ("session", [s[0] for s in sessions])},
                    coords={"session": sessions})
    ds.attrs.update(model=model, method=method, family=family)
    write_artifact(ds, path, provenance("test"))
    return str(path)


BOOTSTRAP = {"n_boot": 200, "confidence_level": 0.95, "seed": 0}
STATISTICS = {"alpha": 0.05, "near_alpha_se": 2.0}
SESSIONS = {"C": ["C_1", "C_2", "C_3"], "M": ["M_1", "M_2", "M_3"]}


def _pairs_file(path, pair_scores):
    """A ``cca_pairs.nc`` as compare_session_pairs writes it."""
    pairs = xr.Dataset({"a": ("pair", [a for a, _ in pair_scores]),
                        "b": ("pair", [b for _, b in pair_scores]),
                        "subject_a": ("pair", [a[0] for a, _ in pair_scores]),
                        "subject_b": ("pair", [b[0] for _, b in pair_scores]),
                        "score": ("pair", list(pair_scores.values()))})
    pairs.attrs["method"] = "cca"
    write_artifact(pairs, path, provenance("test"))
    return str(path)


def _training_files(tmp_path, models, batches=4, trials=8):
    """Training curves and behaviour files of ``models``: ``batches`` batches of ``trials``
    trials each; endpoint errors 1, 2, 3 cm on the own task's test set (median 2 cm) and 50 cm
    on another test set, which the tables must leave out."""
    curves, behaviour = [], []
    for model in models:
        path = tmp_path / f"{model}_curves.nc"
        write_artifact(curves_dataset({"loss": [1.0] * batches, "n_trials": [trials] * batches,
                                       "wall_s": list(range(batches))}, {"model": model}),
                       path, provenance("test"))
        curves.append(str(path))
        ds = xr.Dataset({"endpoint_error": ("condition", [0.01, 0.02, 0.03, 0.5]),
                         "test_set": ("condition", ["own", "own", "own", "other"])})
        ds.attrs.update(model=model, own_test_set="own")
        path = tmp_path / f"{model}_behaviour.nc"
        write_artifact(ds, path, provenance("test"))
        behaviour.append(str(path))
    return {"curves": curves, "behaviour": behaviour}


def _table3_outputs(tmp_path):
    return Namedlist(fromdict={"csv": str(tmp_path / "t3.csv"), "nc": str(tmp_path / "t3.nc")})


def test_table3_deltas_are_paired_against_each_monkeys_own_baseline(tmp_path):
    rng = np.random.default_rng(1)
    everyone = SESSIONS["C"] + SESSIONS["M"]
    pair_scores = {(a, b): rng.uniform(6, 8) for i, a in enumerate(everyone)
                   for b in everyone[i + 1:]}
    pairs = _pairs_file(tmp_path / "pairs.nc", pair_scores)
    monkey = {s: np.mean([v for (a, b), v in pair_scores.items()
                          if s in (a, b) and a[0] == b[0]]) for s in everyone}
    offsets = {"better": 0.5, "close": 0.2, "worse": -1.0}
    models = [_scores(tmp_path / f"{m}.nc", m, everyone, [monkey[s] + d for s in everyone])
              for m, d in offsets.items()]
    out = _table3_outputs(tmp_path)
    steps.make_table3(_named(monkey_pairs=pairs, models=models,
                             **_training_files(tmp_path, offsets, batches=5)), out,
                      {"rows": list(offsets), "bootstrap": BOOTSTRAP, "statistics": STATISTICS})
    table = xr.load_dataset(out.nc)
    # each model row shows its budget and its median error on its own task's test set
    assert table["batches"].sel(model=list(offsets)).values.tolist() == [5, 5, 5]
    assert table["trials_per_batch"].sel(model="better") == 8
    assert table["endpoint_error_cm"].sel(model="close") == pytest.approx(2.0)
    assert np.isnan(table["batches"].sel(model="monkey"))
    for monkey_name in ("C", "M"):
        row = table.sel(monkey=monkey_name)
        for model, delta in offsets.items():
            assert float(row["delta"].sel(model=model)) == pytest.approx(delta)
        assert float(row["mean"].sel(model="monkey")) == pytest.approx(
            np.mean([monkey[s] for s in SESSIONS[monkey_name]]))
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
        # p = 0 keeps the Monte-Carlo SE of p_min = 0.01 (0.007): far enough below alpha for the
        # raw decisions, not for Holm's first threshold 0.05 / 3, so 200 resamples are too few
        assert not row["near_alpha"].any()
        assert row["near_alpha_holm"].sel(model=list(offsets)).all()
    csv = pd.read_csv(out.csv)
    assert set(csv.p_text[csv.model != "monkey"]) == {"< 0.01"} and (csv.p_min == 0.01).all()
    assert {"p_mc_se", "near_alpha", "near_alpha_holm"} <= set(csv.columns)
    # the two monkeys' baselines are their own, so they differ
    assert csv[csv.model == "monkey"]["mean"].nunique() == 2


def test_table3_refuses_a_monkey_with_one_session_and_writes_nothing(tmp_path):
    pairs = _pairs_file(tmp_path / "pairs.nc", {("C_1", "C_2"): 7.0, ("C_1", "M_1"): 5.0,
                                                ("C_2", "M_1"): 5.5})
    model = _scores(tmp_path / "sr.nc", "sr_dense", ["C_1", "C_2", "M_1"], [7.0, 7.1, 7.2])
    out = _table3_outputs(tmp_path)
    with pytest.raises(InputError, match=r"pairs\.nc: subject_a: monkey M has one session"):
        steps.make_table3(_named(monkey_pairs=pairs, models=[model],
                                 **_training_files(tmp_path, ["sr_dense"])), out,
                          {"rows": ["sr_dense"], "bootstrap": BOOTSTRAP,
                           "statistics": STATISTICS})
    assert not (tmp_path / "t3.nc").exists() and not (tmp_path / "t3.csv").exists()


def test_table4_measures_from_the_best_row_and_prints_p_below_the_resolution(tmp_path):
    # scores per seed (one RTT session): sr_dense lowest (the best row), sr_sparse equal to
    # scratch and always above it
    seeds = {"sr_dense": [0.10, 0.12, 0.11], "sr_sparse": [0.50, 0.55, 0.52],
             "scratch": [0.50, 0.55, 0.52]}
    paths, rows = [], {}
    for row, scores in seeds.items():
        rows[row] = [f"rtt_{row}_{seed}" for seed in range(len(scores))]
        paths += [_scores(tmp_path / f"{name}.nc", name, ["I_rtt"], [score])
                  for name, score in zip(rows[row], scores)]
    out = Namedlist(fromdict={"csv": str(tmp_path / "t4.csv"), "nc": str(tmp_path / "t4.nc")})
    names = [name for row in rows.values() for name in row]
    steps.make_table4(_named(models=paths, **_training_files(tmp_path, names)), out, {
        "rows": rows, "bootstrap": {"n_boot": 500, "confidence_level": 0.95, "seed": 0},
        "statistics": STATISTICS})
    table = xr.load_dataset(out.nc)
    assert table.attrs["reference_row"] == "sr_dense"
    assert float(table["delta"].sel(row="scratch")) == pytest.approx(0.52333 - 0.11, abs=1e-4)
    # every resampled delta is positive: p < 2 / 500, p_holm < 2 x 2 / 500 (two other rows)
    assert float(table["p"].sel(row="scratch")) == 0.0
    assert float(table["p_min"]) == 2 / 500
    assert str(table["p_text"].sel(row="sr_sparse").values) == "< 0.004"
    assert str(table["p_holm_text"].sel(row="scratch").values) == "< 0.008"
    assert str(table["p_text"].sel(row="sr_dense").values) == "1"  # the reference itself
    assert str(table["p_holm_text"].sel(row="sr_dense").values) == ""
    assert set(table["batches"].values) == {4} and set(table["endpoint_error_cm"].values) == {2.0}


def test_a_table_row_whose_models_trained_for_different_budgets_is_refused(tmp_path):
    rows = {"sr_dense": ["rtt_a", "rtt_b"], "scratch": ["rtt_c", "rtt_d"]}
    paths = [_scores(tmp_path / f"{name}.nc", name, ["I_rtt"], [0.1 * k])
             for k, name in enumerate(sum(rows.values(), []))]
    files = _training_files(tmp_path, ["rtt_a", "rtt_c", "rtt_d"])
    (tmp_path / "b").mkdir()
    files_b = _training_files(tmp_path / "b", ["rtt_b"], batches=9)
    inputs = _named(models=paths, curves=files["curves"] + files_b["curves"],
                    behaviour=files["behaviour"] + files_b["behaviour"])
    out = Namedlist(fromdict={"csv": str(tmp_path / "t4.csv"), "nc": str(tmp_path / "t4.nc")})
    with pytest.raises(ValueError, match="row sr_dense: .*different budgets"):
        steps.make_table4(inputs, out, {"rows": rows, "bootstrap": BOOTSTRAP,
                                        "statistics": STATISTICS})
    assert not (tmp_path / "t4.nc").exists()


def test_the_dsa_co_step_writes_the_model_types_and_their_pairs(tmp_path):
    everyone = SESSIONS["C"] + SESSIONS["M"]
    models = {"sr_dense": 0.03, "sr_sparse": 0.05, "co_single": 0.08, "co_from_dr_multi": 0.09}
    rng = np.random.default_rng(0)
    paths = [_scores(tmp_path / f"{m}_dsa.nc", m, everyone,
                     list(offset + rng.normal(0, 0.003, len(everyone))), method="dsa",
                     family=m[:2].upper())
             for m, offset in models.items()]
    out = Namedlist(fromdict={k: str(tmp_path / f"{k}.{k.rsplit('_', 1)[-1]}")
                              for k in ("csv", "nc", "pairs_csv", "pairs_nc")})
    steps.make_dsa_co_table(paths, out, {"models": list(models), "bootstrap": BOOTSTRAP,
                                         "statistics": STATISTICS})
    types, pairs = pd.read_csv(out.csv), pd.read_csv(out.pairs_csv)
    assert len(types) == 2 * len(models) and set(types.monkey) == {"C", "M"}
    assert types.groupby("monkey").friedman_chi2.nunique().eq(1).all()
    assert {"family", "ci_low", "ci_high", "friedman_p_chi2", "friedman_f_id"} <= set(types)
    assert len(pairs) == 2 * 6 and (pairs.p_holm >= pairs.p - 1e-12).all()
    assert {"model_a", "model_b", "delta", "p", "p_holm", "p_mc_se"} <= set(pairs)
    assert xr.load_dataset(out.pairs_nc).attrs["rule"] == "make_dsa_co_table"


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
