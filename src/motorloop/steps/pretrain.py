"""Steps of the P1 stage: train every model, evaluate it, compare it with the monkeys, tabulate.

Each step reads its inputs, calls one function of :mod:`motorloop.pretrain` (controllers,
evaluation, similarity, tables, figures) and writes its outputs. Which models exist, and what
each starts from, is :mod:`motorloop.pretrain.registry`; the rules pass one model's
:class:`~motorloop.pretrain.registry.ModelSpec` as ``params["spec"]``. The steps that run a
model (train, evaluate, simulate) run it on ``params["device"]`` (config ``device``, checked by
:func:`motorloop.device.resolve_device` before anything is written). Seeds come from
:func:`motorloop.steps._common.seed_for`: per model, per test set, per recorded task.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

import pandas as pd
import xarray as xr

from motorloop.io.artifacts import read_artifact, write_artifact, write_table
from motorloop.steps._common import attrs_for, seed_for
from motorloop.pretrain.registry import ModelSpec

# the steps, one per rule
__all__ = [
    "compare_model_monkey",
    "evaluate_behaviour",
    "make_activity_stats",
    "make_dr_table",
    "make_dsa_co_table",
    "make_family_table",
    "make_reverse_table",
    "make_table3",
    "make_table4",
    "plot_pretrain_fig3",
    "plot_pretrain_fig4",
    "plot_pretrain_fig5",
    "plot_pretrain_fig6",
    "plot_pretrain_fig7",
    "simulate_activity",
    "train_group",
    "train_model",
]

log = logging.getLogger("motorloop")


# ---------------------------------------------------------------------------------------------
# reading


def _spec(params) -> ModelSpec:
    return ModelSpec(**params["spec"])


def _model_seed(spec: ModelSpec) -> int:
    """The seed of a model's initial weights and of its batch stream."""
    return seed_for(spec.seed, spec.name)


def _load_model(path, spec: ModelSpec, params):
    """The trained model of a rule's input, on the config's device."""
    from motorloop.device import resolve_device
    from motorloop.pretrain.controllers import load_model

    device = resolve_device(params["device"])
    return load_model(path, spec, params["model"], _model_seed(spec), device)


def _comparisons(paths) -> dict[str, xr.Dataset]:
    """Model-vs-monkey comparison artifacts by model name."""
    out = {}
    for path in paths:
        ds = read_artifact(path, dims={"score": ("session",)}, attrs=("model", "method"))
        out[ds.attrs["model"]] = ds
    return out


def _comparisons_by_method(inputs) -> dict[str, dict[str, xr.Dataset]]:
    """The comparisons of a rule's ``dsa`` and ``cca`` inputs, by method and model name."""
    from motorloop.pretrain.tables import METHODS

    return {method: _comparisons(inputs[method]) for method in METHODS}


def _monkey_pairs(path) -> pd.DataFrame:
    return read_artifact(path, attrs=("method",)).to_dataframe()


def _activity(path):
    return read_artifact(path, dims={"rates": ("condition", "time", "unit")})


def _behaviour(path):
    return read_artifact(path, dims={"endpoint_error": ("condition",)}, attrs=("model",))


# ---------------------------------------------------------------------------------------------
# models


def _resume_path(group_file, params) -> Path:
    """The running checkpoint of :func:`train_group`, named by a hash of the rule's parameters.

    The device is left out of the hash: checkpoints hold CPU tensors and every batch is drawn
    on the CPU, so a job killed on a GPU resumes on any device.
    """
    from motorloop.io.artifacts import sha256_of_params

    settings = {k: v for k, v in params.items() if k != "device"}
    return Path(group_file).parent / "resume" / (
        f"{Path(group_file).stem}-{sha256_of_params(settings)[:12]}.pt")


def train_group(inputs, outputs, params):
    """Train one group of P1 models together (stacked; pretraining, from scratch or
    fine-tuning) with resumable checkpoints.

    ``params["members"]`` holds each model's spec and task settings; a model starts from its
    committed checkpoint (input ``pretrained_<model>``, trained ``pretrained_batches``
    further), from its parent (``parent_<model>``) or afresh. The running checkpoint lives
    beside the output under a name that hashes the rule's parameters: a killed job resumes from
    it when rerun with the same settings (Snakemake removes the incomplete output, not this
    file), and a changed setting starts afresh.
    """
    from motorloop.device import resolve_device
    from motorloop.pretrain.controllers import (check_pretrained, checkpoint_meta,
                                                group_options, load_parent, new_controller,
                                                training_member)
    from motorloop.train.supervised import train_group as train_stacked

    device = resolve_device(params["device"])
    model, training = params["model"], params["training"]
    resume = _resume_path(outputs.group, params)
    resume.parent.mkdir(parents=True, exist_ok=True)
    members, specs = [], []
    for name, member in params["members"].items():
        spec = ModelSpec(**member["spec"])
        controller = new_controller(spec, model, _model_seed(spec)).to(device)
        meta = checkpoint_meta(spec, model, member["tasks"])
        start = None
        if inputs.get(f"pretrained_{name}"):
            start = check_pretrained(inputs[f"pretrained_{name}"], controller, meta)
        elif spec.parent and not resume.is_file():
            load_parent(controller, inputs[f"parent_{name}"], spec)
        members.append(training_member(spec, controller, member["tasks"], training,
                                       model["dt_s"], _model_seed(spec), meta, start))
        specs.append(spec)
    n_batches = params["n_batches"]
    if members[0].start is not None:
        n_batches = int(members[0].start["batch"]) + params["pretrained_batches"]
        log.info("committed checkpoints, %d more batches", params["pretrained_batches"])
    options, loss_options = group_options(training, n_batches, specs[0].trainable)
    log.info("training %d model(s) together on %s: %s", len(members), device,
             ", ".join(m.name for m in members))
    train_stacked(members, options, loss_options, checkpoint=resume)
    os.replace(resume, outputs.group)


def train_model(inputs, outputs, params):
    """One model of its training group's file: its checkpoint and its training curves."""
    from motorloop.train.supervised import load_group, save_checkpoint

    spec = _spec(params)
    trained = load_group(inputs.group)[spec.name]
    save_checkpoint(outputs.model, trained.checkpoint)
    curves = trained.curves
    curves.attrs.update(model=spec.name, task=spec.task, parent=spec.parent or "",
                        group=Path(inputs.group).stem)
    write_artifact(curves, outputs.curves, attrs_for("train_model", params, inputs))
    if curves.sizes["batch"]:
        log.info("%s: final loss %.4g after %d batches", spec.name,
                 float(curves["loss"][-1]), curves.sizes["batch"])


def evaluate_behaviour(inputs, outputs, params):
    """Noise-free reaches of one model on its test sets: endpoint error, tracking, paths."""
    from motorloop.pretrain.evaluation import behaviour_on_test_sets
    from motorloop.pretrain.registry import behaviour_test_sets

    spec = _spec(params)
    controller = _load_model(inputs.model, spec, params)
    test_sets = {name: seed_for(params["seed"], name) for name in behaviour_test_sets(spec)}
    result = behaviour_on_test_sets(controller, spec, test_sets, params["tasks"],
                                    params["evaluation"], params["model"]["dt_s"])
    write_artifact(result, outputs[0], attrs_for("evaluate_behaviour", params, inputs))


def simulate_activity(inputs, outputs, params):
    """RNN activity of one model on the recorded task, in the recordings' schema."""
    from motorloop.pretrain.evaluation import recorded_task_activity

    spec = _spec(params)
    controller = _load_model(inputs.model, spec, params)
    ds = recorded_task_activity(controller, spec, params["tasks"], params["evaluation"],
                                params["model"]["dt_s"],
                                seed_for(params["seed"], spec.comparison_task))
    write_artifact(ds, outputs[0], attrs_for("simulate_activity", params, inputs))
    log.info("%s: activity %s on %s", spec.name, dict(ds["rates"].sizes), spec.comparison_task)


def compare_model_monkey(inputs, outputs, params):
    """CCA or DSA between one model's activity and every recorded session of its task."""
    from motorloop.pretrain.similarity import model_vs_sessions

    sessions = {path: _activity(path) for path in inputs.sessions}
    ds = model_vs_sessions(params["method"], _activity(inputs.activity), sessions,
                           params["options"])
    write_artifact(ds, outputs[0], attrs_for("compare_model_monkey", params, inputs))


# ---------------------------------------------------------------------------------------------
# tables


def _training(inputs):
    """The training curves and the behaviour of a table's models, by model name."""
    curves = {ds.attrs["model"]: ds
              for ds in (read_artifact(p, attrs=("model",)) for p in inputs.curves)}
    return curves, {ds.attrs["model"]: ds for ds in map(_behaviour, inputs.behaviour)}


def make_table3(inputs, outputs, params):
    """Table 3: CCA-AUC model vs monkey per session, Delta to the monkey's cross-session
    baseline, Holm, Friedman; each row's training budget and endpoint error."""
    from motorloop.pretrain.tables import table3, with_training

    rows = list(params["rows"])
    table = table3(_monkey_pairs(inputs.monkey_pairs), _comparisons(inputs.models),
                   rows, params["bootstrap"], params["statistics"],
                   pairs_file=inputs.monkey_pairs, model_files=inputs.models)
    table = with_training(table, "model", {row: [row] for row in rows}, *_training(inputs))
    write_table(table, outputs.csv, outputs.nc, attrs_for("make_table3", params, inputs))
    _log_near_alpha("Table 3", table)
    log.info("Table 3:\n%s", table[["mean", "delta", "p_text", "p_holm_text", "batches",
                                    "endpoint_error_cm"]].to_dataframe())


def make_table4(inputs, outputs, params):
    """Table 4: RTT DSA per row over seeds, Delta to the best row with Holm, Kruskal-Wallis."""
    from motorloop.pretrain.tables import table4, with_training

    table = table4(_comparisons(inputs.models), params["rows"], params["bootstrap"],
                   params["statistics"])
    table = with_training(table, "row", params["rows"], *_training(inputs))
    write_table(table, outputs.csv, outputs.nc, attrs_for("make_table4", params, inputs))
    _log_near_alpha("Table 4", table)
    log.info("Table 4 (delta to %s):\n%s", table.attrs["reference_row"],
             table[["mean", "ci_low", "ci_high", "delta", "p_holm_text", "batches",
                    "endpoint_error_cm"]].to_dataframe())


def make_dsa_co_table(inputs, outputs, params):
    """DSA of P1's model types on the CO recordings per monkey (Friedman), and every pair of
    model types (Delta, raw and Holm p)."""
    from motorloop.pretrain.tables import dsa_co_tables

    types, pairs = dsa_co_tables(_comparisons(inputs), list(params["models"]),
                                 params["bootstrap"], params["statistics"], model_files=inputs)
    attrs = attrs_for("make_dsa_co_table", params, inputs)
    write_table(types, outputs.csv, outputs.nc, attrs)
    write_table(pairs, outputs.pairs_csv, outputs.pairs_nc, attrs)
    _log_near_alpha("DSA pairs", pairs)
    log.info("DSA on centre-out:\n%s", types[["mean", "friedman_chi2"]].to_dataframe())


def _log_near_alpha(name: str, table: xr.Dataset) -> None:
    """Warn of the decisions of a table that its bootstrap's Monte-Carlo error could flip."""
    near = table["near_alpha"] | table["near_alpha_holm"]
    if near.any():
        log.warning("%s: %d decision(s) within %g Monte-Carlo SE of alpha = %g (near_alpha, "
                    "near_alpha_holm): another bootstrap seed may decide them otherwise; raise "
                    "n_boot", name, int(near.sum()), table.attrs["near_alpha_se"],
                    table.attrs["alpha"])


def make_family_table(inputs, outputs, params):
    """Model families on the CO recordings: mean DSA and CC-AUC, Kruskal-Wallis, and every pair
    of families (Mann-Whitney U, Holm)."""
    from motorloop.pretrain.tables import family_pairs, family_table

    comparisons = _comparisons_by_method(inputs)
    table, pairs = family_table(comparisons), family_pairs(comparisons, params["alpha"])
    attrs = attrs_for("make_family_table", params, inputs)
    write_table(table, outputs.csv, outputs.nc, attrs)
    write_table(pairs, outputs.pairs_csv, outputs.pairs_nc, attrs)
    log.info("families:\n%s\npairs:\n%s", table.to_dataframe(),
             pairs[["delta", "p", "p_holm"]].to_dataframe())


def make_dr_table(inputs, outputs, params):
    """DR models against the DR recording: DSA score and CC-AUC per model and session."""
    from motorloop.pretrain.tables import dr_table

    table = dr_table(_comparisons_by_method(inputs))
    write_table(table, outputs.csv, outputs.nc, attrs_for("make_dr_table", params, inputs))
    log.info("DR:\n%s", table.to_dataframe())


def make_activity_stats(inputs, outputs, params):
    """Activity statistics of every model and every recorded session: roughness, PCA spectrum,
    dynamic range, silent and saturated units (issue 22)."""
    from motorloop.pretrain.tables import activity_table

    activities = {path: _activity(path) for path in [*inputs.models, *inputs.sessions]}
    table = activity_table(activities, params["options"], params["n_pcs"])
    write_table(table, outputs.csv, outputs.nc, attrs_for("make_activity_stats", params, inputs))
    log.info("activity statistics:\n%s", table[["kind", "roughness", "top3_variance",
                                                 "dynamic_range"]].to_dataframe())


def make_reverse_table(inputs, outputs, params):
    """Reverse transfer on the CO recordings (P1 §3.4), per model and monkey."""
    from motorloop.pretrain.tables import reverse_table

    table = reverse_table(_comparisons_by_method(inputs), params["models"])
    write_table(table, outputs.csv, outputs.nc, attrs_for("make_reverse_table", params, inputs))
    log.info("reverse transfer:\n%s", table.to_dataframe())


# ---------------------------------------------------------------------------------------------
# figures


def _draw(plot, data, outputs, params, inputs):
    """Write the plot data and the figure that ``plot`` (``plot_figN``) draws from them.

    Each step passes its own drawing function, so that its code version reaches only that
    function (motorloop.code_version), not every figure of the paper."""
    from motorloop.figures.style import save_figure

    name = plot.__name__.removeprefix("plot_")
    write_artifact(data, outputs.data, attrs_for(f"plot_p1_{name}", params, inputs))
    save_figure(plot(data), outputs.png)


def plot_pretrain_fig3(inputs, outputs, params):
    """Fig. 3: SR reaches, tracking and endpoint error per density and test set, PCA."""
    from motorloop.pretrain.figures import fig3_data, plot_fig3

    behaviours = {ds.attrs["model"]: ds for ds in map(_behaviour, inputs.behaviour)}
    _draw(plot_fig3, fig3_data(behaviours, _activity(inputs.activity)), outputs, params, inputs)


def plot_pretrain_fig4(inputs, outputs, params):
    """Fig. 4: CO zero-shot of SR Dense, its jPCA, CCA curves and AUCs of the Table 3 rows
    (the Monkey row: each session against the monkey's other sessions)."""
    from motorloop.compare import compare
    from motorloop.pretrain.figures import fig4_data, plot_fig4
    from motorloop.pretrain.tables import monkey_baseline

    activity = _activity(inputs.activity)
    jpca, _ = compare("jpca", activity["rates"], **params["jpca"])
    monkey = {s: v.to_numpy() for s, v in monkey_baseline(_monkey_pairs(inputs.monkey_pairs),
                                                          inputs.monkey_pairs).items()}
    data = fig4_data(_behaviour(inputs.behaviour), activity, jpca,
                     _comparisons(inputs.comparisons), monkey,
                     read_artifact(inputs.table3, dims={v: ("monkey", "model") for v in
                                                        ("mean", "ci_low", "ci_high")},
                                   attrs=("confidence_level",)),
                     read_artifact(inputs.activity_stats,
                                   dims={v: ("source",) for v in ("roughness", "top3_variance",
                                                                  "kind", "task", "group")}))
    _draw(plot_fig4, data, outputs, params, inputs)


def plot_pretrain_fig5(inputs, outputs, params):
    """Fig. 5: CC-AUC against model size."""
    from motorloop.pretrain.figures import fig5_data, plot_fig5

    _draw(plot_fig5, fig5_data(_comparisons(inputs), params["sizes"]), outputs, params, inputs)


def plot_pretrain_fig6(inputs, outputs, params):
    """Fig. 6: RTT trajectories and velocity profiles."""
    from motorloop.pretrain.figures import fig6_data, plot_fig6

    _draw(plot_fig6, fig6_data(_behaviour(inputs[0])), outputs, params, inputs)


def plot_pretrain_fig7(inputs, outputs, params):
    """Fig. 7: DR trajectories, velocity profiles, CCA curves and AUCs."""
    from motorloop.pretrain.figures import fig7_data, plot_fig7

    data = fig7_data(_behaviour(inputs.behaviour), _comparisons(inputs.comparisons),
                     params["test_set"])
    _draw(plot_fig7, data, outputs, params, inputs)
