"""A simulated glove operator: a human's glove stream for a motion, different on every trial.

The seeds gathered demonstrations by teleoperation with a CyberGlove, and "as the human
tele-operates the robot hand, each motion has small differences, which creates variety for the
training set" (seed 000 Sec. III-B). The operator follows a motion given in the robot's motor
space (start and goal postures), and reports what their glove would read for it, through the
inverse of the glove mapping. Each :meth:`SimulatedOperator.new_trial` draws the human's
variability: a reaction delay, the motion's duration, where each joint ends, and a tremor; the
stream is quantised to the glove's counts like a real glove's.

The variability magnitudes are estimates (the seeds report none), :class:`OperatorVariability`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import numpy.typing as npt

from handsdk.interfaces.device import Clock
from handsdk.interfaces.glove import Glove, GloveSpec
from handsdk.interfaces.samples import FloatArray
from handsdk.interfaces.specs import HandSpec
from handsdk.teleop.twendy_glove import GloveMapping


@dataclass(frozen=True)
class OperatorVariability:
    """How much one human trial differs from the next (all estimates)."""

    delay_s: tuple[float, float] = (0.1, 0.4)  # reaction time, uniform
    duration_jitter: float = 0.15  # the motion's duration varies by +-15%
    goal_jitter: float = 0.05  # rad, std of where each joint ends
    tremor: float = 0.005  # rad, std of a smooth tremor on every sensor
    rest_angle: float = 0.3  # rad, the fingers the mapping ignores rest slightly flexed


def minimum_jerk(s: FloatArray) -> FloatArray:
    """The human reaching profile 10s^3 - 15s^4 + 6s^5 on s in [0, 1]."""
    s = np.clip(s, 0.0, 1.0)
    return np.asarray(s**3 * (10 - 15 * s + 6 * s * s), dtype=np.float64)


class SimulatedOperator(Glove):
    """A glove worn by a simulated operator who performs start -> goal (motor space, rad)."""

    backend: ClassVar[str] = "simulated_operator"

    def __init__(self, name: str, glove: GloveSpec, hand: HandSpec, mapping: GloveMapping,
                 start: npt.ArrayLike, goal: npt.ArrayLike, duration_s: float, clock: Clock,
                 variability: OperatorVariability | None = None, seed: int = 0) -> None:
        super().__init__(name, glove, clock)
        self.hand, self.mapping = hand, mapping
        self.start, self.goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
        self.duration_s = duration_s
        self.variability = variability or OperatorVariability()
        self.rng = np.random.default_rng(seed)
        w = mapping.matrix(glove, hand)
        self._driven = list(mapping.driven(hand))
        self._w = w[self._driven]
        self._pinv = np.linalg.pinv(self._w)
        self._rest = np.full(glove.n_sensors, self.variability.rest_angle)
        self.new_trial()

    def new_trial(self) -> None:
        """Draw this trial's human: delay, duration, goal error, tremor phase; time starts now."""
        v = self.variability
        self.t0 = self.clock.now()
        self.delay = float(self.rng.uniform(*v.delay_s))
        self.trial_duration = self.duration_s * float(1 + self.rng.uniform(-v.duration_jitter, v.duration_jitter))
        self.trial_goal = self.goal + self.rng.normal(0.0, v.goal_jitter, self.goal.shape)
        self._phase = self.rng.uniform(0, 2 * np.pi, (2, self.spec.n_sensors))
        self._freq = self.rng.uniform(3.0, 8.0, self.spec.n_sensors)  # Hz, physiological tremor

    def intended_motors(self, t: float) -> FloatArray:
        """Where the operator means the robot's motors to be, t s into the trial."""
        s = minimum_jerk(np.asarray((t - self.delay) / self.trial_duration))
        return np.asarray(self.start + (self.trial_goal - self.start) * s, dtype=np.float64)

    def _read(self) -> tuple[float, FloatArray]:
        now = self.clock.now()
        q = self.intended_motors(now - self.t0)[self._driven]
        angles = self._rest + self._pinv @ (q - self._w @ self._rest)
        v = self.variability
        angles += v.tremor * np.sin(2 * np.pi * self._freq * now + self._phase[0]) * np.cos(self._phase[1])
        return now, self.spec.to_raw(angles)
