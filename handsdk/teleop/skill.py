"""Glove teleoperation as a skill: each step, the glove's newest frame through a mapping to the
hand's motors (seed 000 Sec. III-B: demonstrations were recorded this way)."""

from __future__ import annotations

import dataclasses

import numpy as np
import numpy.typing as npt

from handsdk.interfaces.glove import Glove
from handsdk.interfaces.samples import JointTarget, Observation
from handsdk.interfaces.specs import HandSpec
from handsdk.skills.base import DoneReason, Skill, SkillInfo
from handsdk.teleop.twendy_glove import GloveMapping


class GloveTeleoperation(Skill):
    """Args:
        glove: a connected glove (a driver, a replay, the simulated operator).
        mapping: sensors -> motors; ``base`` (rad) for the motors it leaves out.
        duration: s after which the skill reports done (the operator's trial length).
    """

    name = "glove_teleoperation"

    def __init__(self, glove: Glove, mapping: GloveMapping, hand: HandSpec, base: npt.ArrayLike,
                 duration: float, period: float = 0.01) -> None:
        super().__init__()
        self.glove, self.mapping, self.hand = glove, mapping, hand
        self.base = np.asarray(base, dtype=float)
        self.duration, self.period = duration, period
        self._steps = 0

    def reset(self, obs: Observation, task: str | float | None = None) -> None:
        self._steps = 0
        self._info = SkillInfo(task=0.0)

    def step(self, obs: Observation) -> JointTarget:
        self._steps += 1
        elapsed = self._steps * self.period
        target = self.mapping.targets(self.glove.read(), self.glove.spec, self.hand, self.base)
        reason = DoneReason.GOAL_REACHED if elapsed >= self.duration else DoneReason.RUNNING
        self._info = dataclasses.replace(self._info, steps=self._steps, progress=min(1.0, elapsed / self.duration),
                                         reason=reason)
        return JointTarget(target, timestamp=obs.time)
