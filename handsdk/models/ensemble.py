"""Several networks of one architecture run side by side, their predictions averaged.

Where averaging two fine-tunes' *weights* (:mod:`handsdk.models.averaging`) blends what they do
into one network, an ensemble keeps each network whole and averages what they *predict* at every
step, each carrying its own recurrent state. It costs one forward pass per member. Because the
members share their normalisation, the mean of their normalised predictions is the mean of
their predictions in physical units.

A recurrent ensemble's state is its members' LSTM states stacked along the layer axis, so it is
the same ``(h, c)`` pair every caller already carries.

The mix may follow the task parameter (seed 002: twist -1, push +1): ``weights`` hold at -1,
``push_weights`` at +1, and a value between mixes the two linearly (clamped outside [-1, 1]).
So one member can serve a task alone while the other task borrows from both, e.g. a network
that twists best kept pure for the twist while the push averages it with one that pushes
untrained objects better.

>>> import torch
>>> from handsdk.models.registry import build
>>> nets = [build("seed001-IV") for _ in range(2)]
>>> both = Ensemble(nets, [0.5, 0.5])
>>> batch = {"joints": torch.zeros(1, 8), "wrench": torch.zeros(1, 12)}
>>> mean = (nets[0](batch)[0] + nets[1](batch)[0]) / 2
>>> bool(torch.allclose(both(batch)[0], mean))
True
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from torch import nn

from handsdk.interfaces.errors import ConfigurationError
from handsdk.models.base import Batch, Controller, State


class Ensemble(Controller):
    """The weighted mean of ``members``' predictions.

    Args:
        members: two or more networks of one class and configuration (their cards' architecture).
        weights: one per member, non-negative, summing to 1.
        push_weights: the same at task parameter +1 when the mix follows the task (``weights``
            then hold at -1); None mixes with ``weights`` whatever the task.

    Raises:
        ConfigurationError: fewer than two members, members that differ in class or
            configuration, weights that are not one per member or do not sum to 1, or
            ``push_weights`` for members that do not read the task parameter.
    """

    def __init__(self, members: Sequence[Controller], weights: Sequence[float],
                 push_weights: Sequence[float] | None = None) -> None:
        if len(members) < 2:
            raise ConfigurationError("an ensemble needs at least two networks")
        first = members[0]
        if any(type(m) is not type(first) or m.config() != first.config() for m in members[1:]):
            raise ConfigurationError("an ensemble's networks must share one architecture and its arguments")
        for mix in (weights, push_weights or weights):
            if len(mix) != len(members) or any(not w >= 0 for w in mix) or not math.isclose(sum(mix), 1.0):
                raise ConfigurationError(f"an ensemble of {len(members)} needs one non-negative weight each,"
                                         f" summing to 1; got {list(mix)}")
        if push_weights is not None and "task" not in first.input_keys:
            raise ConfigurationError(f"a mix that follows the task needs networks that read the task parameter;"
                                     f" these read {list(first.input_keys)}")
        super().__init__(first.output_parts)
        self.members = nn.ModuleList(members)
        self.mix = [float(w) for w in weights]  # the weight of each member's prediction (at twist, -1)
        self.push_mix = None if push_weights is None else [float(w) for w in push_weights]  # at push, +1
        self.input_keys = first.input_keys
        self.is_recurrent = first.is_recurrent
        # what a card stores as kwargs: the members' arguments (its ``ensemble`` holds the mix)
        self._remember(**first.config())

    def forward(self, batch: Batch, state: State = None) -> tuple[torch.Tensor, State]:
        states: list[State] = [None] * len(self.members)
        if state is not None:  # stacked along the layer axis, one block per member
            states = list(zip(state[0].chunk(len(self.members)), state[1].chunk(len(self.members))))
        predictions, new_states = [], []
        for member, member_state in zip(self.members, states):
            prediction, new_state = member(batch, member_state)
            predictions.append(prediction)
            new_states.append(new_state)
        mean = sum((w * p for w, p in zip(self._weights(batch), predictions)), torch.zeros_like(predictions[0]))
        if not self.is_recurrent:
            return mean, None
        return mean, (torch.cat([s[0] for s in new_states if s is not None]),
                      torch.cat([s[1] for s in new_states if s is not None]))

    def _weights(self, batch: Batch) -> list[float] | list[torch.Tensor]:
        """Each member's weight: a number, or (..., 1) per sample where the mix follows the task."""
        if self.push_mix is None:
            return self.mix
        # 0 at twist (-1), 1 at push (+1); exactly 0 or 1 there, so a member weighted 1 at a
        # task predicts there exactly as it does alone
        towards_push = ((batch["task"].float() + 1) / 2).clamp(0.0, 1.0)
        return [(1 - towards_push) * w + towards_push * p for w, p in zip(self.mix, self.push_mix)]
