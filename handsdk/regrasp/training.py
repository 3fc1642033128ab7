"""Seed 000's training (Sec. IV-B, IV-C): stochastic gradient descent on mini-batches of 100 with a
momentum of 0.5 rising to 0.9 by epoch 2000, an L2 (squared error) loss, and

* the controller: learning rate 0.0001, L2 regularisation 0.0001;
* the autoencoder: layer-wise pre-training (learning rate 0.01, decay 0.99999, 5,000 epochs) then
  fine-tuning of the whole stack (0.1, 0.999999, 20,000 epochs), L1 regularisation 0.00001.

The seed's epoch counts are the ``paper`` presets; the defaults keep every rate and shorten the
epochs so a CPU finishes in minutes (the momentum ramp shortened in proportion). Our readings
where the seed is silent: the controller's loss is the squared error summed over a sample's
outputs and averaged over the mini-batch, the autoencoder's averaged over every value;
the learning rate decays once per update; the regularisation
covers the weights, not the biases.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
import torch
from torch import nn

from handsdk.interfaces.errors import ConfigurationError
from handsdk.regrasp.networks import FeedforwardController, StackedAutoencoder

BATCH = 100  # seed 000: "a minibatch size of 100"
MOMENTUM = (0.5, 0.9)
MOMENTUM_EPOCHS = 2000  # "After 2000 epochs, the momentum becomes 0.9"


@dataclass(frozen=True)
class SgdSchedule:
    """One SGD run: ``epochs`` over the data; lr ``lr * decay**update``; momentum rising linearly
    from 0.5 to 0.9 over ``momentum_epochs``; ``l1``/``l2`` penalties on the weights."""

    epochs: int
    lr: float
    decay: float = 1.0
    l1: float = 0.0
    l2: float = 0.0
    momentum_epochs: int = MOMENTUM_EPOCHS
    batch: int = BATCH

    def __post_init__(self) -> None:
        if self.epochs < 1 or self.batch < 1 or not self.lr > 0:
            raise ConfigurationError(f"an SGD schedule needs epochs >= 1, batch >= 1 and lr > 0, got {self}")

    def momentum(self, epoch: int) -> float:
        ramp = min(1.0, epoch / max(1, self.momentum_epochs))
        return MOMENTUM[0] + (MOMENTUM[1] - MOMENTUM[0]) * ramp

    def shortened(self, epochs: int) -> SgdSchedule:
        """The same rates over ``epochs``, the momentum ramp shortened in proportion."""
        ramp = max(1, round(self.momentum_epochs * epochs / self.epochs))
        return replace(self, epochs=epochs, momentum_epochs=min(ramp, self.momentum_epochs))


# Seed 000's schedules (the "paper" presets).
CONTROLLER_PAPER = SgdSchedule(epochs=10_000, lr=1e-4, l2=1e-4)
PRETRAIN_PAPER = SgdSchedule(epochs=5_000, lr=0.01, decay=0.99999, l1=1e-5)
FINETUNE_PAPER = SgdSchedule(epochs=20_000, lr=0.1, decay=0.999999, l1=1e-5)
# Defaults: minutes on a CPU.
CONTROLLER_DEFAULT = CONTROLLER_PAPER.shortened(500)
PRETRAIN_DEFAULT = PRETRAIN_PAPER.shortened(15)
FINETUNE_DEFAULT = FINETUNE_PAPER.shortened(80)
PRESETS = {
    "default": (CONTROLLER_DEFAULT, PRETRAIN_DEFAULT, FINETUNE_DEFAULT),
    "paper": (CONTROLLER_PAPER, PRETRAIN_PAPER, FINETUNE_PAPER),
}


def _penalty(params: list[nn.Parameter], schedule: SgdSchedule) -> torch.Tensor:
    total = torch.zeros(())
    for p in params:
        if p.dim() < 2:
            continue  # biases are not regularised
        if schedule.l1:
            total = total + schedule.l1 * p.abs().sum()
        if schedule.l2:
            total = total + schedule.l2 * (p * p).sum()
    return total


def sgd(params: list[nn.Parameter], loss_of: Callable[[torch.Tensor], torch.Tensor], n_samples: int,
        schedule: SgdSchedule, generator: torch.Generator) -> list[float]:
    """Run ``schedule`` on ``params``; ``loss_of(rows)`` is the mean loss of a mini-batch.
    Returns the mean training loss of each epoch."""
    opt = torch.optim.SGD(params, lr=schedule.lr, momentum=MOMENTUM[0])
    history = []
    update = 0
    for epoch in range(schedule.epochs):
        for group in opt.param_groups:
            group["momentum"] = schedule.momentum(epoch)
        order = torch.randperm(n_samples, generator=generator)
        total = 0.0
        for start in range(0, n_samples, schedule.batch):
            rows = order[start:start + schedule.batch]
            for group in opt.param_groups:
                group["lr"] = schedule.lr * schedule.decay**update
            opt.zero_grad()
            loss = loss_of(rows)
            torch.autograd.backward(loss + _penalty(params, schedule))
            opt.step()
            update += 1
            total += float(loss.detach()) * len(rows)
        history.append(total / n_samples)
    return history


def squared_error(prediction: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """The controller's loss: summed over a sample's outputs, averaged over the batch."""
    return ((prediction - target) ** 2).sum(dim=1).mean()


def mean_squared_error(prediction: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """The autoencoder's loss: averaged over every value (Fig. 10's measure; at the seed's
    learning rate of 0.1 a sum over the 93 values diverges)."""
    return ((prediction - target) ** 2).mean()


def train_controller(inputs: np.ndarray, targets: np.ndarray, schedule: SgdSchedule = CONTROLLER_DEFAULT,
                     seed: int = 0) -> tuple[FeedforwardController, list[float]]:
    """Fit a :class:`FeedforwardController` to normalised ``inputs`` (N, n) -> ``targets`` (N, 7)."""
    torch.manual_seed(seed)
    x = torch.as_tensor(inputs, dtype=torch.float32)
    y = torch.as_tensor(targets, dtype=torch.float32)
    net = FeedforwardController(x.shape[1], y.shape[1])
    gen = torch.Generator().manual_seed(seed)
    history = sgd(list(net.parameters()), lambda r: squared_error(net(x[r]), y[r]), len(x), schedule, gen)
    return net, history


def pretrain_layers(sae: StackedAutoencoder, x: torch.Tensor, schedule: SgdSchedule,
                    gen: torch.Generator) -> list[list[float]]:
    """Layer-wise: encoder layer k and its mirrored decoder learn to reproduce layer k-1's codes."""
    n = len(sae.encoders)
    histories = []
    for k in range(n):
        with torch.no_grad():
            below = sae.encode(x, depth=k)
        encoder, decoder = sae.encoders[k], sae.decoders[n - 1 - k]
        squash = k > 0  # the codes of a tanh layer are reproduced through tanh, the inputs linearly

        def loss_of(rows: torch.Tensor, enc: nn.Module = encoder, dec: nn.Module = decoder,
                    data: torch.Tensor = below, sq: bool = squash) -> torch.Tensor:
            out = dec(torch.tanh(enc(data[rows])))
            return mean_squared_error(torch.tanh(out) if sq else out, data[rows])

        params = list(encoder.parameters()) + list(decoder.parameters())
        histories.append(sgd(params, loss_of, len(x), schedule, gen))
    return histories


def train_autoencoder(inputs: np.ndarray, features: int, pretrain: SgdSchedule = PRETRAIN_DEFAULT,
                      finetune: SgdSchedule = FINETUNE_DEFAULT, seed: int = 0) -> tuple[StackedAutoencoder, list[float]]:
    """Pre-train layer by layer, then fine-tune the whole stack on normalised ``inputs`` (N, 93)."""
    torch.manual_seed(seed)
    x = torch.as_tensor(inputs, dtype=torch.float32)
    sae = StackedAutoencoder(x.shape[1], features)
    gen = torch.Generator().manual_seed(seed)
    pretrain_layers(sae, x, pretrain, gen)
    history = sgd(list(sae.parameters()), lambda r: mean_squared_error(sae(x[r]), x[r]), len(x), finetune, gen)
    return sae, history


def reconstruction_error(sae: StackedAutoencoder, inputs: np.ndarray) -> float:
    """Mean squared error per value (Fig. 10's measure) of ``sae`` on normalised ``inputs``."""
    with torch.no_grad():
        x = torch.as_tensor(inputs, dtype=torch.float32)
        return float(((sae(x) - x) ** 2).mean())
