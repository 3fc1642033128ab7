"""What every learned controller shares: one forward signature, its inputs, its outputs.

A controller maps a batch (the mapping of :mod:`handsdk.models.contract`) to a prediction of the
next step and, when recurrent, a new state::

    prediction, state = net(batch, state)   # prediction: (B, out) or (B, T, out)

Feed-forward networks accept any leading dimensions and return ``state`` unchanged (``None``);
recurrent ones take ``(B, T, ...)`` and carry ``state`` between calls (``None`` starts from zeros).
``config()`` returns the constructor's keyword arguments, which is what a card stores, so
``type(net)(**net.config())`` rebuilds the same network.

Also the building blocks both seeds use (He initialisation, ReLU stacks with dropout, the
per-fingertip CNN encoder), so the two seed modules hold only what differs.

This module imports torch and :mod:`handsdk.models.contract` only.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import torch
from torch import nn

from handsdk.interfaces.errors import ConfigurationError
from handsdk.models.contract import GRID_SHAPE, INPUT_SHAPES, N_FINGERTIPS, N_JOINTS, check_parts, output_size

Batch = Mapping[str, torch.Tensor]
State = tuple[torch.Tensor, torch.Tensor] | None


class Controller(nn.Module):
    """Base of the seeds' networks.

    Attributes:
        is_recurrent: whether the network carries state in time (needs sequences to train).
        input_keys: batch keys the forward pass reads.
        output_parts: parts of the predicted vector (see :mod:`handsdk.models.contract`).
    """

    is_recurrent: bool = False  # a class constant, except in an ensemble (its members')
    input_keys: tuple[str, ...]
    output_parts: tuple[str, ...]

    def __init__(self, output_parts: Sequence[str], residual_joints: bool = False) -> None:
        super().__init__()
        self.output_parts = check_parts(output_parts)
        self.residual_joints = residual_joints
        self.output_size = output_size(self.output_parts)
        self._config: dict[str, Any] = {}

    def config(self) -> dict[str, Any]:
        """Constructor keyword arguments (JSON-serialisable) that rebuild this network."""
        return dict(self._config)

    def _remember(self, **kwargs: Any) -> None:
        self._config = {k: list(v) if isinstance(v, tuple) else v for k, v in kwargs.items()}

    def check_batch(self, batch: Batch) -> None:
        """Raise :class:`ConfigurationError` if a key is missing or has the wrong trailing shape."""
        for key in self.input_keys:
            if key not in batch:
                raise ConfigurationError(
                    f"{type(self).__name__} needs batch key {key!r}; got {sorted(batch)}"
                )
            want = INPUT_SHAPES.get(key)
            got = tuple(batch[key].shape)
            if want is not None and got[len(got) - len(want):] != want:
                raise ConfigurationError(f"batch key {key!r} has shape {got}, expected (..., {want})")

    def forward(self, batch: Batch, state: State = None) -> tuple[torch.Tensor, State]:
        raise NotImplementedError

    def finish(self, head: torch.Tensor, batch: Batch) -> torch.Tensor:
        """The prediction from the output layer: with ``residual_joints`` the joint part is the
        current joints plus the layer's output. At 100 Hz the joints move a few hundredths of
        their range per step, so a network that must reproduce them absolutely spends its
        capacity on an identity map; the residual form learns only the motion."""
        if not self.residual_joints:
            return head
        n = N_JOINTS
        return torch.cat([head[..., :n] + batch["joints"], head[..., n:]], dim=-1)


def he_init(module: nn.Module) -> None:
    """He (Kaiming) initialisation for ReLU networks (seed 001 Sec. IV-B), zero biases."""
    for m in module.modules():
        if isinstance(m, (nn.Linear, nn.Conv2d)):
            nn.init.kaiming_normal_(m.weight, nonlinearity="relu")
            if m.bias is not None:
                nn.init.zeros_(m.bias)


def relu_stack(sizes: Sequence[int], dropout: float, dropout_at: Sequence[int]) -> nn.Sequential:
    """Linear + ReLU layers ``sizes[0] -> sizes[1] -> ...``; dropout after the layers listed
    (0-based) in ``dropout_at``."""
    layers: list[nn.Module] = []
    for i, (n_in, n_out) in enumerate(zip(sizes[:-1], sizes[1:])):
        layers += [nn.Linear(n_in, n_out), nn.ReLU()]
        if i in dropout_at and dropout > 0:
            layers.append(nn.Dropout(dropout))
    return nn.Sequential(*layers)


class TactileEncoder(nn.Module):
    """One CNN per fingertip (no weight sharing, seed 001 Sec. IV-A), then FC compression.

    Each fingertip's ``(channels, 6, 5)`` map passes 3x3 convolutions with stride 1 and ReLU; the
    papers do not state the padding, and four unpadded 3x3 layers cannot fit a 6x5 map, so the
    maps are zero-padded to keep 6x5 ("same"). The two flattened outputs are concatenated and
    compressed by ReLU FC layers (seed 001: 2000-200-20; seed 002: 200-20) to ``fc_sizes[-1]``
    features for both fingertips together.

    Args:
        in_channels: 3 (x y z) or 1 (z only, seed 001 architecture II).
        conv_channels: output channels of each convolution.
        fc_sizes: widths of the FC (uSkin) layers.
        dropout: rate.
        conv_dropout_at: 0-based convolutions followed by dropout.
        fc_dropout_at: 0-based FC (uSkin) layers followed by dropout.
    """

    def __init__(
        self,
        in_channels: int,
        conv_channels: Sequence[int],
        fc_sizes: Sequence[int],
        dropout: float,
        conv_dropout_at: Sequence[int],
        fc_dropout_at: Sequence[int],
    ) -> None:
        super().__init__()
        self.in_channels = in_channels
        self.fingertips = nn.ModuleList()
        for _ in range(N_FINGERTIPS):
            layers: list[nn.Module] = []
            n_in = in_channels
            for i, n_out in enumerate(conv_channels):
                layers += [nn.Conv2d(n_in, n_out, kernel_size=3, stride=1, padding=1), nn.ReLU()]
                if i in conv_dropout_at and dropout > 0:
                    layers.append(nn.Dropout(dropout))
                n_in = n_out
            layers.append(nn.Flatten())
            self.fingertips.append(nn.Sequential(*layers))
        flat = N_FINGERTIPS * conv_channels[-1] * GRID_SHAPE[0] * GRID_SHAPE[1]
        self.compress = relu_stack([flat, *fc_sizes], dropout, fc_dropout_at)
        self.n_features = fc_sizes[-1]

    def forward(self, tactile: torch.Tensor) -> torch.Tensor:
        """(..., 2, 3, 6, 5) -> (..., n_features)."""
        lead = tactile.shape[:-4]
        maps = tactile.reshape(-1, *tactile.shape[-4:])
        if self.in_channels == 1:
            maps = maps[:, :, 2:3]  # the normal (z) axis
        feats = [net(maps[:, i]) for i, net in enumerate(self.fingertips)]
        compressed: torch.Tensor = self.compress(torch.cat(feats, dim=-1))
        return compressed.reshape(*lead, self.n_features)
