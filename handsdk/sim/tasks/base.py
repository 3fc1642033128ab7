"""The task API: what a trial does with the simulated world, apart from the physics (the split
of dm_control's ``Task`` from its ``Physics``).

A task places the object (by the stage's ground truth), says when an episode has run long
enough, and judges it from ground truth. The skill that runs in between, and the grasp before
it, see only the rig's interfaces; the task alone sees the world.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy.typing as npt

from handsdk.interfaces.errors import ConfigurationError
from handsdk.rig import Rig
from handsdk.sim.backends import WORLD_KEY
from handsdk.sim.tasks.outcome import Outcome
from handsdk.sim.world import World


def world_of(rig: Rig) -> World:
    """The MuJoCo world under ``rig``.

    Raises:
        ConfigurationError: the rig is not simulated (ground truth needs a MuJoCo rig).
    """
    try:
        return rig.resources.shared[WORLD_KEY]  # type: ignore[no-any-return]
    except KeyError as err:
        raise ConfigurationError(
            f"rig {rig.config.name!r} has no MuJoCo world: placing and judging by ground truth need a"
            " MuJoCo rig") from err


class Task(ABC):
    """One kind of trial.

    Attributes:
        name: what outcomes and logs call it.
        parameter: the task parameter a skill runs it with (twist -1, push +1, seed 002).
    """

    name: str
    parameter: float

    @abstractmethod
    def place(self, rig: Rig, offset: npt.ArrayLike) -> None:
        """Start an episode: the object held by the stage at ``offset`` (m, stage frame), the
        hand at rest around it, ready for the grasp."""

    @abstractmethod
    def step_limit(self, period: float) -> int:
        """The most control steps (of ``period`` s) a skill runs before the episode ends."""

    @abstractmethod
    def judge(self, rig: Rig, offset: npt.ArrayLike, steps: int, controller: str) -> Outcome:
        """The outcome as the world stands now, after ``steps`` control steps of ``controller``."""
