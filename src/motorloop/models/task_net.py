"""The task network of P1 (Table 1): abstract instructions -> 12 inputs of the RNN.

A two-layer perceptron, ``Linear(n_in, 64) -> tanh -> Linear(64, 12)``. Its input is the target
position (x, y) and the two GO channels (motor vigor, hold), 4 numbers; double reach shows both
targets, 6 numbers.
"""

from __future__ import annotations

import torch
from torch import nn

from motorloop.validation import check_integer


class TaskNet(nn.Module):
    """MLP ``n_inputs -> n_hidden (tanh) -> n_outputs``.

    Parameters
    ----------
    n_inputs : int
        4 (single target + GO channels) or 6 (double reach).
    n_hidden, n_outputs : int
        64 and 12 in P1.
    seed : int
        Seed of the initial weights (PyTorch's default ``Linear`` initialisation).
    """

    def __init__(self, n_inputs: int = 4, n_hidden: int = 64, n_outputs: int = 12, seed: int = 0):
        super().__init__()
        for name, value in (("n_inputs", n_inputs), ("n_hidden", n_hidden),
                            ("n_outputs", n_outputs)):
            check_integer(value, name, 1)
        self.n_inputs, self.n_hidden, self.n_outputs = n_inputs, n_hidden, n_outputs
        # a private generator: the weights depend on the seed only, not on earlier draws
        generator = torch.Generator().manual_seed(int(seed))
        self.hidden = nn.Linear(n_inputs, n_hidden)
        self.output = nn.Linear(n_hidden, n_outputs)
        with torch.no_grad():
            for layer in (self.hidden, self.output):
                bound = 1.0 / layer.in_features ** 0.5  # PyTorch's default Linear bounds
                layer.weight.uniform_(-bound, bound, generator=generator)
                layer.bias.uniform_(-bound, bound, generator=generator)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Map task inputs (..., n_inputs) to RNN task inputs (..., n_outputs)."""
        if x.shape[-1] != self.n_inputs:
            raise ValueError(f"task input has {x.shape[-1]} channels, the task net expects "
                             f"{self.n_inputs}")
        return self.output(torch.tanh(self.hidden(x)))
