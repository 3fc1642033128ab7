"""Training configuration and its presets.

Two presets per architecture:

- ``quick`` (the default): minutes on a CPU. Adam at 1e-3, early stopping on the validation
  loss; recurrent networks train on random windows of 100 steps (1 s) cut from each trial,
  feed-forward ones on a fixed number of minibatches per epoch. Good enough for a working
  controller from the simulated demonstrations; not the papers' budget. Measured for
  seed002-III on seed 002's data size (36 training + 24 validation trials of 400 steps,
  synthetic): 60 epochs, 540 optimiser steps, 6.2 min on 2 shared CPU cores.
- ``paper``: the seeds' published settings, for a GPU and a lot of patience. Seed 001 (Sec.
  IV-B): Adam lr 1e-5, betas 0.9/0.999, eps 1e-8, minibatch 100, up to 35,000 epochs. Seed 002
  (Sec. IV-B, Table I): lr 1e-5 (1e-4 for the PB network IV), batch 36 (18 for II, trained per
  task), 25,000 / 27,000 / 28,000 / 28,000 epochs for I-IV, whole trials per sequence.

>>> preset("quick", "seed002-III").window
100
>>> preset("paper", "seed001-I").epochs
35000
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from handsdk.interfaces.errors import ConfigurationError

PresetName = Literal["quick", "paper"]


class TrainConfig(BaseModel):
    """How to train one controller. Every field has the quick preset's value as default."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    epochs: int = Field(60, ge=1, description="upper bound on passes over the training data")
    batch_size: int = Field(16, ge=1, description="items per minibatch (steps or windows)")
    optimiser: Literal["adam", "sgd"] = Field(
        "adam", description="adam (the seeds'), or sgd with momentum: a step in proportion to each"
        " weight's gradient, where Adam moves every weight by about the learning rate"
    )
    momentum: float = Field(0.9, ge=0, lt=1, description="sgd only: the momentum")
    learning_rate: float = Field(1e-3, gt=0, description="step size")
    pb_learning_rate: float | None = Field(
        1e-2, gt=0, description="Adam step size of parametric-bias values (None: learning_rate); PB"
        " vectors see one trial's gradient each, so they need a larger step than shared weights"
    )
    betas: tuple[float, float] = Field((0.9, 0.999), description="Adam decay rates (seeds: 0.9, 0.999)")
    eps: float = Field(1e-8, gt=0, description="Adam epsilon (seeds: 1e-8)")
    weight_decay: float = Field(0.0, ge=0, description="L2 penalty; the seeds use none")
    anchor: float = Field(
        0.0, ge=0, description="L2-SP: adds anchor/2 * sum((w - w_start)^2) over the learning weights to"
        " the training loss, pulling a fine-tune towards the weights it started from (0: none). Unlike"
        " an average of the start and a fine-tune, it moves most the weights the new data needs"
    )
    grad_clip: float | None = Field(1.0, gt=0, description="max gradient norm; guards the LSTM against spikes")
    patience: int | None = Field(15, ge=1, description="epochs without validation improvement before stopping")
    min_delta: float = Field(0.0, ge=0, description="smallest validation loss decrease that counts")
    window: int | None = Field(100, ge=2, description="recurrent nets: steps per training window; None = whole trials")
    windows_per_item: int = Field(4, ge=1, description="recurrent nets: random windows cut from each trial per epoch")
    start_windows: float = Field(
        0.0, ge=0, le=1, description="recurrent nets: fraction of windows cut from a trial's first step. A"
        " controller in use starts every motion there from a zero state; uniform windows train that"
        " step once in (length - window + 1)"
    )
    steps_per_epoch: int | None = Field(None, ge=1, description="feed-forward nets: minibatches per epoch; None = all data")
    part_weights: dict[str, float] = Field(
        default_factory=dict, description="loss weight per output part (joints, wrench, tactile,"
        " tactile_z); missing parts weigh 1, as in the seeds' plain MSE"
    )
    frozen: tuple[str, ...] = Field(
        (), description="parameter-name prefixes (e.g. encoder., lstm.) kept as they are: only the"
        " other parameters learn. For fine-tunes that must not move what the frozen layers hold"
    )
    seed: int = Field(0, description="seeds torch, the data order and the windows")
    device: Literal["auto", "cpu", "cuda"] = Field("auto", description="auto = CUDA when available")
    val_batch_size: int = Field(64, ge=1, description="items per validation batch")
    checkpoint_every: int = Field(10, ge=1, description="epochs between 'last' checkpoints")


def preset(name: str, architecture: str) -> TrainConfig:
    """The ``quick`` or ``paper`` configuration for an architecture name (``seed002-III``...)."""
    seed001 = architecture.startswith("seed001")
    if name == "quick":
        if seed001:
            return TrainConfig(epochs=15, batch_size=100, patience=5, steps_per_epoch=100)
        return TrainConfig()
    if name == "paper":
        if seed001:
            return TrainConfig(
                epochs=35000, batch_size=100, learning_rate=1e-5, grad_clip=None, patience=None,
                steps_per_epoch=None,
            )
        epochs = {"seed002-I": 25000, "seed002-II": 27000}.get(architecture, 28000)
        return TrainConfig(
            epochs=epochs,
            batch_size=18 if architecture == "seed002-II" else 36,
            learning_rate=1e-4 if architecture == "seed002-IV" else 1e-5,
            pb_learning_rate=None,
            grad_clip=None,
            patience=None,
            window=None,
            windows_per_item=1,
        )
    raise ConfigurationError(f"unknown training preset {name!r}; known: quick, paper")
