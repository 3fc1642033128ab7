"""Rehearsal by distillation: joint targets from the network being fine-tuned.

Fine-tuning on older episodes with their recorded labels pulls a network towards what those labels
say, which is not what the network does where it was taught by episodes no longer on disk (issue
6, items 11-13: every rebuilt round traded one object for another). :class:`TeacherJoints` keeps
the inputs of chosen trials but replaces their joint targets by the initial network's own
predictions, so the loss on them only penalises drifting from what the network already does, while
the other trials (new expert-labelled rollouts) teach new corrections. The other output parts
(F/T, taxels) keep their recorded next steps: they are measured physics, not a choice.

The teacher runs once, before training, over each whole trial from a zero state, as the controller
runs in closed loop; a training window cut from the trial later learns those same targets.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Set

import torch
from torch.utils.data import Dataset

from handsdk.interfaces.errors import ConfigurationError
from handsdk.models.base import Controller
from handsdk.models.contract import joint_part
from handsdk.progress import progress
from handsdk.training.batches import Collator, Item, is_sequence_item

logger = logging.getLogger(__name__)


class TeacherJoints(Dataset[Item]):
    """``inner``'s items, with ``next_joints`` from ``teacher`` for the trials in ``trials``.

    Args:
        inner: a dataset of whole trials whose items carry ``trial`` (``SequenceDataset``).
        teacher: the network whose predictions become the targets. It runs here, once, in eval
            mode without gradients (its mode is restored), so it may be the very network that is
            trained next.
        trials: the ``trial`` values of the items to relabel; the others pass unchanged.
        batch_size: trials per teacher forward pass.
        quiet: no progress bar.

    Raises:
        ConfigurationError: items that are single steps, or carry no ``trial``.
    """

    def __init__(self, inner: Dataset[Item], teacher: Controller, trials: Set[int], *,
                 batch_size: int = 32, quiet: bool = False) -> None:
        self.inner = inner
        self._n = len(inner)  # type: ignore[arg-type]
        if self._n and not is_sequence_item(inner[0]):
            raise ConfigurationError("distillation relabels whole trials; this dataset's items are single steps")
        chosen = [i for i in range(self._n) if _trial(inner[i]) in trials]
        self.targets: dict[int, torch.Tensor] = {}
        teacher_mode = teacher.training
        teacher.eval()
        collate = Collator()
        bar = progress(len(chosen), "teacher targets", "trials", quiet=quiet)
        with torch.no_grad():
            for start in range(0, len(chosen), batch_size):
                indices = chosen[start:start + batch_size]
                items = [inner[i] for i in indices]
                batch = collate(items)
                prediction, _ = teacher(batch)
                joints = joint_part(prediction) * batch["mask"].unsqueeze(-1)
                for row, (i, item) in enumerate(zip(indices, items)):
                    self.targets[i] = joints[row, : item["next_joints"].shape[0]].clone()
                bar.update(len(indices))
        bar.close()
        teacher.train(teacher_mode)
        logger.info("distillation: %d of %d trials take the teacher's joint targets", len(chosen), self._n)

    def __len__(self) -> int:
        return self._n

    def __getitem__(self, index: int) -> Item:
        item = self.inner[index]
        target = self.targets.get(index)
        if target is None:
            return item
        return {**item, "next_joints": target}

    def __getattr__(self, name: str) -> object:
        # normalisation, joint_target, n_episodes...: what the trainer and card read off the dataset
        if name == "inner":
            raise AttributeError(name)
        return getattr(self.inner, name)


def _trial(item: Mapping[str, torch.Tensor]) -> int:
    if "trial" not in item:
        raise ConfigurationError("distillation needs items that carry 'trial' (a SequenceDataset's)")
    return int(item["trial"])
