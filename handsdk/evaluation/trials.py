"""What names one planned episode of an evaluation: its protocol, controller, task, object,
offset and seed (:class:`Trial`), and how tasks are spelled in tables."""

from __future__ import annotations

from dataclasses import dataclass

from handsdk.skills.base import PUSH, TWIST

BASELINE = "interpolation"  # interpolation control's label, and its name among the controllers
TASK_NAMES = {TWIST: "twist", PUSH: "push"}

# A task of the success and grid protocols: a task parameter on the twist-push axis, or
# "translate" (seed 001's motion, on the object's translate postures).
TaskSpec = float | str


def task_label(task: TaskSpec) -> str:
    """``-1.0`` -> ``"twist"``, ``1.0`` -> ``"push"``, ``0.5`` -> ``"+0.5"``, a name as it is."""
    return task if isinstance(task, str) else TASK_NAMES.get(task, f"{task:+.1f}")


@dataclass(frozen=True)
class Trial:
    """One planned episode."""

    protocol: str  # "success", "grid" or "sweep"
    controller: str
    task: TaskSpec
    object: str
    offset: tuple[float, float, float]
    seed: int
