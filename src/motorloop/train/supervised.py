"""Supervised training of P1 (§2.2.4, Table 2): the composite loss, pretraining and fine-tuning.

The loss is a weighted sum of per-window means (each term is averaged over its own window within
each trial, then over trials, as in the authors' code; the weights of Table 2 were set for that):

- position: mean |x - goal| (L1 per coordinate) over the hold after each reach ("after_movement",
  authors' code) or from GO on ("after_go", the paper's wording);
- hold: mean |x - start| (L1) before GO;
- trajectory, velocity: mean squared error against the minimum-jerk position and velocity during
  the reaches;
- jerk: mean squared second difference of the velocity per step during the reaches;
- muscle: mean of f^2 + (df)^2 with f the force over the maximal isometric force ("l2", the
  paper's wording), or the mean force in newtons ("l1_newton", authors' code).

:func:`train` runs Adam with gradient-norm clipping, projects the RNN onto Dale's law after each
step, checkpoints every ``checkpoint_every`` batches and resumes from the checkpoint exactly:
every batch draws its trials and noise from a stream seeded by ``(seed, batch number)``, so the
random state at batch ``k`` is a function of ``k`` and the checkpoint holds the model, the
optimiser and the batch counter.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
import xarray as xr

from motorloop.io import checkpoints
from motorloop.models.controller import Controller, Rollout
from motorloop.tasks.reaching import ReachBatch
from motorloop.validation import check_integer, check_positive_real

log = logging.getLogger("motorloop")

LOSS_TERMS = ("position", "hold", "trajectory", "velocity", "jerk", "muscle")
CHECKPOINT_FORMAT = "motorloop-p1-checkpoint-1"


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


def _window_mean(err: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    # err (B, T) and mask (B, T): mean over each trial's window, then over trials that have one
    count = mask.sum(1)
    per_trial = (err * mask).sum(1) / count.clamp(min=1.0)
    has = (count > 0).float()
    return (per_trial * has).sum() / has.sum().clamp(min=1.0)


def composite_loss(out: Rollout, ref: dict[str, torch.Tensor], weights: LossWeights = LossWeights(),
                   options: LossOptions = LossOptions()):
    """Total loss and its unweighted terms for a rollout against a batch's references.

    Returns
    -------
    total : Tensor (scalar)
    terms : dict of str -> Tensor
        The unweighted terms, keys :data:`LOSS_TERMS`.
    """
    pos, vel = out.pos, out.vel
    pos_mask = ref["post"] if options.position_window == "after_movement" else ref["after_go"]
    terms = {
        "position": _window_mean((pos - ref["goal"]).abs().mean(-1), pos_mask),
        "hold": _window_mean((pos - ref["start"][:, None]).abs().mean(-1), ref["hold"]),
        "trajectory": _window_mean((pos - ref["traj"]).square().mean(-1), ref["move"]),
        "velocity": _window_mean((vel - ref["vel"]).square().mean(-1), ref["move"]),
    }
    d2v = vel[:, 2:] - 2 * vel[:, 1:-1] + vel[:, :-2]
    jerk_mask = ref["move"][:, 2:] * ref["move"][:, :-2]
    terms["jerk"] = _window_mean(d2v.square().mean(-1), jerk_mask)
    valid = ref["valid"]
    if options.muscle == "l2":
        f = out.force_norm
        df = torch.diff(f, dim=1, prepend=f[:, :1])
        terms["muscle"] = _window_mean((f.square() + df.square()).mean(-1), valid)
    else:
        terms["muscle"] = _window_mean(out.force.mean(-1), valid)
    total = sum(getattr(weights, k) * v for k, v in terms.items())
    return total, terms


# ---------------------------------------------------------------------------------------------
# training


@dataclass(frozen=True)
class TrainOptions:
    """Optimiser and bookkeeping of one training run.

    ``trainable``: "all" (pretraining, CO/DR from scratch) or "task_net" (fine-tuning: RNN and
    readout frozen, Table 2); a tuple of parameter-name prefixes picks any other subset
    (e.g. ``("task_net", "rnn.w_in")`` = the authors' code, which also trains the input layer).
    """

    n_batches: int
    lr: float = 1e-4
    grad_clip: float = 1.0
    trainable: str | tuple = "all"
    seed: int = 0
    checkpoint_every: int = 100
    log_every: int = 10

    def __post_init__(self):
        check_integer(self.n_batches, "n_batches", 0)
        for name in ("lr", "grad_clip"):
            check_positive_real(getattr(self, name), name)
        for name in ("checkpoint_every", "log_every"):
            check_integer(getattr(self, name), name, 1)


def trainable_parameters(controller: Controller, trainable) -> list[tuple[str, torch.nn.Parameter]]:
    """Mark parameters trainable or frozen; return the trainable (name, parameter) pairs."""
    if trainable == "all":
        prefixes = ("rnn.", "task_net.")
    elif trainable == "task_net":
        prefixes = ("task_net.",)
    else:
        prefixes = tuple(str(p) for p in trainable)
    named = [(n, p) for n, p in controller.named_parameters() if not n.startswith("env.")]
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


def save_checkpoint(path, controller: Controller, optimizer, batch: int, curves: dict,
                    options: TrainOptions, meta: dict | None = None) -> None:
    """Write a checkpoint atomically (temporary file + rename); ``meta`` is kept as given
    (e.g. the model and task settings, so a later run can check it continues the same model).

    Every tensor is saved on the CPU, so a checkpoint written on a GPU loads anywhere."""
    checkpoints.save_checkpoint(path, {
        "model": controller.model_state_dict(), "optimizer": optimizer.state_dict(),
        "batch": int(batch), "seed": int(options.seed),
        "curves": {k: [float(x) for x in v] for k, v in curves.items()},
        "meta": dict(meta or {})}, CHECKPOINT_FORMAT)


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


def train(controller: Controller, sample_batch: Callable[[np.random.Generator], ReachBatch],
          options: TrainOptions, weights: LossWeights = LossWeights(),
          loss_options: LossOptions = LossOptions(), checkpoint: str | os.PathLike | None = None,
          on_batch: Callable[[int, dict], None] | None = None,
          meta: dict | None = None) -> xr.Dataset:
    """Train ``controller`` for ``options.n_batches`` batches (resuming from ``checkpoint``).

    Training runs on the controller's device (move it first: ``controller.to(device)``); the
    batches and the noise are drawn on the CPU, so every device trains on the same numbers.

    Parameters
    ----------
    controller : Controller
    sample_batch : callable
        ``sample_batch(rng) -> ReachBatch`` draws one training batch with the numpy generator it
        is given (the batch's own stream).
    options : TrainOptions
    weights, loss_options : the composite loss.
    checkpoint : path, optional
        Saved every ``options.checkpoint_every`` batches and at the end; if it exists when the
        run starts, training resumes from it.
    on_batch : callable, optional
        Called as ``on_batch(batch_number, record)`` after each batch (progress bars, tests).
    meta : dict, optional
        Stored in every checkpoint (:func:`save_checkpoint`).

    Returns
    -------
    xarray.Dataset
        Curves over ``batch``: ``loss`` (weighted total), ``loss_<term>`` (unweighted),
        ``grad_norm`` (before clipping), ``wall_s`` (cumulative training time).
    """
    params = [p for _, p in trainable_parameters(controller, options.trainable)]
    optimizer = torch.optim.Adam(params, lr=options.lr)
    curves = {"loss": [], **{f"loss_{k}": [] for k in LOSS_TERMS}, "grad_norm": [], "wall_s": []}
    start_batch = 0
    if checkpoint is not None and Path(checkpoint).is_file():
        state = load_checkpoint(checkpoint, controller)
        if int(state.get("seed", options.seed)) != options.seed:
            raise ValueError(f"{checkpoint}: written with seed {state['seed']}, this run has "
                             f"seed {options.seed}")
        controller.load_model_state_dict(state["model"], source=str(checkpoint))
        optimizer.load_state_dict(state["optimizer"])  # moves the moments to the params' device
        # the Adam moments carry on; the step size is this run's (a continuation may lower it)
        for group in optimizer.param_groups:
            group["lr"] = options.lr
        start_batch = int(state["batch"])
        curves = {k: list(state["curves"].get(k, [])) for k in curves}
        log.info("resumed from %s at batch %d", checkpoint, start_batch)
    controller.rnn.project_()
    elapsed = curves["wall_s"][-1] if curves["wall_s"] else 0.0
    for k in range(start_batch, options.n_batches):
        t0 = time.perf_counter()
        rng, gen = batch_streams(options.seed, k)
        batch = sample_batch(rng)
        out = controller.rollout(batch.joint0, batch.task_input, noise=True, generator=gen,
                                 record_hidden=False)
        total, terms = composite_loss(out, batch_tensors(batch, controller.device), weights,
                                      loss_options)
        optimizer.zero_grad(set_to_none=True)
        total.backward()
        grad_norm = torch.nn.utils.clip_grad_norm_(params, options.grad_clip)
        optimizer.step()
        controller.rnn.project_()
        elapsed += time.perf_counter() - t0
        record = {"loss": float(total.detach()),
                  **{f"loss_{n}": float(v.detach()) for n, v in terms.items()},
                  "grad_norm": float(grad_norm), "wall_s": elapsed}
        for name, value in record.items():
            curves[name].append(value)
        if (k + 1) % options.log_every == 0 or k + 1 == options.n_batches:
            log.info("batch %d/%d loss %.4g (pos %.3g, hold %.3g, traj %.3g, vel %.3g) %.1f s",
                     k + 1, options.n_batches, record["loss"], record["loss_position"],
                     record["loss_hold"], record["loss_trajectory"], record["loss_velocity"],
                     elapsed)
        if on_batch is not None:
            on_batch(k, record)
        if checkpoint is not None and ((k + 1) % options.checkpoint_every == 0
                                       or k + 1 == options.n_batches):
            save_checkpoint(checkpoint, controller, optimizer, k + 1, curves, options, meta)
    return curves_dataset(curves, {"lr": options.lr, "seed": options.seed,
                                   "trainable": str(options.trainable),
                                   **{f"weight_{k}": v for k, v in asdict(weights).items()},
                                   "position_window": loss_options.position_window,
                                   "muscle_loss": loss_options.muscle})
