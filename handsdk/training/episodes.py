"""From recorded episodes to training and validation datasets (``handsdk.data`` underneath).

Split by trial, never by step, each task in the same proportion (seed 002 Sec. IV-A: 18 of 30
trials of each task for training); the validation set is normalised with the training set's
statistics. Feed-forward networks get :class:`handsdk.data.datasets.TransitionDataset` (steps),
recurrent ones :class:`handsdk.data.datasets.SequenceDataset` (whole trials, padded).
"""

from __future__ import annotations

import json
import logging
from collections import Counter
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from torch.utils.data import Dataset

from handsdk.data.episode import read_metadata
from handsdk.interfaces.errors import ConfigurationError
from handsdk.training.batches import Item

if TYPE_CHECKING:
    from handsdk.data.normalize import Normalizer

logger = logging.getLogger(__name__)


def find_episodes(roots: Sequence[str | Path], tasks: Sequence[str] | None = None) -> list[Path]:
    """Finished episode files under ``roots`` (folders or files), optionally of some tasks only.

    Raises:
        ConfigurationError: nothing found.
    """
    from handsdk.data.episode import episode_paths
    from handsdk.data.preprocess import task_labels

    paths = [p for root in roots for p in episode_paths(root, include_partial=False)]
    if tasks:
        paths = [p for p, t in zip(paths, task_labels(paths)) if t in tasks]
    if not paths:
        raise ConfigurationError(f"no finished episodes under {[str(r) for r in roots]} (tasks: {tasks or 'any'})")
    return paths


def split_episodes(paths: Sequence[Path], validation_fraction: float, seed: int) -> tuple[list[Path], list[Path]]:
    """(train, validation) episode files, stratified by task."""
    from handsdk.data.preprocess import split_by_trial, task_labels

    return split_by_trial(list(paths), validation_fraction, seed, groups=task_labels(paths))


def repeat_episodes(paths: Sequence[Path], repeats: Mapping[Path, int]) -> list[Path]:
    """``paths`` with each episode under a folder of ``repeats`` listed that many times.

    Weighs a small set (a new object's demonstrations among thousands of older episodes) more per
    epoch. Apply it to the training split only: repeated episodes in validation would count twice.
    """
    for root, times in repeats.items():
        if times < 1:
            raise ConfigurationError(f"repeat {root}: times must be at least 1, got {times}")

    def times_of(path: Path) -> int:
        return max((t for root, t in repeats.items() if is_under(path, [root])), default=1)

    return [path for path in paths for _ in range(times_of(path))]


def is_under(path: Path, roots: Sequence[str | Path]) -> bool:
    """Whether ``path`` is one of ``roots`` or inside one (symbolic links resolved)."""
    resolved = Path(path).resolve()
    return any(resolved.is_relative_to(Path(root).resolve()) for root in roots)


def episode_objects(paths: Sequence[Path]) -> list[str]:
    """``"<shape> <size mm>"`` of the objects in the episodes, with counts (for the card)."""
    counts: Counter[str] = Counter()
    for path in paths:
        raw = read_metadata(path).get("object", "")  # a damaged file: one typed error, no hang
        raw = json.dumps(raw) if isinstance(raw, dict) else str(raw)
        try:
            obj = json.loads(raw) if raw else {}
        except json.JSONDecodeError:
            obj = {"shape": raw}
        size = obj.get("size")
        label = f"{obj.get('shape', '?')} {size * 1000:.0f} mm" if isinstance(size, (int, float)) else str(obj.get("shape", "?"))
        counts[label] += 1
    return _counted(counts)


def episode_tasks(paths: Sequence[Path]) -> list[str]:
    """The episodes' task names with counts (``"translate x30"``, for the card): unlike the task
    parameter, a name tells translate (parameter 0 on its own postures) from the sweep's midpoint."""
    from handsdk.data.preprocess import task_labels

    return _counted(Counter(task_labels(paths)))


def _counted(counts: Counter[str]) -> list[str]:
    return [f"{k} x{v}" for k, v in sorted(counts.items())]


def episode_datasets(
    train_paths: Sequence[Path],
    val_paths: Sequence[Path],
    *,
    recurrent: bool,
    every: int = 1,
    min_joint_distance: float | None = None,
    joint_target: str = "measured",
    max_steps: int | None = None,
    normalizer: Normalizer | None = None,
    cut_lost_grasps: bool = False,
) -> tuple[Dataset[Item], Dataset[Item] | None]:
    """Datasets for a network; the validation set reuses the training set's normaliser.

    Args:
        train_paths, val_paths: episode files (split by trial).
        recurrent: whole trials (seed 002) instead of steps (seed 001).
        every: keep every n-th step of a trial (recurrent only; 1 keeps 100 Hz).
        min_joint_distance: Euclidean subsampling of near-duplicate steps (feed-forward only).
        joint_target: ``"measured"`` next joints (the seeds), the ``"commanded"`` targets, or
            the ``"correction"`` of the commanded targets to posture interpolation (see
            :class:`handsdk.data.datasets.TransitionDataset`).
        max_steps: the first steps of each trial only (the motion, without its hold).
        normalizer: statistics to normalise with (a card's, to fine-tune its network,
            from its ``Normalisation``) instead of the training set's.
        cut_lost_grasps: end dropped expert-labelled rollouts where their grasp was lost.
    """
    from handsdk.data.datasets import JOINT_TARGETS, SequenceDataset, TransitionDataset
    from handsdk.data.preprocess import Preprocessing

    if joint_target not in JOINT_TARGETS:
        raise ConfigurationError(f"joint_target must be one of {JOINT_TARGETS}, not {joint_target!r}")
    target = joint_target  # narrowed to a JointTarget by the check
    train: SequenceDataset | TransitionDataset
    val: SequenceDataset | TransitionDataset | None
    if recurrent:
        train = SequenceDataset(train_paths, normalizer=normalizer, every=every, joint_target=target,
                                max_steps=max_steps, cut_lost_grasps=cut_lost_grasps)
        val = SequenceDataset(val_paths, normalizer=train.normalizer, every=every, joint_target=target,
                              max_steps=max_steps, cut_lost_grasps=cut_lost_grasps) if val_paths else None
    else:
        pre = Preprocessing(min_joint_distance=min_joint_distance)
        train = TransitionDataset(train_paths, normalizer=normalizer, preprocessing=pre, joint_target=target,
                                  max_steps=max_steps, cut_lost_grasps=cut_lost_grasps)
        val = TransitionDataset(val_paths, normalizer=train.normalizer, joint_target=target,
                                max_steps=max_steps, cut_lost_grasps=cut_lost_grasps) if val_paths else None
    logger.info("datasets: %d training and %d validation items", len(train), len(val) if val else 0)
    return train, val
