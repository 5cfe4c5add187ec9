"""Steps of the P1 stage: train every model, evaluate it, compare it with the monkeys, tabulate.

Which models exist, and what each starts from, is :mod:`motorloop.pretrain.registry`; the rules
pass one model's :class:`~motorloop.pretrain.registry.ModelSpec` as ``params["spec"]``. The
steps that run a model (train, evaluate, simulate) run it on ``params["device"]`` (config
``device``, checked by :func:`motorloop.device.resolve_device` before anything is written).
"""

from __future__ import annotations

import contextlib
import logging
import os
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from motorloop.errors import InputError
from motorloop.io.artifacts import read_artifact, write_artifact, write_table
from motorloop.steps._common import across_subject_means, attrs_for, seed_for
from motorloop.pretrain.registry import ModelSpec

# the steps, one per rule
__all__ = [
    "compare_model_monkey",
    "evaluate_behaviour",
    "make_dr_table",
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
    "train_model",
]

log = logging.getLogger("motorloop")


# ---------------------------------------------------------------------------------------------
# building blocks shared by the steps


def _spec(params) -> ModelSpec:
    return ModelSpec(**params["spec"])


def _controller(spec: ModelSpec, model: dict):
    from motorloop.models.controller import build_controller

    rnn_options = {"frac_exc": model["frac_exc"], "tau": model["tau_s"], "dt": model["dt_s"],
                   "sigma_rec": model["sigma_rec"], "noise_scaling": model["noise_scaling"],
                   "spectral_radius": model["spectral_radius"],
                   "b_out_init": model["b_out_init"], "h0_std": model["h0_std"],
                   "enforce_dale": model["enforce_dale"]}
    return build_controller(n_units=spec.n_units, n_task_inputs=spec.n_task_inputs,
                            task_hidden=model["task_hidden"], task_outputs=model["task_outputs"],
                            seed=seed_for(spec.seed, spec.name), rnn_options=rnn_options,
                            env_options={"feedback_noise": model["feedback_noise"]})


@contextlib.contextmanager
def _layout_error(key):
    """A task builder's ValueError (e.g. targets out of reach) becomes one config error."""
    try:
        yield
    except InputError:
        raise
    except ValueError as exc:
        raise InputError("config", key, str(exc)) from exc


def _co_conditions(layout, key="p1.tasks.co_single"):
    from motorloop.tasks.reaching import center_out_conditions

    with _layout_error(key):
        return center_out_conditions(
            centres_joint_deg=[tuple(c) for c in layout["centres_joint_deg"]],
            radii=tuple(layout["radii_m"]), n_directions=layout["n_directions"],
            reach_duration_s=layout["reach_s"])


def _dr_conditions(layout, key):
    from motorloop.tasks.reaching import double_reach_conditions

    with _layout_error(key):
        return double_reach_conditions(
            centres_joint_deg=[tuple(c) for c in layout["centres_joint_deg"]],
            radii=tuple(layout["radii_m"]),
            angle_intervals_deg=tuple(layout["angle_intervals_deg"]),
            reach_duration_s=layout["reach_s"])


def _grid_conditions(tasks, density, dt):
    from motorloop.tasks.reaching import grid_conditions

    with _layout_error("p1.tasks.densities"):
        return grid_conditions(tasks["densities"][density], speeds=tuple(tasks["speeds_m_s"]),
                               distance_range=tuple(tasks["distance_range_m"]),
                               shoulder_range_deg=tuple(tasks["shoulder_range_deg"]),
                               elbow_range_deg=tuple(tasks["elbow_range_deg"]), dt=dt)


def _timing(timing, dt, delay=None, gap_s=0.0):
    from motorloop.tasks.reaching import Timing

    return Timing(dt=dt, target_on_s=tuple(timing["target_on_s"]),
                  delay_s=tuple(timing["delay_s"] if delay is None else delay),
                  gap_s=gap_s, hold_s=timing["hold_s"])


def _sampler(spec: ModelSpec, tasks: dict, block: dict, dt: float):
    """``sample_batch(rng)`` of the model's training task (P1 §2.2, Table 2)."""
    from motorloop.tasks.reaching import make_batch, rtt_conditions

    size = block["batch_size"]
    if spec.task == "rtt":
        rtt = tasks["rtt"]
        # RTT has no delay: the next target appears when the current one is reached
        timing = _timing(tasks["timing"], dt, delay=(0.0, 0.0), gap_s=rtt["gap_s"])
        n = size or 1

        def sample(rng):
            conditions = rtt_conditions(n, rng, n_targets=rtt["n_targets"],
                                        distance_range=tuple(rtt["distance_range_m"]),
                                        speed=rtt["speed_m_s"], dt=dt)
            return make_batch(conditions, timing, rng)
        return sample
    if spec.task == "grid":
        conditions, catch = _grid_conditions(tasks, spec.density, dt), tasks["catch_fraction"]
    elif spec.task.startswith("co"):
        conditions = _co_conditions(tasks[spec.task], f"p1.tasks.{spec.task}")
        catch = tasks["catch_fraction"]
    else:
        conditions, catch = _dr_conditions(tasks[spec.task], f"p1.tasks.{spec.task}"), 0.0
    timing = _timing(tasks["timing"], dt)

    def sample(rng):
        index = None if size is None else rng.integers(0, len(conditions), size)
        return make_batch(conditions, timing, rng, index=index, catch_fraction=catch)
    return sample


def _load_parent(controller, path, spec: ModelSpec):
    """Start from the parent's RNN, and from its task net where the shapes agree."""
    from motorloop.train.supervised import load_checkpoint

    state = load_checkpoint(path)["model"]
    parts = ["rnn"]
    own = controller.task_net.state_dict()
    theirs = {k[len("task_net."):]: v for k, v in state.items() if k.startswith("task_net.")}
    if all(k in theirs and theirs[k].shape == v.shape for k, v in own.items()):
        parts.append("task_net")
    try:
        controller.load_model_state_dict(state, parts=parts, source=str(path))
    except ValueError as exc:
        raise InputError(path, "model", str(exc)) from exc
    log.info("%s starts from %s (%s)", spec.name, path, " and ".join(parts))


def _check_pretrained(path, controller, meta: dict) -> dict:
    """A committed checkpoint, which must be a model of the same shape, settings and seed."""
    from motorloop.train.supervised import load_checkpoint

    try:
        state = load_checkpoint(path, controller)
    except ValueError as exc:
        raise InputError(path, "model", str(exc)) from exc
    theirs = state.get("meta", {})
    for key in ("model", "task", "seed"):
        if theirs.get(key) != meta[key]:
            raise InputError(path, f"meta.{key}", f"the checkpoint was trained with "
                             f"{theirs.get(key)!r}, this run has {meta[key]!r}; retrain it "
                             "(remove it from p1.pretrained) or use matching settings")
    return state


def load_model(path, spec: ModelSpec, model: dict, device="cpu"):
    """A trained controller from a model file of :func:`train_model`, on ``device``."""
    from motorloop.train.supervised import load_checkpoint

    controller = _controller(spec, model)
    try:
        state = load_checkpoint(path, controller)
    except ValueError as exc:
        raise InputError(path, "model", str(exc)) from exc
    controller.load_model_state_dict(state["model"], source=str(path))
    return controller.to(device).eval()


# ---------------------------------------------------------------------------------------------
# steps


def _resume_path(model_file, spec: ModelSpec, params) -> Path:
    """The running checkpoint of :func:`train_model`, named by a hash of the rule's parameters.

    The device is left out of the hash: checkpoints hold CPU tensors and every batch is drawn
    on the CPU, so a job killed on a GPU resumes on any device.
    """
    from motorloop.io.artifacts import sha256_of_params

    settings = {k: v for k, v in params.items() if k != "device"}
    return Path(model_file).parent / "resume" / (
        f"{spec.name}-{sha256_of_params(settings)[:12]}.pt")


def train_model(inputs, outputs, params):
    """Train one P1 model (pretraining, from scratch or fine-tuning) with resumable checkpoints.

    The running checkpoint lives beside the output under a name that hashes the rule's
    parameters: a killed job resumes from it when rerun with the same settings (Snakemake
    removes the incomplete output, not this file), and a changed setting starts afresh.
    """
    import torch

    from motorloop.device import resolve_device
    from motorloop.train.supervised import LossOptions, LossWeights, TrainOptions, train

    device = resolve_device(params["device"])
    spec, model, training = _spec(params), params["model"], params["training"]
    block = training["tasks"][spec.task]
    controller = _controller(spec, model).to(device)
    meta = {"model": model, "task": params["tasks"], "seed": spec.seed,
            "name": spec.name}
    resume = _resume_path(outputs.model, spec, params)
    resume.parent.mkdir(parents=True, exist_ok=True)
    log.info("%s: training on %s", spec.name, device)
    n_batches = block["n_batches"]
    if inputs.get("pretrained"):
        committed = _check_pretrained(inputs.pretrained, controller, meta)
        if not resume.is_file():
            shutil.copyfile(inputs.pretrained, resume)
        n_batches = committed["batch"] + params["pretrained_batches"]
        log.info("%s: committed checkpoint %s, %d more batches", spec.name, inputs.pretrained,
                 params["pretrained_batches"])
    elif inputs.get("parent") and not resume.is_file():
        _load_parent(controller, inputs.parent, spec)
    options = TrainOptions(n_batches=n_batches, lr=training["lr"],
                           grad_clip=training["grad_clip"], trainable=spec.trainable,
                           seed=seed_for(spec.seed, spec.name),
                           checkpoint_every=training["checkpoint_every"])
    curves = train(controller, _sampler(spec, params["tasks"], block, model["dt_s"]), options,
                   LossWeights(**training["weights"][spec.loss_key]),
                   LossOptions(position_window=training["position_window"],
                               muscle=training["muscle_loss"]),
                   checkpoint=resume, meta=meta)
    if not resume.is_file():  # nothing to train (0 batches): the fresh model is the result
        from motorloop.train.supervised import save_checkpoint

        optimizer = torch.optim.Adam(controller.parameters(), lr=training["lr"])
        save_checkpoint(resume, controller, optimizer, 0, {}, options, meta)
    os.replace(resume, outputs.model)
    curves.attrs.update(model=spec.name, task=spec.task, parent=spec.parent or "")
    write_artifact(curves, outputs.curves, attrs_for("train_model", params, inputs))
    if curves.sizes["batch"]:
        log.info("%s: final loss %.4g after %d batches", spec.name,
                 float(curves["loss"][-1]), curves.sizes["batch"])


def _test_conditions(name: str, tasks: dict, evaluation: dict, dt: float, seed: int,
                     timing_block: dict):
    """Conditions (and the timing, from ``timing_block``) of one test set, drawn with ``seed``
    where random."""
    from motorloop.tasks.reaching import (
        cartesian_grid_conditions,
        double_reach_turn_conditions,
        random_conditions,
        rtt_conditions,
    )

    timing = _timing(timing_block, dt)
    rng = np.random.default_rng(seed)
    if name in ("cartesian", "random"):
        pairs = {"speeds": tuple(tasks["speeds_m_s"]),
                 "distance_range": tuple(tasks["distance_range_m"]), "dt": dt}
    if name == "grid":
        return _grid_conditions(tasks, "dense", dt), timing
    if name == "cartesian":
        return cartesian_grid_conditions(evaluation["cartesian_spacing_m"], **pairs), timing
    if name == "random":
        return random_conditions(evaluation["n_random"], rng, **pairs), timing
    if name == "co":
        return _co_conditions(tasks["co_single"]), timing
    if name == "dr":
        d = evaluation["dr_conditions"]
        with _layout_error("p1.evaluation.dr_conditions"):
            return double_reach_turn_conditions(
                tuple(d["centre_joint_deg"]), d["radius_m"], d["n_directions"],
                tuple(d["separations_deg"]), d["reach_s"]), timing
    if name == "rtt":
        rtt = tasks["rtt"]
        conditions = rtt_conditions(evaluation["rtt_sequences"], rng, n_targets=rtt["n_targets"],
                                    distance_range=tuple(rtt["distance_range_m"]),
                                    speed=rtt["speed_m_s"], dt=dt)
        return conditions, _timing(timing_block, dt, delay=(0.0, 0.0), gap_s=rtt["gap_s"])
    raise ValueError(f"unknown test set {name!r}")


def evaluate_behaviour(inputs, outputs, params):
    """Noise-free reaches of one model on its test sets: endpoint error, tracking, paths.

    The trials have the training timing (``p1.tasks.timing``), so the endpoint error is the
    distance during the hold the model was trained for."""
    from motorloop.device import resolve_device
    from motorloop.train.evaluate import behaviour
    from motorloop.pretrain.registry import behaviour_test_sets

    device = resolve_device(params["device"])
    spec, model = _spec(params), params["model"]
    controller = load_model(inputs.model, spec, model, device)
    parts = []
    for name in behaviour_test_sets(spec):
        conditions, timing = _test_conditions(name, params["tasks"], params["evaluation"],
                                              model["dt_s"], seed_for(params["seed"], name),
                                              params["tasks"]["timing"])
        ds = behaviour(controller, conditions, timing, seed=seed_for(params["seed"], name),
                       paths=True)
        log.info("%s on %s (%d conditions): median endpoint error %.2f cm, path correlation "
                 "%.3f", spec.name, name, len(conditions), 100 * ds.attrs["median_endpoint_error_m"],
                 ds.attrs["median_trajectory_cc"])
        parts.append(ds.assign_coords(test_set=("condition", [name] * len(conditions))))
    result = xr.concat(parts, dim="condition", join="outer", combine_attrs="drop")
    result.attrs.update(model=spec.name, family=spec.family, task=spec.task)
    write_artifact(result, outputs[0], attrs_for("evaluate_behaviour", params, inputs))


def simulate_activity(inputs, outputs, params):
    """RNN activity of one model on the recorded task, in the recordings' schema.

    CO and DR: noise-free trials aligned to movement onset on the recordings' time grid. RTT:
    sequences aligned to the first target's onset and cropped to the shortest, as the recorded
    RTT trials are.
    """
    from motorloop.device import resolve_device
    from motorloop.train.evaluate import activity, check_activity

    device = resolve_device(params["device"])
    spec, model, evaluation = _spec(params), params["model"], params["evaluation"]
    controller = load_model(inputs.model, spec, model, device)
    task = spec.comparison_task
    seed = seed_for(params["seed"], task)
    conditions, timing = _test_conditions(task, params["tasks"], evaluation, model["dt_s"], seed,
                                          evaluation["timing"])
    common = {"seed": seed, "step_s": evaluation["step_s"],
              "onset_threshold": evaluation["onset_threshold"]}
    if task == "rtt":
        shortest = float(conditions.durations.sum(1).min()) + timing.hold_s
        ds = activity(controller, conditions, timing, window_s=(0.0, shortest), onset="go",
                      **common)
    else:
        ds = activity(controller, conditions, timing,
                      window_s=tuple(evaluation["windows_s"][task]), **common)
    check_activity(ds, source=spec.name)
    ds.attrs.update(model=spec.name, family=spec.family, task=task, session=spec.name,
                    subject="model")
    write_artifact(ds, outputs[0], attrs_for("simulate_activity", params, inputs))
    log.info("%s: activity %s on %s", spec.name, dict(ds["rates"].sizes), task)


def compare_model_monkey(inputs, outputs, params):
    """CCA or DSA between one model's activity and every recorded session of its task."""
    from motorloop.compare import compare
    from motorloop.train.evaluate import check_activity

    method = params["method"]
    model = read_artifact(inputs.activity, dims={"rates": ("condition", "time", "unit")})
    rows = []
    for path in inputs.sessions:
        session = read_artifact(path, dims={"rates": ("condition", "time", "unit")})
        try:
            check_activity(session, source=str(path))
        except ValueError as exc:
            raise InputError(path, "rates", str(exc).split(": ", 1)[-1]) from exc
        a, b = model["rates"], session["rates"]
        if method == "cca" and (a.sizes["condition"], a.sizes["time"]) != (
                b.sizes["condition"], b.sizes["time"]):
            raise InputError(path, "rates", f"CCA pairs conditions and times: the model has "
                             f"{a.sizes['condition']} x {a.sizes['time']}, the session "
                             f"{b.sizes['condition']} x {b.sizes['time']}")
        # conditions pair by position (labels differ between model and recording)
        unlabel = lambda x: x.reset_coords(drop=True).drop_vars(["condition", "unit"],
                                                                errors="ignore")
        result, summary = compare(method, unlabel(a), unlabel(b), **params["options"])
        row = {"subject": session.attrs["subject"],
               "score": summary["auc"] if method == "cca" else summary["score"]}
        if method == "cca":
            row["canonical_correlation"] = result["canonical_correlation"].values
        rows.append((session.attrs["session"], row))
        log.info("%s %s vs %s: %.4f", method, model.attrs["model"], rows[-1][0],
                 row["score"])
    names = [name for name, _ in rows]
    ds = xr.Dataset({"subject": ("session", [r["subject"] for _, r in rows]),
                     "score": ("session", [r["score"] for _, r in rows])},
                    coords={"session": names})
    if method == "cca":
        ds["canonical_correlation"] = (("session", "cc"),
                                       np.stack([r["canonical_correlation"] for _, r in rows]))
        ds = ds.assign_coords(cc=np.arange(1, ds.sizes["cc"] + 1))
    ds.attrs.update(method=method, model=model.attrs["model"], family=model.attrs["family"])
    write_artifact(ds, outputs[0], attrs_for("compare_model_monkey", params, inputs))


# ---------------------------------------------------------------------------------------------
# tables


def _comparisons(paths) -> dict[str, xr.Dataset]:
    """Model-vs-monkey comparison artifacts by model name."""
    out = {}
    for path in paths:
        ds = read_artifact(path, dims={"score": ("session",)}, attrs=("model", "method"))
        out[ds.attrs["model"]] = ds
    return out


def _monkey_block(subject, sessions, monkey_row, comparisons, rows, bootstrap):
    """Table 3 for one monkey: paired bootstrap against the Monkey row, Holm, Friedman."""
    from motorloop.stats.bootstrap import p_text, paired_bootstrap
    from motorloop.stats.rank_tests import friedman, holm

    values = xr.DataArray(
        np.stack([monkey_row.loc[sessions].to_numpy()]
                 + [comparisons[m]["score"].sel(session=sessions).values for m in rows]),
        dims=("model", "session"), coords={"model": ["monkey", *rows], "session": sessions})
    table = paired_bootstrap(values, values.sel(model="monkey", drop=True), dim="session",
                             **bootstrap)
    corrected = holm(table["p"].sel(model=list(rows)), dim="model")
    table["p_holm"] = corrected["p_holm"].reindex(model=table.model)
    table["reject_holm"] = corrected["reject"].reindex(model=table.model, fill_value=False)
    # Holm multiplies the smallest raw p by the number of rows m, so a raw p < p_min leaves an
    # adjusted p < m * p_min: that is the resolution of p_holm
    table["p_holm_min"] = min(1.0, len(rows) * float(table["p_min"]))
    table["p_text"] = p_text(table["p"], float(table["p_min"]))
    table["p_holm_text"] = p_text(table["p_holm"], float(table["p_holm_min"]))
    test = friedman(values, treatment_dim="model", block_dim="session")
    for name in ("chi2", "p_chi2", "f_id", "p_f_id"):
        table[f"friedman_{name}"] = test[name]
    table["n_sessions"] = len(sessions)
    return table.drop_vars("session", errors="ignore").expand_dims(monkey=[subject])


def make_table3(inputs, outputs, params):
    """Table 3: CCA-AUC model vs monkey per session, bootstrap CIs, Delta to the Monkey row
    (paired over sessions) with raw and Holm p, Friedman (Iman-Davenport) over all rows."""
    pairs = read_artifact(inputs.monkey_pairs, attrs=("method",)).to_dataframe()
    monkey_rows = across_subject_means(pairs)
    comparisons = _comparisons(inputs.models)
    rows = list(params["rows"])
    blocks = []
    for subject, monkey_row in monkey_rows.items():
        sessions = sorted(monkey_row.index)
        missing = [m for m in rows
                   if not set(sessions) <= set(comparisons[m]["session"].values)]
        if missing:
            raise InputError(inputs.models[rows.index(missing[0])], "session",
                             f"no comparison with every session of monkey {subject}")
        blocks.append(_monkey_block(subject, sessions, monkey_row, comparisons, rows,
                                    params["bootstrap"]))
    if not blocks:
        raise InputError(inputs.monkey_pairs, "subject_a", "Table 3 needs sessions of at least "
                         "two monkeys")
    table = xr.concat(blocks, dim="monkey")
    table.attrs.update(score="CC-AUC (CC1..CC10)", reference_row="monkey",
                       p="raw two-sided paired bootstrap p; p_holm over the model rows; "
                       "p = 0 means p < p_min (p_holm < p_holm_min), as p_text and p_holm_text "
                       "print it")
    write_table(table, outputs.csv, outputs.nc, attrs_for("make_table3", params, inputs))
    log.info("Table 3:\n%s", table[["mean", "delta", "p_text", "p_holm_text"]].to_dataframe())


def _seed_scores(comparisons, names) -> np.ndarray:
    # one score per seed: the mean over the recorded sessions of the task (P1: one RTT session)
    return np.array([float(comparisons[n]["score"].mean()) for n in names])


def make_table4(inputs, outputs, params):
    """Table 4: RTT DSA per row (mean over seeds, bootstrap CI), Delta to scratch (unpaired),
    Kruskal-Wallis across the rows."""
    from motorloop.stats.bootstrap import p_text, unpaired_bootstrap
    from motorloop.stats.rank_tests import kruskal_wallis

    comparisons = _comparisons(inputs)
    rows = params["rows"]
    scores = {row: _seed_scores(comparisons, names) for row, names in rows.items()}
    n_seeds = min(len(v) for v in scores.values())
    values = xr.DataArray(np.stack([scores[r][:n_seeds] for r in rows]), dims=("row", "seed"),
                          coords={"row": list(rows)})
    table = unpaired_bootstrap(values, values.sel(row="scratch", drop=True), dim="seed",
                               **params["bootstrap"])
    test = kruskal_wallis(scores)
    table["p_text"] = p_text(table["p"], float(table["p_min"]))
    table["kruskal_h"], table["kruskal_p"] = test["h"], test["p"]
    table["n_seeds"] = n_seeds
    table.attrs.update(score="DSA angular score vs the RTT recording (lower = more similar)",
                       reference_row="scratch",
                       p="two-sided unpaired bootstrap p; p = 0 means p < p_min, as p_text "
                       "prints it")
    write_table(table, outputs.csv, outputs.nc, attrs_for("make_table4", params, inputs))
    log.info("Table 4:\n%s", table[["mean", "ci_low", "ci_high", "p_text"]].to_dataframe())


def make_family_table(inputs, outputs, params):
    """Model families on the CO recordings: mean DSA and CC-AUC per family over (model, session)
    scores, and Kruskal-Wallis across the families."""
    from motorloop.stats.rank_tests import kruskal_wallis

    parts = []
    for method in ("dsa", "cca"):
        comparisons = _comparisons(inputs[method])
        groups: dict[str, list] = {}
        for ds in comparisons.values():
            groups.setdefault(ds.attrs["family"], []).extend(ds["score"].values.tolist())
        test = kruskal_wallis(groups)
        parts.append(xr.Dataset(
            {"mean": ("family", [np.mean(groups[f]) for f in test["group"].values]),
             "n": ("family", test["n"].values), "kruskal_h": test["h"],
             "kruskal_p": test["p"]},
            coords={"family": test["group"].values}).expand_dims(method=[method]))
    table = xr.concat(parts, dim="method")
    write_table(table, outputs.csv, outputs.nc, attrs_for("make_family_table", params, inputs))
    log.info("families:\n%s", table.to_dataframe())


def make_dr_table(inputs, outputs, params):
    """DR models against the DR recording: DSA score and CC-AUC per model and session."""
    rows = []
    for method in ("dsa", "cca"):
        for name, ds in _comparisons(inputs[method]).items():
            for session in ds["session"].values:
                rows.append({"model": name, "session": str(session), "method": method,
                             "score": float(ds["score"].sel(session=session))})
    frame = pd.DataFrame(rows).set_index(["model", "session", "method"])
    table = xr.Dataset.from_dataframe(frame)
    write_table(table, outputs.csv, outputs.nc, attrs_for("make_dr_table", params, inputs))
    log.info("DR:\n%s", frame)


def make_reverse_table(inputs, outputs, params):
    """Reverse transfer on the CO recordings (P1 §3.4): DSA score and CC-AUC of the DR RNNs
    tuned on centre-out and of the SR references, averaged over each monkey's sessions."""
    roles = {name: role for role, names in params["models"].items() for name in names}
    rows = []
    for method in ("dsa", "cca"):
        for name, ds in _comparisons(inputs[method]).items():
            for subject in sorted(set(ds["subject"].values.tolist())):
                scores = ds["score"].values[ds["subject"].values == subject]
                rows.append({"model": name, "monkey": subject, "method": method,
                             "role": roles[name], "mean": float(np.mean(scores)),
                             "sd": float(np.std(scores, ddof=1)) if scores.size > 1 else np.nan,
                             "n_sessions": int(scores.size)})
    frame = pd.DataFrame(rows).set_index(["model", "monkey", "method"])
    table = xr.Dataset.from_dataframe(frame)
    write_table(table, outputs.csv, outputs.nc, attrs_for("make_reverse_table", params, inputs))
    log.info("reverse transfer:\n%s", frame)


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


def _behaviour(path):
    return read_artifact(path, dims={"endpoint_error": ("condition",)}, attrs=("model",))


def _activity(path):
    return read_artifact(path, dims={"rates": ("condition", "time", "unit")})


def plot_pretrain_fig3(inputs, outputs, params):
    """Fig. 3: SR reaches, tracking and endpoint error per density and test set, PCA."""
    from motorloop.pretrain.figures import fig3_data, plot_fig3

    behaviours = {ds.attrs["model"]: ds for ds in map(_behaviour, inputs.behaviour)}
    _draw(plot_fig3, fig3_data(behaviours, _activity(inputs.activity)), outputs, params, inputs)


def plot_pretrain_fig4(inputs, outputs, params):
    """Fig. 4: CO zero-shot of SR Dense, its jPCA, CCA curves and AUCs of the Table 3 rows."""
    from motorloop.compare import compare
    from motorloop.pretrain.figures import fig4_data, plot_fig4

    activity = _activity(inputs.activity)
    jpca, _ = compare("jpca", activity["rates"], **params["jpca"])
    pairs = read_artifact(inputs.monkey_pairs, attrs=("method",)).to_dataframe()
    monkey = {s: v.to_numpy() for s, v in across_subject_means(pairs).items()}
    data = fig4_data(_behaviour(inputs.behaviour), activity, jpca,
                     _comparisons(inputs.comparisons), monkey,
                     read_artifact(inputs.table3, dims={v: ("monkey", "model") for v in
                                                        ("mean", "ci_low", "ci_high")},
                                   attrs=("confidence_level",)))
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

    data = fig7_data(_behaviour(inputs.behaviour), _comparisons(inputs.comparisons))
    _draw(plot_fig7, data, outputs, params, inputs)
