"""Seed 001's feed-forward controllers, architectures I-V (its Table I and Sec. IV-B).

One step in, the next step out: the network reads joints, F/T and taxel maps at time t and
predicts them at t + 10 ms; only the joints drive the hand.

======= ============ ======================================= ======= =====================
arch    network      inputs                                  in      outputs
======= ============ ======================================= ======= =====================
I       CNN          3-axis taxels, F/T, joints              200     164 (all)
II      CNN          z-axis taxels, F/T, joints              80      68 (joints, F/T, z)
III     CNN          3-axis taxels, joints                   188     152 (joints, taxels)
IV      MLP          F/T, joints                             20      20 (joints, F/T)
V       MLP          3-axis taxels (6x5 padded), F/T, joints 200     164 (all)
======= ============ ======================================= ======= =====================

Layers (Table I): convolutions 3->14->28->56->112 (3x3, stride 1, ReLU), FC (uSkin)
2000-200-20, then the FC (all) stack: the concatenation (40 for I) -> 100 -> 150 -> output, ReLU
everywhere but the output. Dropout 0.5 after the 2nd and 3rd convolution, the 1st and 2nd FC
(uSkin) and the 1st FC (all); He initialisation. Table I lists "1st FC (all inputs)" with the
width of the concatenation (40, 28, 20, 200), so we read it as the input of the stack and put its
dropout after the first hidden layer (100); the text's "3rd FC layer (all) provided outputs with
a size of 164" is then the output layer.

>>> import torch
>>> from handsdk.models.contract import INPUT_SHAPES
>>> net = Seed001Net(tactile_fc=(64, 20)).eval()
>>> batch = {k: torch.zeros(4, *s) for k, s in INPUT_SHAPES.items()}
>>> net(batch)[0].shape
torch.Size([4, 164])
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import torch

from handsdk.interfaces.errors import ConfigurationError
from handsdk.models.base import Batch, Controller, State, TactileEncoder, he_init, relu_stack
from handsdk.models.contract import N_JOINTS, N_WRENCH, flat_tactile

TactileAxes = Literal["xyz", "z", "none"]
Encoder = Literal["cnn", "flat"]


def default_parts(tactile_axes: TactileAxes, use_wrench: bool) -> tuple[str, ...]:
    """Outputs equal to the inputs used (seed 001 Table I "Output")."""
    parts = ["joints"]
    if use_wrench:
        parts.append("wrench")
    if tactile_axes == "xyz":
        parts.append("tactile")
    elif tactile_axes == "z":
        parts.append("tactile_z")
    return tuple(parts)


class Seed001Net(Controller):
    """A seed 001 controller; the defaults are architecture I.

    Args:
        tactile_axes: taxel channels used: ``"xyz"`` (U3D), ``"z"`` (U1D) or ``"none"``.
        encoder: ``"cnn"`` (per-fingertip CNN) or ``"flat"`` (the 6x5x3 maps flattened into the
            MLP, architecture V).
        use_wrench: feed the two 6-axis F/T readings.
        conv_channels: output channels of the four convolutions.
        tactile_fc: widths of the FC (uSkin) layers; the last is the tactile feature size.
        hidden: widths of the hidden FC (all) layers.
        dropout: rate (0.5 in the paper).
        output_parts: predicted parts; ``None`` = the inputs used (Table I).
        residual_joints: predict the change of the joints and add the current joints (not in the
            paper, which predicts the next joints directly; see :class:`Controller`).
    """

    def __init__(
        self,
        *,
        tactile_axes: TactileAxes = "xyz",
        encoder: Encoder = "cnn",
        use_wrench: bool = True,
        conv_channels: Sequence[int] = (14, 28, 56, 112),
        tactile_fc: Sequence[int] = (2000, 200, 20),
        hidden: Sequence[int] = (100, 150),
        dropout: float = 0.5,
        output_parts: Sequence[str] | None = None,
        residual_joints: bool = False,
    ) -> None:
        if tactile_axes not in ("xyz", "z", "none") or encoder not in ("cnn", "flat"):
            raise ConfigurationError(f"bad tactile_axes={tactile_axes!r} or encoder={encoder!r}")
        if encoder == "flat" and tactile_axes == "z":
            raise ConfigurationError("the flat (MLP) encoder takes 3-axis taxels only")
        parts = tuple(output_parts) if output_parts is not None else default_parts(tactile_axes, use_wrench)
        super().__init__(parts, residual_joints)
        self._remember(
            tactile_axes=tactile_axes, encoder=encoder, use_wrench=use_wrench,
            conv_channels=tuple(conv_channels), tactile_fc=tuple(tactile_fc), hidden=tuple(hidden),
            dropout=dropout, output_parts=parts, residual_joints=residual_joints,
        )
        keys = ["joints"] + (["wrench"] if use_wrench else []) + (["tactile"] if tactile_axes != "none" else [])
        self.input_keys = tuple(keys)
        self.tactile_axes, self.encoder_kind, self.use_wrench = tactile_axes, encoder, use_wrench
        n_in = N_JOINTS + (N_WRENCH if use_wrench else 0)
        self.encoder: TactileEncoder | None = None
        if tactile_axes != "none" and encoder == "cnn":
            self.encoder = TactileEncoder(
                3 if tactile_axes == "xyz" else 1, conv_channels, tactile_fc, dropout,
                conv_dropout_at=(1, 2), fc_dropout_at=(0, 1),
            )
            n_in += self.encoder.n_features
        elif tactile_axes != "none":
            n_in += 2 * 3 * 30  # the padded 6x5x3 maps of both fingertips (arch V: 180)
        self.body = relu_stack([n_in, *hidden], dropout, dropout_at=(0,))
        self.head = torch.nn.Linear(hidden[-1], self.output_size)
        he_init(self)

    def forward(self, batch: Batch, state: State = None) -> tuple[torch.Tensor, State]:
        pieces = [batch["joints"]]
        if self.use_wrench:
            pieces.append(batch["wrench"])
        if self.encoder is not None:
            pieces.append(self.encoder(batch["tactile"]))
        elif self.tactile_axes != "none":
            pieces.append(flat_tactile(batch["tactile"], padded=True))
        return self.finish(self.head(self.body(torch.cat(pieces, dim=-1))), batch), state

