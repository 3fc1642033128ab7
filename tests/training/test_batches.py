"""Collation: steps stacked, trials cropped to windows and padded, sequences flattened."""

from __future__ import annotations

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from handsdk.interfaces.errors import ConfigurationError
from handsdk.training.batches import Collator, RepeatDataset, StepsView, flatten_steps
from handsdk.training.synthetic import SyntheticSteps, SyntheticTrials

torch.set_num_threads(1)


def test_steps_are_stacked() -> None:
    steps = SyntheticSteps(2, 5)
    batch = Collator()([steps[i] for i in range(4)])
    assert batch["joints"].shape == (4, 8) and batch["tactile"].shape == (4, 2, 3, 6, 5)
    assert "mask" not in batch


@settings(max_examples=20, deadline=None)
@given(st.lists(st.integers(3, 20), min_size=1, max_size=4), st.integers(2, 12), st.integers(0, 99))
def test_windows_are_real_steps_padded_with_a_mask(lengths: list[int], window: int, seed: int) -> None:
    items = []
    for i, n in enumerate(lengths):
        item = dict(SyntheticTrials(1, n, seed=i)[0])
        item["joints"] = torch.arange(n, dtype=torch.float32)[:, None].repeat(1, 8)  # step index
        items.append(item)
    batch = Collator(window, torch.Generator().manual_seed(seed))(items)
    longest = min(window, max(lengths))
    assert batch["joints"].shape == (len(lengths), longest, 8)
    for i, n in enumerate(lengths):
        real = int(batch["mask"][i].sum())
        assert real == min(window, n)
        steps = batch["joints"][i, :real, 0]
        assert torch.equal(steps, steps[0] + torch.arange(real))  # consecutive steps of one trial
        assert steps[-1] < n and torch.all(batch["joints"][i, real:] == 0)
    assert batch["trial"].shape == (len(lengths),)


def _counting_trials(n: int, length: int) -> list[dict[str, torch.Tensor]]:
    items = []
    for i in range(n):
        item = dict(SyntheticTrials(1, length, seed=i)[0])
        item["joints"] = torch.arange(length, dtype=torch.float32)[:, None].repeat(1, 8)  # step index
        items.append(item)
    return items


@settings(max_examples=20, deadline=None)
@given(st.floats(0.0, 1.0), st.integers(0, 99))
def test_start_windows_cut_that_share_from_the_first_step(share: float, seed: int) -> None:
    items = _counting_trials(400, 50)
    batch = Collator(10, torch.Generator().manual_seed(seed), start_windows=share)(items)
    first = batch["joints"][:, 0, 0]
    at_start = float((first == 0).float().mean())
    # uniform windows start at step 0 once in 41; the rest of that share is the option's
    expected = share + (1 - share) / 41
    assert abs(at_start - expected) < 0.1
    assert int(batch["mask"].sum()) == 400 * 10  # every window is whole


def test_start_windows_outside_0_1_are_refused() -> None:
    with pytest.raises(ConfigurationError, match=r"\[0, 1\]"):
        Collator(10, start_windows=1.5)


def test_flatten_keeps_only_real_steps() -> None:
    trials = SyntheticTrials(3, 6)
    batch = Collator(4, torch.Generator().manual_seed(0))([trials[i] for i in range(3)])
    batch["mask"][0, 2:] = 0
    flat = flatten_steps(batch)
    assert flat["joints"].shape == (10, 8) and flat["next_tactile"].shape == (10, 2, 3, 6, 5)
    assert "trial" not in flat and "mask" not in flat


def test_steps_view_and_repeat() -> None:
    trials = SyntheticTrials(2, 7)
    view = StepsView(trials)
    assert len(view) == 14
    assert torch.equal(view[8]["joints"], trials[1]["joints"][1])
    assert len(RepeatDataset(trials, 3)) == 6 and RepeatDataset(trials, 3)[5] is trials[1]
