"""Seed 000's learned regrasp on the TWENDY-ONE: the object from the bottom of the index fingertip
to its side (Fig. 3), by the feedforward controller on the sensor vector (or its autoencoder/PCA
features) and the object's size read from the grasp.

``reset`` reads the size from the settled grasp by kinematics (Sec. IV-A); every time step of the
network (``STEP_PERIOD``, the demonstrations' time steps) the controller gives the next angles of
the 7 controlled motors, and the control steps in between move linearly towards them; the motors
the seed did not control hold where they were. Done when the network's targets stop moving
(seed 000 Sec. VI-B: "a smooth motion ... lasted for about 3 seconds, and then the hand
stopped"), or after ``max_duration`` s (TIMEOUT; the seed's shallow network "did not stop moving").
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from handsdk.hands import twendy_one as t1
from handsdk.interfaces.samples import JointTarget, Observation
from handsdk.regrasp.dataset import STEP_PERIOD
from handsdk.regrasp.features import MOTORS, observation_vector
from handsdk.regrasp.policy import RegraspPolicy
from handsdk.regrasp.size import GraspSizeEstimator, shape_code, size_code
from handsdk.skills.base import DoneReason, Skill, SkillInfo

# a folder of its own: the top of models/weights/ holds handsdk-controller cards only
WEIGHTS = Path(__file__).resolve().parents[1] / "models" / "weights" / "regrasp" / "size"
SETTLED_RAD = 0.004  # the network's targets moving less than this per time step count as stopped
SETTLED_STEPS = 5  # time steps in a row
LIMIT_MARGIN = 1e-5  # rad
MIN_DURATION = 1.5  # s before a stop counts (the start of the motion may be slow)


class Regrasp(Skill):
    """Args:
        policy: a trained network (default: the package's ``models/weights/regrasp/size``).
        estimator: the grasp size estimator (default: the TWENDY-ONE's kinematics).
        shape: the object's shape, for a policy that takes the shape code.
        period: s, the control period of the loop calling ``step``.
        max_duration: s after which the skill stops (TIMEOUT).
    """

    name = "regrasp"

    def __init__(self, policy: RegraspPolicy | None = None, estimator: GraspSizeEstimator | None = None,
                 shape: str = "", period: float = 0.01, max_duration: float = 8.0) -> None:
        super().__init__()
        self.policy = policy if policy is not None else RegraspPolicy.load(WEIGHTS)
        self.estimator = estimator if estimator is not None else GraspSizeEstimator()
        self.shape, self.period, self.max_duration = shape, period, max_duration
        self.stride = max(1, round(STEP_PERIOD / period))
        self.size_m = float("nan")
        spec = t1.twendy_one_spec()
        # inside the limits by a margin a float32 link cannot round across
        self._lower, self._upper = np.asarray(spec.lower) + LIMIT_MARGIN, np.asarray(spec.upper) - LIMIT_MARGIN
        self._steps = 0

    def reset(self, obs: Observation, task: str | float | None = None) -> None:
        """Read the object's size from the settled grasp in ``obs``; ``task`` is not used."""
        self.size_m = self.estimator.from_state(obs.hand)
        self._base = np.array(obs.hand.positions, dtype=float)
        self._from = self._base[list(MOTORS)].copy()
        self._to = self._from.copy()
        self._still = 0
        self._steps = 0
        self._info = SkillInfo(task=0.0)

    def step(self, obs: Observation) -> JointTarget:
        k = self._steps % self.stride
        if k == 0:
            self._from = self._to
            self._to = self.policy.next_targets(observation_vector(obs), size_code(self.size_m),
                                                shape_code(self.shape))
            moved = float(np.max(np.abs(self._to - self._from)))
            self._still = self._still + 1 if moved < SETTLED_RAD else 0
        self._steps += 1
        target = self._base.copy()
        target[list(MOTORS)] = self._from + (self._to - self._from) * (k + 1) / self.stride
        elapsed = self._steps * self.period
        reason = DoneReason.RUNNING
        if self._still >= SETTLED_STEPS and elapsed >= MIN_DURATION and k == self.stride - 1:
            reason = DoneReason.GOAL_REACHED
        elif elapsed >= self.max_duration:
            reason = DoneReason.TIMEOUT
        self._info = dataclasses.replace(self._info, steps=self._steps, reason=reason,
                                         progress=min(1.0, elapsed / self.max_duration))
        # a motor pressed a hair past its limit reads outside it: never send that back
        return JointTarget(np.clip(target, self._lower, self._upper), timestamp=obs.time)
