"""The skill API: ``reset(obs, task=None)``, ``step(obs) -> JointTarget``, ``done``, ``info``.

A skill keeps its own state (an LSTM's hidden state, the phase of an interpolation), says when it
is done and why in a typed :class:`SkillInfo`, and only ever returns targets; the hand's safety
layer (:class:`~handsdk.control.safety.TargetGuard`, inside ``Hand.command``) limits them. Skills
import only interfaces, control and models: a skill never knows whether its hand is a CAN bus or
a MuJoCo model.

Tasks are the seeds' task parameter (seed 002): twist = -1, push = +1, values in between give
motions in between. Seed 001's translate is a motion of its own: it runs on its own postures
(``<object>_translate``, :func:`~handsdk.skills.postures.postures_name`), whose one goal sits at
task parameter 0.
"""

from __future__ import annotations

import enum
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.samples import JointTarget, Observation

TWIST = -1.0
PUSH = 1.0
TRANSLATE = 0.0  # on the translate postures only (see above)
TASKS = {"twist": TWIST, "push": PUSH, "translate": TRANSLATE}


def task_parameter(task: str | float | None, default: float = TWIST) -> float:
    """``"twist"`` -> -1, ``"push"`` -> +1, ``"translate"`` -> 0, a number in [-1, 1] as it is."""
    if task is None:
        return default
    if isinstance(task, str):
        try:
            return TASKS[task]
        except KeyError as err:
            raise ConfigurationError(f"unknown task {task!r}; known: {', '.join(TASKS)} or a number in [-1, 1]") from err
    value = float(task)
    if not -1.0 <= value <= 1.0:
        raise ConfigurationError(f"task parameter {value} outside [-1, 1] (twist -1, push +1)")
    return value


class DoneReason(enum.Enum):
    """Why a skill is done: ``GOAL_REACHED`` when its motion completed, ``TIMEOUT`` when a
    time limit of its own stopped it first; ``RUNNING`` while it is not done."""

    RUNNING = "running"
    GOAL_REACHED = "goal reached"
    TIMEOUT = "timeout"


@dataclass(frozen=True)
class SkillInfo:
    """What a skill says about itself after each step.

    Attributes:
        steps: control steps since ``reset``.
        progress: 0..1, how far along its motion the skill believes it is.
        task: the task parameter in use.
        reason: why the skill is done (``RUNNING`` while not).
        target_spread: rad, how far the targets moved over the last moments of the motion, on
            the joint that moved most (the learned skills say, once done; None: not measured).
    """

    steps: int = 0
    progress: float = 0.0
    task: float = TWIST
    reason: DoneReason = DoneReason.RUNNING
    target_spread: float | None = None


class Skill(ABC):
    """Base of every skill."""

    name: str = "skill"

    def __init__(self) -> None:
        self._info = SkillInfo()

    @property
    def info(self) -> SkillInfo:
        return self._info

    @property
    def done(self) -> bool:
        return self._info.reason is not DoneReason.RUNNING

    @abstractmethod
    def reset(self, obs: Observation, task: str | float | None = None) -> None:
        """Start a new motion from ``obs`` for ``task``."""

    @abstractmethod
    def step(self, obs: Observation) -> JointTarget:
        """The next joint target."""

    def start_from(self, start: np.ndarray) -> None:
        """The grasp holds ``start`` (16,) rad, not the designed start posture: a contact-guarded
        close (``Postures.grasp_force``) flexed on past it. Skills whose motion starts from the
        start posture move from ``start`` from the next ``reset`` on; the others ignore it."""
