"""Tiny synthetic demonstrations that follow the tensor contract, for tests, benchmarks and
``handsdk train --synthetic`` smoke runs. Not physics: a learnable toy.

Each trial has a task (twist -1 or push +1) and a hidden initial offset of the object on the
fingertips. The joints move towards a goal that depends on the task and on the offset; the offset
shows only in the taxel maps (a blob whose centre encodes it) and, weakly, in the F/T wrench. A
network that reads the taxels predicts the next joints better than one that does not, which is
the property the seeds' comparisons rest on.

>>> trials = SyntheticTrials(n_trials=4, length=20)
>>> item = trials[0]
>>> tuple(item["tactile"].shape), tuple(item["mask"].shape), int(item["trial"])
((20, 2, 3, 6, 5), (20,), 0)
"""

from __future__ import annotations

import numpy as np
import torch
from torch.utils.data import Dataset

from handsdk.models.contract import GRID_SHAPE, TAXEL_MASK
from handsdk.models.normalisation import Normalisation

_ROWS, _COLS = np.meshgrid(np.arange(GRID_SHAPE[0]), np.arange(GRID_SHAPE[1]), indexing="ij")


def _trial(rng: np.random.Generator, task: float, length: int) -> dict[str, np.ndarray]:
    offset = rng.uniform(-1.0, 1.0, size=2)
    goal = np.concatenate([np.full(4, 0.5 * task), np.full(4, -0.5 * task)]) + 0.3 * np.repeat(offset, 4)
    joints = np.zeros((length + 1, 8))
    joints[0] = rng.normal(0.0, 0.05, size=8)
    for t in range(length):
        joints[t + 1] = joints[t] + 0.05 * (goal - joints[t])
    progress = np.linspace(0.0, 1.0, length + 1)[:, None]
    centre_r = 2.5 + 1.5 * offset[0] + task * progress  # (T+1, 1)
    centre_c = 2.0 + 1.5 * offset[1] + 0.0 * progress
    blob = np.exp(-((_ROWS.reshape(1, -1) - centre_r) ** 2 + (_COLS.reshape(1, -1) - centre_c) ** 2) / 2.0)
    blob = blob.reshape(length + 1, *GRID_SHAPE) * TAXEL_MASK
    tactile = np.zeros((length + 1, 2, 3, *GRID_SHAPE))
    for tip in range(2):
        tactile[:, tip, 0] = blob * offset[0] * 0.5
        tactile[:, tip, 1] = blob * offset[1] * 0.5
        tactile[:, tip, 2] = 2.0 * blob - 1.0 * TAXEL_MASK
    wrench = (np.tile(0.2 * offset, 6)[None] + 0.3 * task) * progress  # (T+1, 12)
    noise = rng.normal(0.0, 0.01, size=tactile.shape) * TAXEL_MASK
    tactile = np.clip(tactile + noise, -1.0, 1.0)
    return {"joints": joints, "wrench": np.clip(wrench, -1, 1), "tactile": tactile}


class SyntheticTrials(Dataset[dict[str, torch.Tensor]]):
    """Trials as sequence items: every contract key with a leading time axis, ``mask`` and
    ``trial``. Tasks alternate twist, push, twist, ...

    Args:
        n_trials: number of trials.
        length: steps per trial.
        seed: makes the data reproducible.
        tasks: task parameters to cycle through.
    """

    def __init__(self, n_trials: int = 8, length: int = 50, seed: int = 0, tasks: tuple[float, ...] = (-1.0, 1.0)) -> None:
        rng = np.random.default_rng(seed)
        self.items: list[dict[str, torch.Tensor]] = []
        for i in range(n_trials):
            task = tasks[i % len(tasks)]
            raw = _trial(rng, task, length)
            item = {k: torch.tensor(v[:-1], dtype=torch.float32) for k, v in raw.items()}
            item.update({f"next_{k}": torch.tensor(v[1:], dtype=torch.float32) for k, v in raw.items()})
            item["task"] = torch.full((length, 1), task, dtype=torch.float32)
            item["next_task"] = item["task"].clone()
            item["mask"] = torch.ones(length)
            item["trial"] = torch.tensor(i, dtype=torch.int64)
            self.items.append(item)
        self.normalisation = Normalisation.from_arrays(
            joints=(-np.ones(8), np.ones(8)), wrench=(-np.ones(12), np.ones(12)), tactile=(-1.0 * np.ones(3), np.ones(3))
        )

    def __len__(self) -> int:
        return len(self.items)

    def __getitem__(self, index: int) -> dict[str, torch.Tensor]:
        return self.items[index]


class SyntheticSteps(Dataset[dict[str, torch.Tensor]]):
    """The steps of :class:`SyntheticTrials`, one item per step (for feed-forward networks)."""

    def __init__(self, n_trials: int = 8, length: int = 50, seed: int = 0, tasks: tuple[float, ...] = (-1.0, 1.0)) -> None:
        trials = SyntheticTrials(n_trials, length, seed, tasks)
        self.normalisation = trials.normalisation
        self.steps = [
            {k: v[t] for k, v in item.items() if k not in ("mask", "trial")}
            for item in trials.items
            for t in range(length)
        ]

    def __len__(self) -> int:
        return len(self.steps)

    def __getitem__(self, index: int) -> dict[str, torch.Tensor]:
        return self.steps[index]
