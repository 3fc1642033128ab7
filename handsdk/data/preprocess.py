"""The seeds' preprocessing: which steps of an episode become training samples, and splits.

* low-force removal (seed 000 Sec. III: "time steps with a low resultant force were removed");
* Euclidean-distance subsampling of near-duplicate states (seed 004 Sec. III: a state is used
  when its normalised joint angles are more than 0.008 from the last used state);
* random down-sampling (seed 000 Sec. III);
* train/validation splits by trial, never by time step (seed 002 Sec. IV-A: 18 of 30 trials of
  each task for training).

They apply in that order, per episode. Each returns step indices, so they compose.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TypeVar

import numpy as np
import numpy.typing as npt

from handsdk.data.features import StepArrays, resultant_force
from handsdk.data.normalize import Normalizer
from handsdk.interfaces.errors import ConfigurationError

Indices = npt.NDArray[np.int64]
T = TypeVar("T")


@dataclass(frozen=True)
class Preprocessing:
    """Which steps to keep.

    Attributes:
        min_force: N; drop steps whose resultant fingertip force is below it (None: keep all).
        min_joint_distance: keep a step only if its normalised joints are at least this far
            (Euclidean) from the last kept step; seed 004 uses 0.008 (None: off).
        keep_fraction: random down-sampling, fraction of the remaining steps kept (1.0: off).
        seed: for the random down-sampling.
    """

    min_force: float | None = None
    min_joint_distance: float | None = None
    keep_fraction: float = 1.0
    seed: int = 0

    def __post_init__(self) -> None:
        if not 0.0 < self.keep_fraction <= 1.0:
            raise ConfigurationError(f"keep_fraction must be in (0, 1], got {self.keep_fraction}")


def above_force(arrays: StepArrays, steps: Indices, min_force: float) -> Indices:
    """The steps whose resultant fingertip force is at least ``min_force`` N."""
    return steps[resultant_force(arrays)[steps] >= min_force]


def distinct_states(joints_normalised: npt.NDArray[np.float64], steps: Indices, min_distance: float) -> Indices:
    """Greedy: keep the first step, then each step at least ``min_distance`` from the last kept."""
    kept: list[int] = []
    last: npt.NDArray[np.float64] | None = None
    for k in steps:
        q = joints_normalised[k]
        if last is None or float(np.linalg.norm(q - last)) >= min_distance:
            kept.append(int(k))
            last = q
    return np.array(kept, dtype=np.int64)


def random_subset(steps: Indices, fraction: float, rng: np.random.Generator) -> Indices:
    """A random ``fraction`` of ``steps`` (at least one if any), in their original order."""
    if fraction >= 1.0 or steps.size == 0:
        return steps
    n = max(1, round(fraction * steps.size))
    return np.sort(rng.choice(steps, size=n, replace=False))


def select_steps(
    arrays: StepArrays, candidates: Indices, options: Preprocessing, normalizer: Normalizer,
    rng: np.random.Generator,
) -> Indices:
    """Apply the options, in order, to the candidate steps of one episode."""
    steps = candidates
    if options.min_force is not None:
        steps = above_force(arrays, steps, options.min_force)
    if options.min_joint_distance is not None:
        steps = distinct_states(normalizer.normalise("joints", arrays.joints), steps, options.min_joint_distance)
    return random_subset(steps, options.keep_fraction, rng)


def split_by_trial(
    episodes: Sequence[T], validation_fraction: float = 0.4, seed: int = 0,
    groups: Sequence[str] | None = None,
) -> tuple[list[T], list[T]]:
    """Split whole episodes into (train, validation); steps of one trial never cross.

    Args:
        episodes: paths or episodes.
        validation_fraction: of each group (seed 002: 12 of 30 = 0.4).
        seed: which trials go where.
        groups: a label per episode (its task) so each task is split in the same proportion.
    """
    if not 0.0 <= validation_fraction < 1.0:
        raise ConfigurationError(f"validation_fraction must be in [0, 1), got {validation_fraction}")
    labels = list(groups) if groups is not None else [""] * len(episodes)
    rng = np.random.default_rng(seed)
    train: list[int] = []
    val: list[int] = []
    for label in sorted(set(labels)):
        members = [i for i, g in enumerate(labels) if g == label]
        order = rng.permutation(members)
        n_val = round(validation_fraction * len(members))
        if n_val == len(members) and len(members) > 1:
            n_val -= 1
        val += [int(i) for i in order[:n_val]]
        train += [int(i) for i in order[n_val:]]
    return [episodes[i] for i in sorted(train)], [episodes[i] for i in sorted(val)]


def task_labels(paths: Sequence[str | Path]) -> list[str]:
    """The ``task`` attribute of each episode file (for :func:`split_by_trial`'s groups)."""
    import h5py

    out = []
    for p in paths:
        with h5py.File(p, "r", swmr=True, locking=False) as f:
            task = f.attrs.get("task", "")
            out.append(task.decode() if isinstance(task, bytes) else str(task))
    return out
