"""P1's controllers: one built from its :class:`~motorloop.pretrain.registry.ModelSpec` and the
``pretrain.model`` block, started from its parent or from a committed checkpoint, made a member of
its training group (P1 §2.2, Table 2; :func:`motorloop.train.supervised.train_group`), and loaded
back from its model file.

A model file is a checkpoint of :func:`motorloop.train.supervised.save_checkpoint` whose ``meta``
is :func:`checkpoint_meta`: the settings a committed checkpoint must share with the run that
continues it.
"""

from __future__ import annotations

import logging

from motorloop.errors import InputError
from motorloop.models.controller import Controller, build_controller
from motorloop.pretrain.conditions import training_sampler
from motorloop.pretrain.registry import ModelSpec
from motorloop.train.supervised import (
    LossOptions,
    LossWeights,
    Member,
    TrainOptions,
    load_checkpoint,
)

log = logging.getLogger("motorloop")

# what a committed checkpoint must share with this run (the rest of its meta is informative)
MATCHING_META = ("model", "task", "seed")


def new_controller(spec: ModelSpec, model: dict, seed: int) -> Controller:
    """An untrained controller of ``spec``: E/I RNN, task net and arm (P1 §2.1).

    Parameters
    ----------
    spec : ModelSpec
        Gives the number of RNN units and of task inputs.
    model : dict
        ``pretrain.model``: the RNN's ``frac_exc``, ``tau_s``, ``dt_s``, ``sigma_rec``,
        ``noise_scaling``, ``spectral_radius``, ``b_out_init``, ``h0_std``, ``enforce_dale``; the
        task net's ``task_hidden`` and ``task_outputs``; the arm's ``feedback_noise``.
    seed : int
        Seed of the initial weights.
    """
    rnn_options = {"frac_exc": model["frac_exc"], "tau": model["tau_s"], "dt": model["dt_s"],
                   "sigma_rec": model["sigma_rec"], "noise_scaling": model["noise_scaling"],
                   "spectral_radius": model["spectral_radius"],
                   "b_out_init": model["b_out_init"], "h0_std": model["h0_std"],
                   "enforce_dale": model["enforce_dale"]}
    return build_controller(n_units=spec.n_units, n_task_inputs=spec.n_task_inputs,
                            task_hidden=model["task_hidden"], task_outputs=model["task_outputs"],
                            seed=seed, rnn_options=rnn_options,
                            env_options={"feedback_noise": model["feedback_noise"]})


def checkpoint_meta(spec: ModelSpec, model: dict, tasks: dict) -> dict:
    """The ``meta`` of a model's checkpoints: its model and task settings, seed and name."""
    return {"model": model, "task": tasks, "seed": spec.seed, "name": spec.name}


def _checked_state(path, controller: Controller) -> dict:
    """A checkpoint whose tensors have the controller's shapes; else one error naming the file."""
    try:
        return load_checkpoint(path, controller)
    except ValueError as exc:
        raise InputError(path, "model", str(exc)) from exc


def load_parent(controller: Controller, path, spec: ModelSpec) -> None:
    """Start ``controller`` from its parent's RNN, and from its task net where the shapes agree.

    A child with a new task net (DR's six inputs, say) keeps its own fresh one.

    Raises
    ------
    InputError
        Naming ``path`` when the parent's RNN does not fit the controller.
    """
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


def check_pretrained(path, controller: Controller, meta: dict) -> dict:
    """A committed checkpoint, which must be a model of the same shape, settings and seed.

    Parameters
    ----------
    path : path-like
        The checkpoint (``pretrain.pretrained``).
    controller : Controller
        The model this run trains, for the shapes.
    meta : dict
        This run's :func:`checkpoint_meta`.

    Returns
    -------
    dict
        The checkpoint.

    Raises
    ------
    InputError
        Naming ``path`` and ``model`` (a shape) or ``meta.<key>`` (a setting) that differs.
    """
    state = _checked_state(path, controller)
    theirs = state.get("meta", {})
    for key in MATCHING_META:
        if theirs.get(key) != meta[key]:
            raise InputError(path, f"meta.{key}", f"the checkpoint was trained with "
                             f"{theirs.get(key)!r}, this run has {meta[key]!r}; retrain it "
                             "(remove it from pretrain.pretrained) or use matching settings")
    return state


def training_member(spec: ModelSpec, controller: Controller, tasks: dict, training: dict,
                    dt: float, seed: int, meta: dict, start: dict | None = None) -> Member:
    """One model of a training group: its controller, batch stream and loss (Table 2).

    Parameters
    ----------
    spec : ModelSpec
        Its task and loss column (Table 2).
    controller : Controller
        On the device to train on.
    tasks : dict
        The model's :func:`motorloop.pretrain.registry.task_settings`.
    training : dict
        ``pretrain.training``: the loss ``weights`` by Table 2 column and the task's batch block
        in ``tasks``.
    dt : float
        Model time step (s).
    seed : int
        Seed of the batch stream.
    meta : dict
        The :func:`checkpoint_meta` stored with it.
    start : dict, optional
        A committed checkpoint (:func:`check_pretrained`) to continue.
    """
    sampler = training_sampler(spec, tasks, training["tasks"][spec.task], dt)
    return Member(spec.name, controller, sampler, seed,
                  LossWeights(**training["weights"][spec.loss_key]), meta, start)


def group_options(training: dict, n_batches: int, trainable: str) -> tuple[TrainOptions,
                                                                            LossOptions]:
    """The optimiser and loss options of a training group from ``pretrain.training``
    (``lr``, ``grad_clip``, ``checkpoint_every``, ``position_window``, ``muscle_loss``)."""
    return (TrainOptions(n_batches=n_batches, lr=training["lr"], grad_clip=training["grad_clip"],
                         trainable=trainable, checkpoint_every=training["checkpoint_every"]),
            LossOptions(position_window=training["position_window"],
                        muscle=training["muscle_loss"]))


def load_model(path, spec: ModelSpec, model: dict, seed: int, device="cpu") -> Controller:
    """A trained controller from a model file of ``train_model``, on ``device``, in eval mode.

    Parameters
    ----------
    seed : int
        The seed it was built with (:func:`new_controller`).

    Raises
    ------
    InputError
        Naming ``path`` when the file is not a checkpoint of this model's shape.
    """
    controller = new_controller(spec, model, seed)
    state = _checked_state(path, controller)
    controller.load_model_state_dict(state["model"], source=str(path))
    return controller.to(device).eval()
