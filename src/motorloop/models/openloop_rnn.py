"""The open-loop goal-driven RNN of P2 §2.2 (baseline 1): a scalar speed signal -> recorded EMG.

The classic goal-driven model of motor cortex (P2 refs. [20, 21]): a rate network that receives
only a task input, no sensory feedback, and is trained to produce the muscles' EMG. It follows
the continuous-time form of those models, Euler-stepped at the recordings' bin ``dt``::

    x_t = (1 - dt/tau) x_{t-1} + dt/tau (W_H r_{t-1} + W_I s + b),   x_{-1} = 0
    r_t = tanh(x_t)                                                   the units' rates
    y_t = W_Z r_t + b_Z                                               the EMG of every muscle

with ``s`` the constant task input (the cycling speed in Hz, the scalar the µSim controller
observes). ``r`` is the activity compared with the recorded neurons. The network starts at rest
(``x = 0``), so its trajectory is a function of the speed alone.

The leak matters: with ``dt / tau = 1`` (a discrete-time RNN such as µSim's) the network did
not learn the oscillating EMG from a constant input in 500 Adam steps (EMG R² near 0), with
``tau`` = 5 bins it did (config.yaml ``musim.openloop``).

Initial weights, all drawn from ``seed``: ``W_H ~ N(0, gain^2 / N)`` (``gain`` above 1 starts
the network chaotic, at 1 on the edge of it), ``W_I ~ N(0, 1)``, ``b = 0``, and the readout in
PyTorch's default ``Linear`` range.
"""

from __future__ import annotations

import math

import torch
from torch import nn

from motorloop.validation import check_integer, check_positive_real, check_real

__all__ = ["OpenLoopRNN"]


class OpenLoopRNN(nn.Module):
    """Rate RNN ``n_inputs -> n_hidden tanh units -> n_outputs`` (module docstring).

    Parameters
    ----------
    n_inputs : int
        Task inputs (1: the speed scalar).
    n_hidden : int
        Units (the model of motor cortex).
    n_outputs : int
        EMG channels.
    alpha : float
        ``dt / tau`` in (0, 1]: 1 is a discrete-time RNN, smaller values leaky units.
    gain : float
        Scale of the initial recurrent weights.
    seed : int
        Seed of the initial weights.
    """

    def __init__(self, n_inputs: int = 1, n_hidden: int = 256, n_outputs: int = 1,
                 alpha: float = 0.2, gain: float = 1.0, seed: int = 0):
        super().__init__()
        for name, value in (("n_inputs", n_inputs), ("n_hidden", n_hidden),
                            ("n_outputs", n_outputs)):
            check_integer(value, name, 1)
        check_real(alpha, "alpha (dt / tau)", 0, 1, exclusive_minimum=True)
        check_positive_real(gain, "gain", allow_zero=True)
        self.n_inputs, self.n_hidden, self.n_outputs = n_inputs, n_hidden, n_outputs
        self.alpha, self.gain = float(alpha), float(gain)
        self.w_in = nn.Parameter(torch.empty(n_hidden, n_inputs))
        self.w_rec = nn.Parameter(torch.empty(n_hidden, n_hidden))
        self.bias = nn.Parameter(torch.zeros(n_hidden))
        self.readout = nn.Linear(n_hidden, n_outputs)
        # a private generator: the weights depend on the seed only, not on earlier draws
        gen = torch.Generator().manual_seed(int(seed))
        with torch.no_grad():
            self.w_rec.normal_(0.0, self.gain / math.sqrt(n_hidden), generator=gen)
            self.w_in.normal_(0.0, 1.0, generator=gen)
            bound = 1.0 / math.sqrt(n_hidden)
            self.readout.weight.uniform_(-bound, bound, generator=gen)
            self.readout.bias.uniform_(-bound, bound, generator=gen)

    def forward(self, inputs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Run from rest.

        Parameters
        ----------
        inputs : Tensor (batch, time, n_inputs)

        Returns
        -------
        outputs : Tensor (batch, time, n_outputs)
            The EMG the network produces.
        rates : Tensor (batch, time, n_hidden)
            ``r_t = tanh(x_t)``.
        """
        if inputs.ndim != 3 or inputs.shape[-1] != self.n_inputs:
            raise ValueError(f"inputs must be (batch, time, {self.n_inputs}), got "
                             f"{tuple(inputs.shape)}")
        drive = inputs @ self.w_in.T + self.bias          # the input term of every step at once
        x = torch.zeros(inputs.shape[0], self.n_hidden, dtype=drive.dtype)
        r = torch.tanh(x)
        rates = []
        for t in range(inputs.shape[1]):
            x = x + self.alpha * (r @ self.w_rec.T + drive[:, t] - x)
            r = torch.tanh(x)
            rates.append(r)
        rates = torch.stack(rates, dim=1)
        return self.readout(rates), rates
