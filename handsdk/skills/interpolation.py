"""Posture interpolation control as a skill (the seeds' baseline, seeds 001 and 002).

From the start posture, joint targets move linearly to the goal posture of the task over
``duration`` s, then hold it. It does not look at the sensors: that is why it fails from
off-centre grasps, and why the learned skills exist.

>>> from handsdk.skills.postures import load_postures
>>> skill = InterpolationSkill(load_postures("sphere_40"))
>>> skill.name
'interpolation'
"""

from __future__ import annotations

import dataclasses

import numpy as np

from handsdk.interfaces.samples import JointTarget, Observation
from handsdk.skills.base import DoneReason, Skill, SkillInfo, task_parameter
from handsdk.skills.postures import Postures


class InterpolationSkill(Skill):
    """Args:
        postures: start and goal postures for the object.
        period: s, control period of the loop calling ``step``.
        hold: s, how long to hold the goal before reporting done.
    """

    name = "interpolation"

    def __init__(self, postures: Postures, period: float = 0.01, hold: float = 0.5) -> None:
        super().__init__()
        self.postures = postures
        self.period = period
        self.hold = hold
        self._steps = 0

    def reset(self, obs: Observation, task: str | float | None = None) -> None:
        self.postures.check_task(task)
        tau = task_parameter(task)
        self._steps = 0
        self._info = SkillInfo(task=tau)

    def start_from(self, start: np.ndarray) -> None:
        self.postures = self.postures.starting_at(start)

    def step(self, obs: Observation) -> JointTarget:
        self._steps += 1
        elapsed = self._steps * self.period
        progress = min(1.0, elapsed / self.postures.duration)
        target = self.postures.interpolated(self._info.task, elapsed)
        reason = DoneReason.GOAL_REACHED if elapsed >= self.postures.duration + self.hold else DoneReason.RUNNING
        self._info = dataclasses.replace(self._info, steps=self._steps, progress=progress, reason=reason)
        return JointTarget(target, timestamp=obs.time)
