"""Excitatory-inhibitory continuous-time RNN of P1 §2.1.1 and §2.1.4 (Song et al. 2016 style).

    h <- (1 - a) h + a tanh(W_rec h + W_in u + b + k sigma_rec xi),    a = dt / tau
    y  = sigmoid(W_out[:, E] h[E] + b_out)

with ``k = sqrt(2 / a)`` (Song et al. 2016, the paper's equation) or ``sqrt(2 a)`` (the authors'
published code). The first ``round(frac_exc * N)`` units are excitatory: their columns of
``W_rec`` are >= 0, those of the inhibitory units <= 0 (Dale's law); ``W_in`` is excitatory
(>= 0); the readout sees the excitatory units only, through non-negative weights.

The readout from excitatory units is structural (the inhibitory columns are never used). The sign
constraints are a projection (:meth:`EIRNN.project_`) that the trainer applies after every
optimiser step, as the paper describes; ``enforce_dale=False`` applies it at initialisation only,
which is what the authors' code does (RevuBu/Pretrained_RNN ``model/rnn.py``:
``RNNCell.__init__`` calls ``connectivity_constraints`` once; no training loop calls it again).
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn

from motorloop.device import randn
from motorloop.validation import check_choice, check_integer, check_positive_real

MIN_UNITS = 10  # the CCA of P1 reduces each population to 10 PCs; fewer units cannot be compared


class EIRNN(nn.Module):
    """E/I RNN with a sigmoid muscle readout.

    Parameters
    ----------
    n_inputs : int
        Input dimension M (P1: 14 feedback + 12 task-net outputs = 26).
    n_units : int
        N, >= 10 (P1: 100).
    n_outputs : int
        Muscles (6).
    frac_exc : float
        Fraction of excitatory units (0.8).
    tau, dt : float
        Unit time constant and Euler step (s): 0.05 and 0.01.
    sigma_rec : float
        Recurrent noise sd during training (0.15); rollouts pass ``noise=False`` at test.
    noise_scaling : {"song", "authors"}
        ``sqrt(2 / alpha)`` (paper, Song et al. 2016) or ``sqrt(2 * alpha)`` (authors' code,
        ``model/rnn.py: RNNCell.forward``).
    spectral_radius : float
        Radius the initial W_rec is rescaled to (1.5).
    init_std : float or None
        Sd of the initial weight draws; None = ``1 / sqrt(N)`` (variance 1/N as in §2.1.4).
    b_out_init : float
        Initial readout bias (0.6).
    h0_std : float
        Sd of the initial hidden state (0.1).
    enforce_dale : bool
        Project onto the sign constraints after each step (True) or only at init (False).
    seed : int
        Seed of the initial weights.
    """

    def __init__(self, n_inputs: int = 26, n_units: int = 100, n_outputs: int = 6,
                 frac_exc: float = 0.8, tau: float = 0.05, dt: float = 0.01,
                 sigma_rec: float = 0.15, noise_scaling: str = "song",
                 spectral_radius: float = 1.5, init_std: float | None = None,
                 b_out_init: float = 0.6, h0_std: float = 0.1, enforce_dale: bool = True,
                 seed: int = 0):
        super().__init__()
        check_integer(n_units, "n_units (CCA compares 10 PCs)", MIN_UNITS)
        check_integer(n_inputs, "n_inputs", 1)
        check_integer(n_outputs, "n_outputs", 1)
        n_exc = round(frac_exc * n_units)
        if not 0 < n_exc < n_units:
            raise ValueError(f"frac_exc must be such that both populations are non-empty for "
                             f"N={n_units}, got {frac_exc!r}")
        if not 0 < dt <= tau:
            raise ValueError(f"tau, dt must be 0 < dt <= tau, got {(tau, dt)!r}")
        check_positive_real(sigma_rec, "sigma_rec", allow_zero=True)
        check_choice(noise_scaling, ("song", "authors"), "noise_scaling")
        check_positive_real(spectral_radius, "spectral_radius")
        check_positive_real(h0_std, "h0_std", allow_zero=True)
        self.n_inputs, self.n_units, self.n_outputs, self.n_exc = n_inputs, n_units, n_outputs, n_exc
        self.n_inh = n_units - n_exc
        self.tau, self.dt, self.alpha = float(tau), float(dt), float(dt / tau)
        self.sigma_rec, self.noise_scaling = float(sigma_rec), noise_scaling
        self.noise_gain = (math.sqrt(2.0 / self.alpha) if noise_scaling == "song"
                           else math.sqrt(2.0 * self.alpha))
        self.h0_std = float(h0_std)
        self.enforce_dale = bool(enforce_dale)

        sign = torch.ones(n_units)
        sign[n_exc:] = -1.0
        self.register_buffer("column_sign", sign)  # +1 for E columns, -1 for I columns

        rng = np.random.default_rng(seed)
        std = 1.0 / math.sqrt(n_units) if init_std is None else float(init_std)
        mu_e = 1.0 / math.sqrt(n_units)
        mu_i = (n_exc / self.n_inh) / math.sqrt(n_units)
        w_rec = np.empty((n_units, n_units))
        w_rec[:, :n_exc] = rng.normal(mu_e, std, (n_units, n_exc))
        w_rec[:, n_exc:] = -rng.normal(mu_i, std, (n_units, self.n_inh))
        w_rec = self._signed(w_rec, sign.numpy())
        w_rec *= spectral_radius / np.max(np.abs(np.linalg.eigvals(w_rec)))
        w_in = np.maximum(rng.normal(mu_e, std, (n_units, n_inputs)), 0.0)
        w_out = np.maximum(rng.normal(mu_e, std, (n_outputs, n_exc)), 0.0)

        self.w_rec = nn.Parameter(torch.tensor(w_rec, dtype=torch.float32))
        self.w_in = nn.Parameter(torch.tensor(w_in, dtype=torch.float32))
        self.b = nn.Parameter(torch.zeros(n_units))
        self.w_out = nn.Parameter(torch.tensor(w_out, dtype=torch.float32))
        self.b_out = nn.Parameter(torch.full((n_outputs,), float(b_out_init)))

    @staticmethod
    def _signed(w, sign):
        # zero every entry whose sign disagrees with its column's population (a projection)
        return np.where(w * sign[None, :] >= 0, w, 0.0)

    @torch.no_grad()
    def project_(self) -> None:
        """Project the weights onto Dale's law and the sign masks (no-op if not enforced).

        E columns of ``W_rec`` are clipped to >= 0, I columns to <= 0; ``W_in`` and ``W_out``
        to >= 0. A trainer calls this after each optimiser step.
        """
        if not self.enforce_dale:
            return
        s = self.column_sign[None, :]
        self.w_rec.copy_(s * torch.relu(s * self.w_rec))
        self.w_in.clamp_(min=0.0)
        self.w_out.clamp_(min=0.0)

    def dale_violations(self) -> int:
        """Number of weights that break Dale's law or the sign masks (0 when enforced)."""
        s = self.column_sign[None, :]
        return int(((s * self.w_rec) < 0).sum() + (self.w_in < 0).sum() + (self.w_out < 0).sum())

    def spectral_radius(self) -> float:
        """Largest eigenvalue modulus of the current ``W_rec``."""
        return float(np.max(np.abs(np.linalg.eigvals(self.w_rec.detach().cpu().numpy()))))

    def initial_state(self, batch_size: int, generator: torch.Generator | None = None,
                      random: bool = True) -> torch.Tensor:
        """h0 ~ N(0, h0_std^2) per trial (zeros when ``random`` is False), on the model's
        device, drawn from the CPU ``generator`` (:func:`motorloop.device.randn`)."""
        shape = (batch_size, self.n_units)
        if not random or self.h0_std == 0:
            return torch.zeros(shape, device=self.w_rec.device)
        return self.h0_std * randn(shape, generator, self.w_rec.device)

    def input_drive(self, u: torch.Tensor) -> torch.Tensor:
        """``W_in u + b`` for inputs (..., n_inputs); lets a caller precompute the task part."""
        return u @ self.w_in.T + self.b

    def step(self, h: torch.Tensor, drive: torch.Tensor,
             noise: torch.Tensor | None = None) -> torch.Tensor:
        """One Euler step given the input drive ``W_in u + b`` and a standard normal ``noise``."""
        pre = h @ self.w_rec.T + drive
        if noise is not None and self.sigma_rec > 0:
            pre = pre + (self.noise_gain * self.sigma_rec) * noise
        return (1.0 - self.alpha) * h + self.alpha * torch.tanh(pre)

    def readout(self, h: torch.Tensor) -> torch.Tensor:
        """Muscle excitations ``sigmoid(W_out h_E + b_out)`` in (0, 1)."""
        return torch.sigmoid(h[..., : self.n_exc] @ self.w_out.T + self.b_out)

    def forward(self, u: torch.Tensor, h: torch.Tensor,
                noise: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """One step from inputs ``u`` (batch, n_inputs): returns (excitations, new h)."""
        h = self.step(h, self.input_drive(u), noise)
        return self.readout(h), h

    def shape_signature(self) -> dict[str, tuple[int, ...]]:
        """Parameter shapes, to check a checkpoint against this model before loading it."""
        return {name: tuple(p.shape) for name, p in self.state_dict().items()}
