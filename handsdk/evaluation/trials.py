"""What names one planned episode of an evaluation: its protocol, controller, task, object,
offset and seed (:class:`Trial`), and how tasks are spelled in tables."""

from __future__ import annotations

from dataclasses import dataclass

# how tasks are spelled, and interpolation control's name: the controller vocabulary's
from handsdk.controllers import BASELINE, TASK_NAMES, TaskSpec, task_label

__all__ = ["BASELINE", "TASK_NAMES", "TaskSpec", "Trial", "task_label"]


@dataclass(frozen=True)
class Trial:
    """One planned episode."""

    protocol: str  # "success", "grid" or "sweep"
    controller: str
    task: TaskSpec
    object: str
    offset: tuple[float, float, float]
    seed: int
