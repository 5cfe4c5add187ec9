"""Supervised training of P1 (§2.2.4, Table 2): the composite loss, pretraining and fine-tuning.

The loss is a weighted sum of per-window means (each term is averaged over its own window within
each trial, then over trials, as in the authors' code, RevuBu/Pretrained_RNN
``training/utils.py: cal_loss``; the weights of Table 2 were set for that):

- position: mean |x - goal| (L1 per coordinate) over the hold after each reach ("after_movement",
  ``cal_loss``) or from GO on ("after_go", the paper's wording);
- hold: mean |x - start| (L1) before GO;
- trajectory, velocity: mean squared error against the minimum-jerk position and velocity during
  the reaches;
- jerk: mean squared second difference of the velocity per step during the reaches;
- muscle: mean of f^2 + (df)^2 with f the force over the maximal isometric force ("l2", the
  paper's wording), or the mean force in newtons ("l1_newton", ``cal_loss``).

:func:`train_group` trains K models of one architecture together
(:class:`~motorloop.models.controller.StackedControllers`): one rollout, one backward pass, one
Adam over weights with a model axis in front. Each model keeps what a separate run would have:
its own batch stream, noise, loss weights, gradient-norm clipping (per model), Adam moments
(Adam is elementwise) and Dale projection, so its result equals its training alone to float
tolerance. :func:`train` is a group of one.

Runs checkpoint every ``checkpoint_every`` batches and resume exactly: every batch of a model
draws its trials and noise from a stream seeded by ``(seed, batch number)``, so the random state
at batch ``k`` is a function of ``k``, and the running checkpoint (one file for the group,
written atomically) holds each model, its optimiser state and the batch counter. Each model's
part of it is a normal single-model checkpoint (:func:`member_checkpoint`), which a later run,
stacked or not, continues.
"""

from __future__ import annotations

import contextlib
import logging
import os
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch
import xarray as xr

from motorloop.io import checkpoints
from motorloop.models.controller import (
    Controller,
    Rollout,
    RolloutNoise,
    StackedControllers,
    draw_noise,
)
from motorloop.tasks.reaching import ReachBatch
from motorloop.validation import check_integer, check_positive_real

log = logging.getLogger("motorloop")

LOSS_TERMS = ("position", "hold", "trajectory", "velocity", "jerk", "muscle")
CHECKPOINT_FORMAT = "motorloop-p1-checkpoint-1"
GROUP_FORMAT = "motorloop-p1-group-checkpoint-1"
# the (B, T, ...) references of a batch; the others (start) have no time axis
TIME_KEYS = ("goal", "traj", "vel", "valid", "hold", "move", "post", "after_go")


@dataclass(frozen=True)
class LossWeights:
    """Weights of the loss terms; defaults are Table 2's Basic (SR) column."""

    position: float = 1e2
    hold: float = 5e2
    trajectory: float = 1e3
    velocity: float = 5e2
    jerk: float = 1e3
    muscle: float = 1e-2

    def __post_init__(self):
        for name, value in asdict(self).items():
            check_positive_real(value, f"loss weight {name}", allow_zero=True)


@dataclass(frozen=True)
class LossOptions:
    """Choices the paper leaves open (see the module docstring)."""

    position_window: str = "after_movement"
    muscle: str = "l2"

    def __post_init__(self):
        if self.position_window not in ("after_movement", "after_go"):
            raise ValueError("position_window must be after_movement or after_go, got "
                             f"{self.position_window!r}")
        if self.muscle not in ("l2", "l1_newton"):
            raise ValueError(f"muscle must be l2 or l1_newton, got {self.muscle!r}")


def batch_tensors(batch: ReachBatch, device=None) -> dict[str, torch.Tensor]:
    """The references and windows of a batch as float tensors on ``device`` (default: CPU)."""
    f = lambda x: torch.as_tensor(np.asarray(x), dtype=torch.float32, device=device)
    return {"start": f(batch.start), "goal": f(batch.goal), "traj": f(batch.traj),
            "vel": f(batch.vel), "valid": f(batch.valid), "hold": f(batch.hold),
            "move": f(batch.move), "post": f(batch.post),
            "after_go": f(batch.valid & ~batch.hold)}


def stacked_batch_tensors(batches: Sequence[ReachBatch], n_steps: int,
                          device=None) -> dict[str, torch.Tensor]:
    """The references of K batches (one per model) stacked on a model axis, each padded to
    ``n_steps`` with zeros: every window mask is 0 there, so the padding adds nothing to a
    model's loss, and the loop is causal, so it changes nothing before it."""
    def pad(x):
        shape = list(x.shape)
        shape[1] = n_steps - x.shape[1]
        return torch.cat([x, x.new_zeros(shape)], dim=1)

    each = [batch_tensors(batch, device) for batch in batches]
    return {key: torch.stack([pad(t[key]) if key in TIME_KEYS else t[key] for t in each])
            for key in each[0]}


def _window_mean(err: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    # err and mask (..., B, T): mean over each trial's window, then over the trials that have one
    count = mask.sum(-1)
    per_trial = (err * mask).sum(-1) / count.clamp(min=1.0)
    has = (count > 0).float()
    return (per_trial * has).sum(-1) / has.sum(-1).clamp(min=1.0)


def composite_loss(out: Rollout, ref: dict[str, torch.Tensor],
                   weights: LossWeights | Sequence[LossWeights] = LossWeights(),
                   options: LossOptions = LossOptions()):
    """Total loss and its unweighted terms for a rollout against a batch's references.

    Parameters
    ----------
    out : Rollout
        Series (B, T, ...), or (K, B, T, ...) for K stacked models.
    ref : dict of str -> Tensor
        :func:`batch_tensors` (or :func:`stacked_batch_tensors` for K models).
    weights : LossWeights or sequence of K LossWeights
        One per model when stacked.

    Returns
    -------
    total : Tensor, scalar (or (K,): one per model)
    terms : dict of str -> Tensor
        The unweighted terms, keys :data:`LOSS_TERMS`, each shaped like ``total``.
    """
    pos, vel = out.pos, out.vel
    pos_mask = ref["post"] if options.position_window == "after_movement" else ref["after_go"]
    terms = {
        "position": _window_mean((pos - ref["goal"]).abs().mean(-1), pos_mask),
        "hold": _window_mean((pos - ref["start"][..., None, :]).abs().mean(-1), ref["hold"]),
        "trajectory": _window_mean((pos - ref["traj"]).square().mean(-1), ref["move"]),
        "velocity": _window_mean((vel - ref["vel"]).square().mean(-1), ref["move"]),
    }
    d2v = vel[..., 2:, :] - 2 * vel[..., 1:-1, :] + vel[..., :-2, :]
    jerk_mask = ref["move"][..., 2:] * ref["move"][..., :-2]
    terms["jerk"] = _window_mean(d2v.square().mean(-1), jerk_mask)
    valid = ref["valid"]
    if options.muscle == "l2":
        f = out.force_norm
        df = torch.diff(f, dim=-2, prepend=f[..., :1, :])
        terms["muscle"] = _window_mean((f.square() + df.square()).mean(-1), valid)
    else:
        terms["muscle"] = _window_mean(out.force.mean(-1), valid)
    if isinstance(weights, LossWeights):
        weight = lambda name: getattr(weights, name)
    else:
        weight = lambda name: pos.new_tensor([getattr(w, name) for w in weights])
    total = sum(weight(k) * v for k, v in terms.items())
    return total, terms


# ---------------------------------------------------------------------------------------------
# training


@dataclass(frozen=True)
class TrainOptions:
    """Optimiser and bookkeeping of one training run (a group's models share them).

    ``trainable``: "all" (pretraining, CO/DR from scratch) or "task_net" (fine-tuning: RNN and
    readout frozen, Table 2); a tuple of parameter-name prefixes picks any other subset
    (e.g. ``("task_net", "rnn.w_in")`` = the authors' code, ``training/train_rtt.py`` and
    ``train_dr.py``, which also train the input layer).
    """

    n_batches: int
    lr: float = 1e-4
    grad_clip: float = 1.0
    trainable: str | tuple = "all"
    checkpoint_every: int = 100
    log_every: int = 10

    def __post_init__(self):
        check_integer(self.n_batches, "n_batches", 0)
        for name in ("lr", "grad_clip"):
            check_positive_real(getattr(self, name), name)
        for name in ("checkpoint_every", "log_every"):
            check_integer(getattr(self, name), name, 1)


@dataclass
class Member:
    """One model of a training run.

    Attributes
    ----------
    name : str
    controller : Controller
        Trained in place; on the device to train on.
    sample_batch : callable
        ``sample_batch(rng) -> ReachBatch`` draws one training batch with the numpy generator it
        is given (the batch's own stream). Every model of a group draws the same number of
        trials per batch.
    seed : int
        Seed of the model's batch stream (:func:`batch_streams`).
    weights : LossWeights
    meta : dict
        Stored in the model's checkpoints (e.g. its settings, so that a later run can check it
        continues the same model).
    start : dict, optional
        A checkpoint of this model (:func:`load_checkpoint`) to continue: weights, Adam state,
        batch counter and curves. The models of a group must start at the same batch.
    """

    name: str
    controller: Controller
    sample_batch: Callable[[np.random.Generator], ReachBatch]
    seed: int
    weights: LossWeights = LossWeights()
    meta: dict = field(default_factory=dict)
    start: dict | None = None


@dataclass
class Trained:
    """A trained model: its checkpoint (single-model format) and its curves."""

    checkpoint: dict
    curves: xr.Dataset


def select_trainable(named: Sequence[tuple[str, torch.nn.Parameter]],
                     trainable) -> list[tuple[str, torch.nn.Parameter]]:
    """Mark parameters trainable or frozen by name; return the trainable (name, parameter) pairs.

    Raises
    ------
    ValueError
        If ``trainable`` selects no parameter.
    """
    if trainable == "all":
        prefixes = ("rnn.", "task_net.")
    elif trainable == "task_net":
        prefixes = ("task_net.",)
    else:
        prefixes = tuple(str(p) for p in trainable)
    chosen = []
    for name, param in named:
        on = name.startswith(prefixes)
        param.requires_grad_(on)
        if on:
            chosen.append((name, param))
    if not chosen:
        raise ValueError(f"trainable={trainable!r} selects no parameter; names are "
                         f"{[n for n, _ in named]}")
    return chosen


def batch_streams(seed: int, batch: int) -> tuple[np.random.Generator, torch.Generator]:
    """The numpy (task draws) and torch (noise) generators of batch number ``batch``."""
    ss = np.random.SeedSequence([int(seed), int(batch)])
    rng_np, rng_torch = ss.spawn(2)
    gen = torch.Generator().manual_seed(int(rng_torch.generate_state(1, np.uint64)[0] >> 1))
    return np.random.default_rng(rng_np), gen


def member_checkpoint(controller: Controller, optimizer_state: dict, batch: int, seed: int,
                      curves: dict, meta: dict | None = None) -> dict:
    """The content of a single-model checkpoint (as :func:`save_checkpoint` writes it)."""
    return {"model": controller.model_state_dict(), "optimizer": optimizer_state,
            "batch": int(batch), "seed": int(seed),
            "curves": {k: [float(x) for x in v] for k, v in curves.items()},
            "meta": dict(meta or {})}


def save_checkpoint(path, checkpoint: dict) -> None:
    """Write a single-model checkpoint (:func:`member_checkpoint`) atomically (temporary file +
    rename), every tensor on the CPU, so a checkpoint written on a GPU loads anywhere."""
    content = {k: v for k, v in checkpoint.items() if k != "format"}  # as read back
    checkpoints.save_checkpoint(path, content, CHECKPOINT_FORMAT)


def load_checkpoint(path, controller: Controller | None = None) -> dict:
    """Read a checkpoint (``weights_only=True``, every tensor mapped to the CPU) and, given a
    controller, check its shapes.

    A bare model state_dict (``torch.save(controller.model_state_dict())``) is read too, as
    ``{"format": "state_dict", "model": <the state_dict>}``.

    Raises
    ------
    ValueError
        If the file is not a P1 checkpoint or a tensor's shape differs from the model's.
    """
    state = checkpoints.load_checkpoint(path, (CHECKPOINT_FORMAT, checkpoints.STATE_DICT),
                                        "P1 model checkpoint")
    if controller is not None:
        _check_shapes(path, state["model"], controller.model_state_dict())
    return state


def load_group(path) -> dict[str, Trained]:
    """The models of a group checkpoint (:func:`train_group`), by name: each one's
    single-model checkpoint and its curves.

    Raises
    ------
    ValueError
        If the file is not a group checkpoint.
    """
    state = checkpoints.load_checkpoint(path, GROUP_FORMAT, "P1 group checkpoint")
    return {name: Trained({"format": CHECKPOINT_FORMAT, **member},
                          curves_dataset(member["curves"], state["curve_attrs"][name]))
            for name, member in state["members"].items()}


def _check_shapes(path, saved: dict, expected: dict) -> None:
    for name, tensor in expected.items():
        if name not in saved:
            raise ValueError(f"{path}: {name} missing from the checkpoint")
        got = tuple(saved[name].shape)
        if got != tuple(tensor.shape):
            raise ValueError(f"{path}: {name} has shape {got}, the model expects "
                             f"{tuple(tensor.shape)}")


def curves_dataset(curves: dict, attrs: dict | None = None) -> xr.Dataset:
    """Training curves (one value per batch) as a Dataset over ``batch``."""
    n = len(curves.get("loss", []))
    ds = xr.Dataset({name: ("batch", np.asarray(v, dtype=float)) for name, v in curves.items()},
                    coords={"batch": np.arange(n)})
    ds["wall_s"].attrs["units"] = "s"
    ds.attrs.update(attrs or {})
    return ds


def _stack_optimizer_states(states: list[dict]) -> dict:
    # each model's Adam state (the same parameters in the same order) -> one over stacked weights
    first = states[0]
    stacked = {}
    for index, entry in first["state"].items():
        stacked[index] = {key: (value.clone() if value.ndim == 0 else
                                torch.stack([s["state"][index][key] for s in states]))
                          for key, value in entry.items()}
    return {"state": stacked, "param_groups": first["param_groups"]}


def _model_optimizer_state(state: dict, k: int) -> dict:
    # model k's part of the stacked Adam state: a single model's optimizer state_dict
    return {"state": {index: {key: (value.clone() if value.ndim == 0 else value[k].clone())
                              for key, value in entry.items()}
                      for index, entry in state["state"].items()},
            "param_groups": [dict(g) for g in state["param_groups"]]}


def clip_per_model(params: list[torch.Tensor], max_norm: float) -> torch.Tensor:
    """Clip each model's gradient (its slice of every stacked weight) to norm ``max_norm``,
    as ``torch.nn.utils.clip_grad_norm_`` clips one model's; return the norms before."""
    n_models = params[0].shape[0]
    norms = torch.stack([p.grad.reshape(n_models, -1).square().sum(1) for p in params]).sum(0)
    norms = norms.sqrt()
    coef = (max_norm / (norms + 1e-6)).clamp(max=1.0)
    for p in params:
        p.grad.mul_(coef.reshape(n_models, *([1] * (p.ndim - 1))))
    return norms


@contextlib.contextmanager
def flush_denormals() -> Iterator[None]:
    """Treat denormal floats as zero on the CPU for the duration, then switch that off again
    (torch's default; torch has no getter for the setting).

    The arm's dynamics produce denormal values (below 1e-38), which x86 CPUs compute on
    some 100 times slower; flushing them speeds stacked training up by a quarter
    (bench/bench_p1_training.py) and moves no value by more than 1e-38.
    """
    torch.set_flush_denormal(True)
    try:
        yield
    finally:
        torch.set_flush_denormal(False)


def _starting_points(members: Sequence[Member], checkpoint) -> list[dict | None]:
    # where each model starts: the group's running checkpoint, else the members' own starts
    names = [m.name for m in members]
    if len(set(names)) != len(names):
        raise ValueError(f"model names in a group must be unique, got {names}")
    if checkpoint is not None and Path(checkpoint).is_file():
        saved = {name: t.checkpoint for name, t in load_group(checkpoint).items()}
        if sorted(saved) != sorted(names):
            raise ValueError(f"{checkpoint}: holds the models {sorted(saved)}, this run trains "
                             f"{sorted(names)}")
        for member in members:
            if int(saved[member.name]["seed"]) != member.seed:
                raise ValueError(f"{checkpoint}: {member.name} was written with seed "
                                 f"{saved[member.name]['seed']}, this run has seed {member.seed}")
        log.info("resumed from %s at batch %d", checkpoint, saved[names[0]]["batch"])
        return [saved[name] for name in names]
    starts = [m.start for m in members]
    batches = {m.name: None if st is None else int(st["batch"]) for m, st in zip(members, starts)}
    if len(set(batches.values())) > 1:
        raise ValueError(f"the models of a group must start at the same batch; got {batches}")
    return starts


def train_group(members: Sequence[Member], options: TrainOptions,
                loss_options: LossOptions = LossOptions(),
                checkpoint: str | os.PathLike | None = None,
                on_batch: Callable[[int, dict], None] | None = None) -> dict[str, Trained]:
    """Train K models of one architecture together for ``options.n_batches`` batches.

    Training runs on the controllers' device (move them first); the batches and the noise are
    drawn on the CPU, so every device trains on the same numbers.

    Parameters
    ----------
    members : sequence of Member
        The models; their controllers must share an architecture
        (:class:`~motorloop.models.controller.StackedControllers`).
    options : TrainOptions
    loss_options : LossOptions
    checkpoint : path, optional
        The group's running checkpoint: saved every ``options.checkpoint_every`` batches and at
        the end; if it exists when the run starts, training resumes from it.
    on_batch : callable, optional
        Called as ``on_batch(batch_number, records)`` after each batch, ``records`` by model
        name (progress bars, tests).

    Returns
    -------
    dict of str -> Trained
        By model name: its checkpoint (the controller holds the same weights) and its curves
        over ``batch``: ``loss`` (weighted total), ``loss_<term>`` (unweighted), ``grad_norm``
        (before clipping), ``n_trials`` (trials of the batch), ``wall_s`` (cumulative training
        time of the group).

    Raises
    ------
    ValueError
        On models of different architectures or trials per batch, a checkpoint of other models
        or seeds, or starts at different batches.
    """
    members = list(members)
    starts = _starting_points(members, checkpoint)
    for member, start in zip(members, starts):
        if start is not None:
            _check_shapes(member.name, start["model"], member.controller.model_state_dict())
            member.controller.load_model_state_dict(start["model"], source=member.name)
    stack = StackedControllers([m.controller for m in members])
    params = [p for _, p in select_trainable(stack.named_stacked(), options.trainable)]
    optimizer = torch.optim.Adam(params, lr=options.lr)
    keys = ("loss", *(f"loss_{k}" for k in LOSS_TERMS), "grad_norm", "n_trials", "wall_s")
    curves = [{k: [] for k in keys} for _ in members]
    start_batch = 0
    if starts[0] is not None:
        start_batch = int(starts[0]["batch"])
        # a curve that a checkpoint lacks (older formats) is NaN over its batches
        curves = [{k: list(st["curves"].get(k, [np.nan] * len(st["curves"].get("loss", []))))
                   for k in keys} for st in starts]
        if all(st["optimizer"]["state"] for st in starts):
            # the Adam moments carry on; the step size is this run's (a continuation may lower it)
            optimizer.load_state_dict(_stack_optimizer_states([st["optimizer"] for st in starts]))
            for group in optimizer.param_groups:
                group["lr"] = options.lr
    stack.project_()
    device, rnn = stack.device, stack.rnn
    elapsed = curves[0]["wall_s"][-1] if curves[0]["wall_s"] else 0.0
    weights = [m.weights for m in members]

    def result(batch: int) -> dict[str, Trained]:
        stack.write_back()
        state = optimizer.state_dict()
        out = {}
        for k, member in enumerate(members):
            ckpt = member_checkpoint(member.controller, _model_optimizer_state(state, k), batch,
                                     member.seed, curves[k], member.meta)
            attrs = {"lr": options.lr, "seed": member.seed, "trainable": str(options.trainable),
                     **{f"weight_{n}": v for n, v in asdict(member.weights).items()},
                     "position_window": loss_options.position_window,
                     "muscle_loss": loss_options.muscle, "stacked_models": len(members)}
            out[member.name] = Trained(ckpt, curves_dataset(curves[k], attrs))
        return out

    def save(trained: dict[str, Trained]) -> None:
        checkpoints.save_checkpoint(checkpoint, {
            "members": {name: t.checkpoint for name, t in trained.items()},
            "curve_attrs": {name: dict(t.curves.attrs) for name, t in trained.items()}},
            GROUP_FORMAT)

    with flush_denormals():
        for b in range(start_batch, options.n_batches):
            t0 = time.perf_counter()
            batches, draws = [], []
            for member in members:
                rng, gen = batch_streams(member.seed, b)
                batch = member.sample_batch(rng)
                draws.append(draw_noise(rnn, batch.n_trials, batch.n_steps,
                                        stack.env.feedback_noise, gen, device))
                batches.append(batch)
            n_trials = {m.name: batch.n_trials for m, batch in zip(members, batches)}
            if len(set(n_trials.values())) > 1:
                raise ValueError(f"the models of a group must draw the same number of trials per "
                                 f"batch; batch {b} has {n_trials}")
            n_steps = max(batch.n_steps for batch in batches)
            task_input = np.stack([np.pad(batch.task_input,
                                          ((0, 0), (0, n_steps - batch.n_steps), (0, 0)))
                                   for batch in batches])
            out = stack.rollout(np.stack([batch.joint0 for batch in batches]), task_input,
                                RolloutNoise.stack(draws, n_steps))
            total, terms = composite_loss(out, stacked_batch_tensors(batches, n_steps, device),
                                          weights, loss_options)
            optimizer.zero_grad(set_to_none=True)
            total.sum().backward()
            grad_norm = clip_per_model(params, options.grad_clip)
            optimizer.step()
            stack.project_()
            elapsed += time.perf_counter() - t0
            records = {}
            for k, member in enumerate(members):
                record = {"loss": float(total[k].detach()), **{f"loss_{n}": float(v[k].detach())
                                                      for n, v in terms.items()},
                          "grad_norm": float(grad_norm[k]), "n_trials": batches[k].n_trials,
                          "wall_s": elapsed}
                for name, value in record.items():
                    curves[k][name].append(value)
                records[member.name] = record
            if (b + 1) % options.log_every == 0 or b + 1 == options.n_batches:
                log.info("batch %d/%d, %.1f s: loss %s", b + 1, options.n_batches, elapsed,
                         ", ".join(f"{name} {r['loss']:.4g}" for name, r in records.items()))
            if on_batch is not None:
                on_batch(b, records)
            if checkpoint is not None and ((b + 1) % options.checkpoint_every == 0
                                           or b + 1 == options.n_batches):
                save(result(b + 1))
    trained = result(max(start_batch, options.n_batches))
    if checkpoint is not None and not Path(checkpoint).is_file():
        save(trained)  # nothing to train (0 batches): the starting models are the result
    return trained


def train(controller: Controller, sample_batch: Callable[[np.random.Generator], ReachBatch],
          options: TrainOptions, seed: int = 0, weights: LossWeights = LossWeights(),
          loss_options: LossOptions = LossOptions(), checkpoint: str | os.PathLike | None = None,
          meta: dict | None = None) -> xr.Dataset:
    """Train one model: :func:`train_group` of one, named ``model``; returns its curves."""
    member = Member("model", controller, sample_batch, seed, weights, dict(meta or {}))
    return train_group([member], options, loss_options, checkpoint)["model"].curves
