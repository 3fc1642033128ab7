"""Several networks of one architecture run side by side, their predictions averaged.

Where averaging two fine-tunes' *weights* (:mod:`handsdk.models.averaging`) blends what they do
into one network, an ensemble keeps each network whole and averages what they *predict* at every
step, each carrying its own recurrent state. It costs one forward pass per member. Because the
members share their normalisation, the mean of their normalised predictions is the mean of
their predictions in physical units.

A recurrent ensemble's state is its members' LSTM states stacked along the layer axis, so it is
the same ``(h, c)`` pair every caller already carries.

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
from typing import Sequence

import torch
from torch import nn

from handsdk.interfaces.errors import ConfigurationError
from handsdk.models.base import Batch, Controller, State


class Ensemble(Controller):
    """The weighted mean of ``members``' predictions.

    Args:
        members: two or more networks of one class and configuration (their cards' architecture).
        weights: one per member, non-negative, summing to 1.

    Raises:
        ConfigurationError: fewer than two members, members that differ in class or
            configuration, or weights that are not one per member or do not sum to 1.
    """

    def __init__(self, members: Sequence[Controller], weights: Sequence[float]) -> None:
        if len(members) < 2:
            raise ConfigurationError("an ensemble needs at least two networks")
        first = members[0]
        if any(type(m) is not type(first) or m.config() != first.config() for m in members[1:]):
            raise ConfigurationError("an ensemble's networks must share one architecture and its arguments")
        if len(weights) != len(members) or any(not w >= 0 for w in weights) or not math.isclose(sum(weights), 1.0):
            raise ConfigurationError(f"an ensemble of {len(members)} needs one non-negative weight each,"
                                     f" summing to 1; got {list(weights)}")
        super().__init__(first.output_parts)
        self.members = nn.ModuleList(members)
        self.mix = [float(w) for w in weights]  # the weight of each member's prediction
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
        mean = sum((w * p for w, p in zip(self.mix, predictions)), torch.zeros_like(predictions[0]))
        if not self.is_recurrent:
            return mean, None
        return mean, (torch.cat([s[0] for s in new_states if s is not None]),
                      torch.cat([s[1] for s in new_states if s is not None]))
