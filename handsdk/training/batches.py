"""Turning dataset items into minibatches, written against the contract, not a dataset class.

An item is a mapping of tensors (see :mod:`handsdk.models.contract`): either one step (``joints``
shaped ``(8,)``) or one trial (``joints`` shaped ``(T, 8)``, optional ``mask`` ``(T,)``, optional
scalar ``trial``). :class:`Collator` stacks steps, or crops trials to random windows and pads them
to one length with ``mask`` marking the real steps. :func:`flatten_steps` turns a padded sequence
batch into a batch of steps for feed-forward networks.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence

import torch
from torch.utils.data import Dataset, default_collate

from handsdk.interfaces.errors import ConfigurationError

Item = Mapping[str, torch.Tensor]


def is_sequence_item(item: Item) -> bool:
    """Whether an item holds a trial (leading time dimension) rather than one step."""
    if "joints" not in item:
        raise ConfigurationError(f"a dataset item needs 'joints'; got keys {sorted(item)}")
    return torch.as_tensor(item["joints"]).dim() == 2


def _length(item: Item) -> int:
    if "mask" in item:
        return int(torch.as_tensor(item["mask"]).sum().item())
    return int(torch.as_tensor(item["joints"]).shape[0])


class Collator:
    """``collate_fn`` for a DataLoader.

    Args:
        window: crop each trial to a random window of this many steps (None: whole trials).
        generator: seeded source of the window positions (None: positions start at 0).
        start_windows: the fraction of windows that start at a trial's first step; the others
            start anywhere, uniformly.
    """

    def __init__(self, window: int | None = None, generator: torch.Generator | None = None,
                 start_windows: float = 0.0) -> None:
        if not 0.0 <= start_windows <= 1.0:
            raise ConfigurationError(f"start_windows must lie in [0, 1], not {start_windows}")
        self.window = window
        self.generator = generator
        self.start_windows = start_windows

    def _start(self, length: int) -> int:
        if self.window is None or length <= self.window:
            return 0
        if self.generator is None:
            return 0
        if self.start_windows and float(torch.rand((), generator=self.generator)) < self.start_windows:
            return 0
        return int(torch.randint(0, length - self.window + 1, (1,), generator=self.generator).item())

    def __call__(self, items: Sequence[Item]) -> dict[str, torch.Tensor]:
        if not is_sequence_item(items[0]):
            return dict(default_collate([dict(i) for i in items]))
        crops: list[dict[str, torch.Tensor]] = []
        for item in items:
            length = _length(item)
            start = self._start(length)
            stop = start + (length if self.window is None else min(self.window, length))
            crop = {}
            for key, value in item.items():
                value = torch.as_tensor(value)
                crop[key] = value[start:stop] if value.dim() >= 1 and key != "trial" else value
            crop.setdefault("mask", torch.ones(stop - start))
            crops.append(crop)
        longest = max(c["joints"].shape[0] for c in crops)
        out: dict[str, torch.Tensor] = {}
        for key in crops[0]:
            values = [c[key] for c in crops]
            if key == "trial" or values[0].dim() == 0:
                out[key] = torch.stack(values)
                continue
            padded = values[0].new_zeros((len(values), longest, *values[0].shape[1:]))
            for i, v in enumerate(values):
                padded[i, : v.shape[0]] = v
            out[key] = padded
        out["mask"] = out["mask"].float()
        return out


def flatten_steps(batch: Mapping[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """(B, T, ...) padded sequences -> (N, ...) real steps; step batches pass unchanged."""
    if batch["joints"].dim() != 3:
        return dict(batch)
    keep = batch["mask"].reshape(-1) > 0
    n_steps = batch["joints"].shape[0] * batch["joints"].shape[1]
    out = {}
    for key, value in batch.items():
        if key == "mask" or value.dim() < 2 or value.shape[0] * value.shape[1] != n_steps:
            continue
        out[key] = value.reshape(n_steps, *value.shape[2:])[keep]
    return out


class RepeatDataset(Dataset[Item]):
    """Each item of ``inner`` ``times`` times, so one epoch cuts several windows from a trial."""

    def __init__(self, inner: Dataset[Item], times: int) -> None:
        self.inner = inner
        self.times = times
        self._n = len(inner)  # type: ignore[arg-type]

    def __len__(self) -> int:
        return self._n * self.times

    def __getitem__(self, index: int) -> Item:
        return self.inner[index % self._n]


def iterate(dataset: Dataset[Item]) -> Iterator[Item]:
    """Items of a map-style dataset in order (for summaries)."""
    for i in range(len(dataset)):  # type: ignore[arg-type]
        yield dataset[i]


class StepsView(Dataset[Item]):
    """The real steps of a dataset of trials, one item per step (for feed-forward networks)."""

    def __init__(self, trials: Dataset[Item]) -> None:
        self.trials = trials
        self.index = [(i, t) for i, item in enumerate(iterate(trials)) for t in range(_length(item))]

    def __len__(self) -> int:
        return len(self.index)

    def __getitem__(self, index: int) -> Item:
        i, t = self.index[index]
        item = self.trials[i]
        return {k: torch.as_tensor(v)[t] for k, v in item.items() if k not in ("mask", "trial")}
