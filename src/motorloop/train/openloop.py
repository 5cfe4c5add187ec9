"""Supervised training of the open-loop goal-driven RNN (P2 §2.2, baseline 1): speed -> EMG.

The network (:class:`motorloop.models.openloop_rnn.OpenLoopRNN`) sees the constant speed of a
condition and must produce that condition's recorded EMG over the recorded window. It is fitted
on the training speeds only, full batch (every training speed in every step), by Adam on::

    L = mean (y - emg)^2 + l2_weight (||W_I||^2 + ||W_Z||^2) + rate_weight mean r^2

the EMG error plus the first two neural constraints µSim uses (P2 §3.12, after ref. [21]): L2 on
the input and output weights and a penalty on the rates (mean over conditions, steps and units).
The third, the simple-dynamics term, is left out: P2 reports it made no difference to the match
with the recordings. Nothing is drawn at random after the initial weights, so the same settings
give the same network.
"""

from __future__ import annotations

import logging
from dataclasses import asdict, dataclass

import numpy as np
import torch
import xarray as xr
from sklearn.metrics import r2_score

from motorloop.errors import InputError, dataclass_kwargs
from motorloop.io import checkpoints
from motorloop.models.openloop_rnn import OpenLoopRNN
from motorloop.validation import check_integer, check_positive_real

__all__ = ["CHECKPOINT_FORMAT", "OpenLoopSettings", "emg_r2", "fit_openloop", "load_openloop",
           "run_openloop", "save_openloop", "speed_inputs"]

log = logging.getLogger("motorloop")
CHECKPOINT_FORMAT = "motorloop-p2-openloop-1"


@dataclass(frozen=True)
class OpenLoopSettings:
    """Settings of :func:`fit_openloop` (config ``musim.openloop``).

    Parameters
    ----------
    n_hidden : int
        Units (256, the µSim RNN's size: P2 gives none for this baseline).
    tau_ms : float
        Unit time constant; ``dt / tau`` is the network's ``alpha``.
    gain : float
        Scale of the initial recurrent weights.
    n_iterations : int
        Adam steps, each on every training speed.
    lr : float
        Adam step size.
    grad_clip : float or None
        Gradient-norm clip (None: none).
    l2_weight, rate_weight : float
        L2 on input and output weights, rate penalty (0: off).
    seed : int
        Seed of the initial weights.
    log_every : int
        Steps between the training curve's points (and progress lines).
    """

    n_hidden: int = 256
    tau_ms: float = 50.0
    gain: float = 1.0
    n_iterations: int = 1000
    lr: float = 1e-3
    grad_clip: float | None = 1.0
    l2_weight: float = 1e-3
    rate_weight: float = 1e-2
    seed: int = 0
    log_every: int = 50

    def __post_init__(self):
        for name, minimum in (("n_hidden", 1), ("n_iterations", 1), ("seed", 0),
                              ("log_every", 1)):
            check_integer(getattr(self, name), f"openloop.{name}", minimum)
        for name, positive in (("tau_ms", True), ("gain", False), ("lr", True),
                               ("l2_weight", False), ("rate_weight", False)):
            check_positive_real(getattr(self, name), f"openloop.{name}", allow_zero=not positive)
        if self.grad_clip is not None:  # None: no clipping
            check_positive_real(self.grad_clip, "openloop.grad_clip")

    @classmethod
    def from_mapping(cls, block, source="config", prefix="musim.openloop"):
        """Build from a config block; an unknown key or a bad value is an :class:`InputError`
        naming the block (or the key)."""
        kwargs = dataclass_kwargs(block, cls, source, prefix)
        try:
            return cls(**kwargs)
        except ValueError as exc:
            raise InputError(source, prefix, str(exc)) from exc

    def alpha(self, dt_s: float) -> float:
        """``dt / tau`` of recordings binned at ``dt_s``; at most 1 (a discrete-time RNN)."""
        ratio = dt_s * 1000.0 / self.tau_ms
        if not 0 < ratio <= 1:
            raise ValueError(f"openloop.tau_ms ({self.tau_ms}) must be at least the recordings' "
                             f"bin ({dt_s * 1000.0:g} ms)")
        return ratio


def speed_inputs(speeds_hz, n_time: int) -> torch.Tensor:
    """The task input: each condition's speed held for ``n_time`` steps, (condition, time, 1)."""
    speeds = torch.as_tensor(np.asarray(speeds_hz, dtype=np.float32))
    return speeds[:, None, None].expand(-1, n_time, 1).contiguous()


def emg_r2(predicted: np.ndarray, recorded: np.ndarray) -> np.ndarray:
    """R² of the EMG per condition: over its time points, variance-weighted over channels.

    Parameters
    ----------
    predicted, recorded : array (condition, time, channel)

    Returns
    -------
    array (condition,)
        1 = perfect; 0 = no better than each channel's mean over the condition's window.
    """
    return np.array([r2_score(rec, pred, multioutput="variance_weighted")
                     for pred, rec in zip(predicted, recorded)])


def run_openloop(model: OpenLoopRNN, speeds_hz, n_time: int) -> tuple[np.ndarray, np.ndarray]:
    """The network on each speed: EMG (condition, time, channel) and rates (condition, time,
    unit), as float64 arrays."""
    with torch.no_grad():
        emg, rates = model(speed_inputs(speeds_hz, n_time))
    return emg.double().numpy(), rates.double().numpy()


def _loss_terms(model: OpenLoopRNN, inputs: torch.Tensor,
                target: torch.Tensor) -> dict[str, torch.Tensor]:
    emg, rates = model(inputs)
    return {"emg_mse": (emg - target).square().mean(),
            "reg_weights": model.w_in.square().sum() + model.readout.weight.square().sum(),
            "reg_rates": rates.square().mean()}


def new_openloop(settings: OpenLoopSettings, n_outputs: int, dt_s: float) -> OpenLoopRNN:
    """The open-loop RNN (speed scalar in, ``n_outputs`` EMG channels out) at its initial
    weights (``settings.seed``)."""
    return OpenLoopRNN(1, settings.n_hidden, n_outputs, settings.alpha(dt_s), settings.gain,
                       settings.seed)


def fit_openloop(speeds_hz, emg: np.ndarray, splits, dt_s: float, settings: OpenLoopSettings,
                 split_order) -> tuple[OpenLoopRNN, xr.Dataset]:
    """Fit the open-loop RNN to the EMG of the ``train`` conditions.

    Parameters
    ----------
    speeds_hz : sequence of float
        Speed of each condition (the task input).
    emg : array (condition, time, channel)
        Recorded EMG of every condition, finite.
    splits : sequence of str
        Split of each condition (:func:`motorloop.musim.cycling.speed_splits`); the network is
        fitted on the ``train`` ones, the others are only scored.
    dt_s : float
        The recordings' bin (s).
    settings : OpenLoopSettings
    split_order : sequence of str
        Every split name, in the order the curves list them (the task's, e.g.
        :data:`motorloop.musim.cycling.SPLITS`); those no condition has are left out.

    Returns
    -------
    model : OpenLoopRNN
    curves : xarray.Dataset
        Every ``log_every`` steps (and the last): ``loss`` and its terms ``emg_mse``,
        ``reg_weights``, ``reg_rates`` (unweighted) on the training speeds, and ``emg_r2``
        (iteration, split), the mean over each split's conditions of :func:`emg_r2`.
    """
    emg = np.asarray(emg, dtype=float)
    splits = np.asarray(splits, dtype=str)
    train = np.flatnonzero(splits == "train")
    if emg.ndim != 3 or emg.shape[0] != splits.size or train.size == 0:
        raise ValueError(f"need EMG (condition, time, channel) with one split per condition and "
                         f"at least one 'train' condition, got EMG {emg.shape}, splits "
                         f"{splits.tolist()}")
    model = new_openloop(settings, emg.shape[2], dt_s)
    optimiser = torch.optim.Adam(model.parameters(), lr=settings.lr)
    inputs = speed_inputs(np.asarray(speeds_hz)[train], emg.shape[1])
    target = torch.as_tensor(emg[train], dtype=torch.float32)
    weights = {"emg_mse": 1.0, "reg_weights": settings.l2_weight,
               "reg_rates": settings.rate_weight}
    names = [s for s in split_order if s in set(splits)]
    rows = []
    for step in range(settings.n_iterations + 1):
        terms = _loss_terms(model, inputs, target)
        loss = sum(weights[k] * v for k, v in terms.items())
        if step % settings.log_every == 0 or step == settings.n_iterations:
            r2 = emg_r2(run_openloop(model, speeds_hz, emg.shape[1])[0], emg)
            rows.append(_curve_point(step, loss, terms, [r2[splits == s].mean() for s in names]))
            log.info("step %d: loss %.4g, EMG MSE %.4g, EMG R² %s", step, rows[-1][1],
                     rows[-1][2], ", ".join(f"{s} {v:.3f}" for s, v in zip(names, rows[-1][-1])))
        if step == settings.n_iterations:  # the scored state is the returned one
            break
        optimiser.zero_grad()
        loss.backward()
        if settings.grad_clip is not None:
            torch.nn.utils.clip_grad_norm_(model.parameters(), settings.grad_clip)
        optimiser.step()
    return model, _curves(rows, list(terms), names)


def _curve_point(step: int, loss: torch.Tensor, terms: dict, r2_per_split) -> tuple:
    """One row of the training curve: step, loss, its terms, the EMG R² of each split."""
    return (step, loss.item(), *(v.item() for v in terms.values()),
            [float(v) for v in r2_per_split])


def _curves(rows, terms, splits) -> xr.Dataset:
    columns = list(zip(*rows))
    data = {"loss": ("iteration", np.array(columns[1]))}
    data.update({k: ("iteration", np.array(v)) for k, v in zip(terms, columns[2:-1])})
    data["emg_r2"] = (("iteration", "split"), np.array(columns[-1]))
    return xr.Dataset(data, coords={"iteration": np.array(columns[0]), "split": splits})


def save_openloop(path, model: OpenLoopRNN, settings: OpenLoopSettings, curves: xr.Dataset,
                  meta: dict) -> None:
    """Write the network, its settings, curves and ``meta`` atomically (temporary + rename)."""
    checkpoints.save_checkpoint(path, {
        "settings": asdict(settings),
        "dims": {"n_inputs": model.n_inputs, "n_hidden": model.n_hidden,
                 "n_outputs": model.n_outputs, "alpha": model.alpha, "gain": model.gain},
        "model": model.state_dict(), "curves": curves.to_dict(), "meta": dict(meta)},
        CHECKPOINT_FORMAT)


def load_openloop(path) -> tuple[OpenLoopRNN, dict]:
    """The network of a file :func:`save_openloop` wrote, and the file's whole content.

    Raises
    ------
    ValueError
        If the file is unreadable or not an open-loop RNN file.
    """
    # curves.to_dict() holds only builtins: the safe loader reads it
    state = checkpoints.load_checkpoint(path, CHECKPOINT_FORMAT, "open-loop RNN file")
    dims = state["dims"]
    model = OpenLoopRNN(dims["n_inputs"], dims["n_hidden"], dims["n_outputs"], dims["alpha"],
                        dims["gain"])
    model.load_state_dict(state["model"])
    return model, state
