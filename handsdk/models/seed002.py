"""Seed 002's recurrent controllers, architectures I-IV (its Table I and Sec. IV-B, IV-C).

======= =============== ============================================ ======= ==========
arch    network         inputs                                       in      outputs
======= =============== ============================================ ======= ==========
I       LSTM            taxels (144), F/T, joints, task parameter    165     164
II      CNN-LSTM        taxel maps (180), F/T, joints                200     164
III     CNN-LSTM        taxel maps, F/T, joints, task parameter      201     164
IV      CNN-LSTM + PB   taxel maps, joints, parametric bias          189     8 (joints)
======= =============== ============================================ ======= ==========

Layers: convolutions 3->14->28 (3x3, stride 1, ReLU, zero-padded to keep 6x5), FC (uSkin)
200-20, the concatenation (41 for III) -> FC 100 -> FC 200 -> LSTM 200 -> output. Dropout 0.5
after the 1st and 2nd convolution, the 1st FC (uSkin) and the 1st FC (all); He initialisation for
the ReLU layers. The paper says ReLU is used "for all the layers including Conv., LSTM"; we keep
PyTorch's standard (tanh) LSTM cell, whose fused kernels are what make CPU training fast.

The task parameter is twist -1, push +1 (seed 002 abstract; its Fig. 3 caption says the opposite,
and the abstract and Sec. IV-B agree with each other, so we follow them).

Parametric bias (architecture IV, Sec. IV-C): a trainable value, initialised at 0, attached where
the task parameter would be, and trained jointly with the weights. ``pb_mode="trial"`` keeps one
PB per training trial (the paper's Fig. 8: a point per trial) and needs the batch key ``trial``;
``pb_mode="task"`` keeps one PB per task. For control the network needs one PB per task: in trial
mode :meth:`Seed002Net.update_task_pb` picks, as the paper does, the largest twist PB and the
smallest push PB when twist lies above push (and the reverse otherwise), so the two tasks lie
clearly apart. A task parameter between -1 and +1 then interpolates linearly between the two.

>>> import torch
>>> from handsdk.models.contract import INPUT_SHAPES
>>> net = Seed002Net().eval()
>>> batch = {k: torch.zeros(2, 7, *s) for k, s in INPUT_SHAPES.items()}
>>> out, (h, c) = net(batch)
>>> tuple(out.shape), tuple(h.shape)
((2, 7, 164), (1, 2, 200))
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import torch
from torch import nn

from handsdk.interfaces.errors import ConfigurationError
from handsdk.models.base import Batch, Controller, State, TactileEncoder, he_init, relu_stack
from handsdk.models.contract import FULL_OUTPUT, N_FINGERTIPS, N_JOINTS, N_TAXELS, N_WRENCH, flat_tactile

Conditioning = Literal["none", "task", "pb"]
Encoder = Literal["cnn", "flat", "none"]


class Seed002Net(Controller):
    """A seed 002 controller; the defaults are architecture III (CNN-LSTM with the task parameter).

    Args:
        encoder: ``"cnn"`` (per-fingertip CNN), ``"flat"`` (the 144 taxel values, architecture I)
            or ``"none"``: no taxel input at all (an ablation, not in seed 002; the outputs stay
            as given, so only what the network reads differs).
        conditioning: ``"none"`` (II), ``"task"`` (I, III) or ``"pb"`` (IV).
        use_wrench: feed the two 6-axis F/T readings (all but IV).
        conv_channels: output channels of the convolutions.
        tactile_fc: widths of the FC (uSkin) layers; the last is the tactile feature size.
        hidden: widths of the FC (all) layers before the LSTM.
        lstm_size: LSTM units.
        dropout: rate (0.5 in the paper).
        output_parts: predicted parts (IV: joints only).
        pb_mode: ``"trial"`` or ``"task"``, one PB per training trial or per task.
        n_pb: number of PB vectors (trials in trial mode, 2 in task mode).
        pb_size: length of each PB vector (1 in the paper).
        residual_joints: predict the change of the joints and add the current joints (not in the
            paper; see :class:`Controller`).
    """

    is_recurrent = True
    task_pb: torch.Tensor  # a buffer (pb_mode 'trial': the PBs chosen for control)

    def __init__(
        self,
        *,
        encoder: Encoder = "cnn",
        conditioning: Conditioning = "task",
        use_wrench: bool = True,
        conv_channels: Sequence[int] = (14, 28),
        tactile_fc: Sequence[int] = (200, 20),
        hidden: Sequence[int] = (100, 200),
        lstm_size: int = 200,
        dropout: float = 0.5,
        output_parts: Sequence[str] = FULL_OUTPUT,
        pb_mode: Literal["trial", "task"] = "task",
        n_pb: int = 2,
        pb_size: int = 1,
        residual_joints: bool = False,
    ) -> None:
        if encoder not in ("cnn", "flat", "none") or conditioning not in ("none", "task", "pb"):
            raise ConfigurationError(f"bad encoder={encoder!r} or conditioning={conditioning!r}")
        if pb_mode not in ("trial", "task") or (pb_mode == "task" and n_pb != 2) or n_pb < 1:
            raise ConfigurationError(f"bad pb_mode={pb_mode!r} with n_pb={n_pb} (task mode has 2)")
        super().__init__(output_parts, residual_joints)
        self._remember(
            encoder=encoder, conditioning=conditioning, use_wrench=use_wrench,
            conv_channels=tuple(conv_channels), tactile_fc=tuple(tactile_fc), hidden=tuple(hidden),
            lstm_size=lstm_size, dropout=dropout, output_parts=self.output_parts, pb_mode=pb_mode,
            n_pb=n_pb, pb_size=pb_size, residual_joints=residual_joints,
        )
        self.encoder_kind, self.conditioning, self.use_wrench = encoder, conditioning, use_wrench
        self.pb_mode = pb_mode
        keys = ["joints"] + (["tactile"] if encoder != "none" else []) + (["wrench"] if use_wrench else [])
        self.input_keys = tuple(keys + (["task"] if conditioning != "none" else []))
        n_in = N_JOINTS + (N_WRENCH if use_wrench else 0)
        self.encoder: TactileEncoder | None = None
        if encoder == "cnn":
            self.encoder = TactileEncoder(
                3, conv_channels, tactile_fc, dropout, conv_dropout_at=(0, 1), fc_dropout_at=(0,)
            )
            n_in += self.encoder.n_features
        elif encoder == "flat":
            n_in += N_FINGERTIPS * N_TAXELS * 3
        n_in += {"none": 0, "task": 1, "pb": pb_size}[conditioning]
        self.body = relu_stack([n_in, *hidden], dropout, dropout_at=(0,))
        self.lstm = nn.LSTM(hidden[-1], lstm_size, batch_first=True)
        self.head = nn.Linear(lstm_size, self.output_size)
        he_init(self)
        if conditioning == "pb":
            self.pb = nn.Parameter(torch.zeros(n_pb, pb_size))
            self.register_buffer("task_pb", torch.zeros(2, pb_size))  # row 0 twist, row 1 push

    def _task_pb(self, task: torch.Tensor) -> torch.Tensor:
        """(..., 1) task parameter -> (..., pb_size), linear between the twist and push PBs."""
        table = self.pb if self.pb_mode == "task" else self.task_pb
        weight = (task.clamp(-1.0, 1.0) + 1.0) * 0.5
        return table[0] + weight * (table[1] - table[0])

    def _conditioning(self, batch: Batch, like: torch.Tensor) -> list[torch.Tensor]:
        if self.conditioning == "none":
            return []
        if self.conditioning == "task":
            return [batch["task"]]
        if "pb" in batch:
            pb = batch["pb"] if batch["pb"].dim() == 3 else batch["pb"].unsqueeze(1)
        elif self.training and self.pb_mode == "trial":
            if "trial" not in batch:
                raise ConfigurationError("per-trial parametric bias needs the batch key 'trial'")
            pb = self.pb[batch["trial"].long()].unsqueeze(1).expand(*like.shape[:2], -1)
        else:
            pb = self._task_pb(batch["task"])
        return [pb.expand(*like.shape[:-1], pb.shape[-1])]

    @torch.no_grad()
    def update_task_pb(self, trial_task: torch.Tensor) -> None:
        """Choose the twist and push PBs from the per-trial PBs (trial mode only).

        Args:
            trial_task: (n_pb,) the task parameter of each trial (< 0 twist, > 0 push); NaN for
                an index no training trial used.
        """
        if self.conditioning != "pb" or self.pb_mode != "trial":
            return
        twist = self.pb[trial_task < 0]
        push = self.pb[trial_task > 0]
        if len(twist) == 0 or len(push) == 0:
            self.task_pb.copy_(torch.cat([twist, push]).mean(0).expand_as(self.task_pb))
            return
        if twist[:, 0].mean() >= push[:, 0].mean():
            self.task_pb[0] = twist[twist[:, 0].argmax()]
            self.task_pb[1] = push[push[:, 0].argmin()]
        else:
            self.task_pb[0] = twist[twist[:, 0].argmin()]
            self.task_pb[1] = push[push[:, 0].argmax()]

    def forward(self, batch: Batch, state: State = None) -> tuple[torch.Tensor, State]:
        joints = batch["joints"]
        if joints.dim() != 3:
            raise ConfigurationError(f"a recurrent network takes (B, T, ...) batches, got {tuple(joints.shape)}")
        pieces = [joints]
        if self.use_wrench:
            pieces.append(batch["wrench"])
        if self.encoder is not None:
            pieces.append(self.encoder(batch["tactile"]))
        elif self.encoder_kind == "flat":
            pieces.append(flat_tactile(batch["tactile"], padded=False))
        pieces += self._conditioning(batch, joints)
        features = self.body(torch.cat(pieces, dim=-1))
        out, new_state = self.lstm(features, state)
        return self.finish(self.head(out), batch), (new_state[0], new_state[1])
