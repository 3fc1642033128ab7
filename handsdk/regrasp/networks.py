"""Seed 000's two networks (Sec. IV-B, IV-C, Fig. 5, Table I).

* :class:`FeedforwardController`: inputs (the 93 sensor values, or features of them, plus the size
  and optionally the shape code) -> one hidden layer of 100 tanh units -> the next motor angles.
* :class:`StackedAutoencoder`: 93 -> the hidden layers of one Table I row -> 93, tanh units; the
  smallest (centre) layer's activations are the features. The reconstruction layer is linear (the
  inputs span [-1, 1] and the seed names no output activation).
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn

from handsdk.interfaces.errors import ConfigurationError

HIDDEN_UNITS = 100  # seed 000 Sec. IV-B

# Seed 000 Table I: features -> the structure of the hidden layers.
TABLE_I: dict[int, tuple[int, ...]] = {
    90: (90,),
    80: (85, 80, 85),
    70: (80, 70, 80),
    60: (80, 70, 60, 70, 80),
    50: (80, 65, 50, 65, 80),
    40: (90, 75, 55, 40, 55, 75, 90),
    30: (90, 70, 50, 30, 50, 70, 90),
    20: (80, 60, 40, 20, 40, 60, 80),
    10: (70, 50, 30, 10, 30, 50, 70),
    5: (70, 50, 30, 10, 5, 10, 30, 50, 70),
    2: (70, 50, 30, 10, 2, 10, 30, 50, 70),
}


class FeedforwardController(nn.Module):
    """n_inputs -> 100 tanh -> n_outputs (linear), all in the normalised [-1, 1] space."""

    def __init__(self, n_inputs: int, n_outputs: int, hidden: int = HIDDEN_UNITS) -> None:
        super().__init__()
        self.hidden = nn.Linear(n_inputs, hidden)
        self.out = nn.Linear(hidden, n_outputs)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.out(torch.tanh(self.hidden(x)))  # type: ignore[no-any-return]


def encoder_widths(features: int) -> tuple[int, ...]:
    """The encoder half of a Table I structure: its layers down to the centre."""
    try:
        structure = TABLE_I[features]
    except KeyError as err:
        raise ConfigurationError(f"Table I has no {features}-feature autoencoder; it has {sorted(TABLE_I)}") from err
    return structure[: len(structure) // 2 + 1]


class StackedAutoencoder(nn.Module):
    """A Table I autoencoder on ``n_inputs`` values; the decoder mirrors the encoder."""

    def __init__(self, n_inputs: int, features: int) -> None:
        super().__init__()
        widths = (n_inputs, *encoder_widths(features))
        self.features = features
        self.widths = widths
        self.encoders = nn.ModuleList(nn.Linear(a, b) for a, b in zip(widths[:-1], widths[1:]))
        self.decoders = nn.ModuleList(nn.Linear(b, a) for a, b in reversed(list(zip(widths[:-1], widths[1:]))))

    def encode(self, x: torch.Tensor, depth: int | None = None) -> torch.Tensor:
        """The activations of encoder layer ``depth`` (default: the centre, the features)."""
        layers: Sequence[nn.Module] = list(self.encoders)[: depth if depth is not None else len(self.encoders)]
        for layer in layers:
            x = torch.tanh(layer(x))
        return x

    def decode(self, h: torch.Tensor) -> torch.Tensor:
        n = len(self.decoders)
        for k, layer in enumerate(self.decoders):
            h = layer(h)
            if k < n - 1:
                h = torch.tanh(h)
        return h

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.decode(self.encode(x))
