"""Posture interpolation of seed 000's regrasp on the TWENDY-ONE, the baseline of the regrasp.

Seed 000 Fig. 3: the object moves from the bottom of the index fingertip to its side, the
fingertips from a vertical to a horizontal line. Motor targets (13) move from the start posture
to the goal posture over ``duration`` s (seed 000 Sec. V: the learned motion "lasted for about 3
seconds"), then hold; it reads no sensor, as the seeds' interpolation control ("without tactile
sensor feedback ... the in-hand manipulation was unstable", seed 000 Sec. I).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import numpy.typing as npt

from handsdk.control.interpolation import interpolate
from handsdk.interfaces.samples import JointTarget, Observation
from handsdk.skills.base import DoneReason, Skill, SkillInfo


class RegraspInterpolation(Skill):
    """Args:
        start, goal: (13,) rad, motor postures.
        duration: s of the motion; hold: s the goal is held before done.
        period: s, the control period of the loop calling ``step``.
    """

    name = "regrasp_interpolation"

    def __init__(self, start: npt.ArrayLike, goal: npt.ArrayLike, duration: float = 3.0,
                 hold: float = 0.5, period: float = 0.01) -> None:
        super().__init__()
        self.start, self.goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
        self.duration, self.hold, self.period = duration, hold, period
        self._steps = 0

    def reset(self, obs: Observation, task: str | float | None = None) -> None:
        self._steps = 0
        self._info = SkillInfo(task=0.0)

    def start_from(self, start: np.ndarray) -> None:
        self.start = np.asarray(start, dtype=float)

    def step(self, obs: Observation) -> JointTarget:
        self._steps += 1
        elapsed = self._steps * self.period
        target = interpolate(self.start, self.goal, elapsed / self.duration)
        reason = DoneReason.GOAL_REACHED if elapsed >= self.duration + self.hold else DoneReason.RUNNING
        self._info = dataclasses.replace(self._info, steps=self._steps, progress=min(1.0, elapsed / self.duration),
                                         reason=reason)
        return JointTarget(target, timestamp=obs.time)
