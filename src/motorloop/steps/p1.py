"""Steps of the P1 stage: train every model, evaluate it, compare it with the monkeys, tabulate.

Which models exist, and what each starts from, is :mod:`motorloop.train.p1_variants`; the rules
pass one model's :class:`~motorloop.train.p1_variants.ModelSpec` as ``params["spec"]``.
"""

from __future__ import annotations

import logging
import os
import shutil
from pathlib import Path

import numpy as np
import torch
import xarray as xr

from motorloop.errors import InputError
from motorloop.io.artifacts import read_artifact, write_artifact, write_table
from motorloop.steps._common import attrs_for, seed_for
from motorloop.train.p1_variants import ModelSpec

log = logging.getLogger("motorloop")
# One intra-op thread: the rules run with threads=1, and a fixed thread count keeps torch's
# reductions in the same order, so the same seed gives the same model.
torch.set_num_threads(1)


# ---------------------------------------------------------------------------------------------
# building blocks shared by the steps


def _spec(params) -> ModelSpec:
    return ModelSpec(**params["spec"])


def _controller(spec: ModelSpec, model: dict):
    from motorloop.models.controller import build_controller

    rnn_options = dict(frac_exc=model["frac_exc"], tau=model["tau_s"], dt=model["dt_s"],
                       sigma_rec=model["sigma_rec"], noise_scaling=model["noise_scaling"],
                       spectral_radius=model["spectral_radius"], b_out_init=model["b_out_init"],
                       h0_std=model["h0_std"], enforce_dale=model["enforce_dale"])
    return build_controller(n_units=spec.n_units, n_task_inputs=spec.n_task_inputs,
                            task_hidden=model["task_hidden"], task_outputs=model["task_outputs"],
                            seed=seed_for(spec.seed, spec.name), rnn_options=rnn_options,
                            env_options={"feedback_noise": model["feedback_noise"]})


def _co_conditions(layout):
    from motorloop.tasks.reaching import center_out_conditions

    return center_out_conditions(centres_joint_deg=[tuple(c) for c in layout["centres_joint_deg"]],
                                 radii=tuple(layout["radii_m"]),
                                 n_directions=layout["n_directions"],
                                 reach_duration_s=layout["reach_s"])


def _dr_conditions(layout):
    from motorloop.tasks.reaching import double_reach_conditions

    return double_reach_conditions(
        centres_joint_deg=[tuple(c) for c in layout["centres_joint_deg"]],
        radii=tuple(layout["radii_m"]), angle_intervals_deg=tuple(layout["angle_intervals_deg"]),
        reach_duration_s=layout["reach_s"])


def _grid_conditions(tasks, density, dt):
    from motorloop.tasks.reaching import grid_conditions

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
        conditions, catch = _co_conditions(tasks[spec.task]), tasks["catch_fraction"]
    else:
        conditions, catch = _dr_conditions(tasks[spec.task]), 0.0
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


def _check_pretrained(path, controller, meta: dict) -> None:
    """A committed checkpoint must be a model of the same shape, settings and seed."""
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


def load_model(path, spec: ModelSpec, model: dict):
    """A trained controller from a model file of :func:`train_model`."""
    from motorloop.train.supervised import load_checkpoint

    controller = _controller(spec, model)
    try:
        state = load_checkpoint(path, controller)
    except ValueError as exc:
        raise InputError(path, "model", str(exc)) from exc
    controller.load_model_state_dict(state["model"], source=str(path))
    return controller.eval()


# ---------------------------------------------------------------------------------------------
# steps


def train_model(inputs, outputs, params):
    """Train one P1 model (pretraining, from scratch or fine-tuning) with resumable checkpoints.

    The running checkpoint lives beside the output under a name that hashes the rule's
    parameters: a killed job resumes from it when rerun with the same settings (Snakemake
    removes the incomplete output, not this file), and a changed setting starts afresh.
    """
    from motorloop.io.artifacts import sha256_of_params
    from motorloop.train.supervised import LossOptions, LossWeights, TrainOptions, train

    spec, model, training = _spec(params), params["model"], params["training"]
    block = training["tasks"][spec.task]
    controller = _controller(spec, model)
    meta = {"model": model, "task": params["tasks"], "seed": spec.seed,
            "name": spec.name}
    resume = Path(outputs.model).parent / "resume" / (
        f"{spec.name}-{sha256_of_params(params)[:12]}.pt")
    resume.parent.mkdir(parents=True, exist_ok=True)
    n_batches = block["n_batches"]
    if inputs.get("pretrained"):
        from motorloop.train.supervised import load_checkpoint

        _check_pretrained(inputs.pretrained, controller, meta)
        if not resume.is_file():
            shutil.copyfile(inputs.pretrained, resume)
        n_batches = load_checkpoint(inputs.pretrained)["batch"] + params["pretrained_batches"]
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
