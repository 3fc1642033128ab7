"""Presets: the papers' published settings and the quick default."""

from __future__ import annotations

import pytest
from pydantic import ValidationError

from handsdk.interfaces.errors import ConfigurationError
from handsdk.training.config import TrainConfig, preset


def test_paper_presets_are_the_published_values() -> None:
    s1 = preset("paper", "seed001-I")
    assert (s1.epochs, s1.batch_size, s1.learning_rate, s1.betas, s1.eps) == (35000, 100, 1e-5, (0.9, 0.999), 1e-8)
    expect = {"seed002-I": (25000, 36, 1e-5), "seed002-II": (27000, 18, 1e-5), "seed002-III": (28000, 36, 1e-5),
              "seed002-IV": (28000, 36, 1e-4)}
    for name, (epochs, batch, lr) in expect.items():
        c = preset("paper", name)
        assert (c.epochs, c.batch_size, c.learning_rate, c.window) == (epochs, batch, lr, None)


def test_quick_is_the_default_and_unknowns_are_refused() -> None:
    assert preset("quick", "seed002-III") == TrainConfig()
    assert preset("quick", "seed001-I").steps_per_epoch == 100
    with pytest.raises(ConfigurationError):
        preset("slow", "seed002-III")
    with pytest.raises(ValidationError):
        TrainConfig(epoch=3)  # type: ignore[call-arg]
