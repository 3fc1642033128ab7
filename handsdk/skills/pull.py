"""Seed 004's pull and roll as skills: planned through the forward model, checked by the evaluator.

Two ways to run (``mode``):

* ``"replan"``: at ``reset`` the planner (:class:`handsdk.pull.planner.Planner`) searches a whole
  motion from the measured state to the target grasp; each step sends the plan's next motors,
  and when the measured touch state departs from the plan's prediction by more than
  ``replan_tolerance`` (largest of the 14 values, scaled to [-1, 1]) it plans again from the
  measured state;
* ``"online"``: each step is one greedy planning step from the measured state (2187 successors
  through the forward model, the stable one nearest the target).

Only the 7 index and thumb motors move; the others hold the posture of ``reset``. Done once the
target is reached and held ``hold`` s (``GOAL_REACHED``), or after ``max_steps`` (``TIMEOUT``).
"""

from __future__ import annotations

import dataclasses
from typing import Literal

import numpy as np
import numpy.typing as npt

from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.samples import JointTarget, Observation
from handsdk.pull.planner import Plan, Planner
from handsdk.pull.touch import read_hand
from handsdk.regrasp.features import MOTORS
from handsdk.skills.base import DoneReason, Skill, SkillInfo

Mode = Literal["replan", "online"]
REPLAN_TOLERANCE = 0.3  # scaled touch units: well past the forward model's rollout error
REPLAN_INTERVAL = 20  # steps at least between two plans (the measured state needs time to follow)


class PlannedManipulation(Skill):
    """Args:
        planner: the search, with its forward model and evaluator.
        goal: (7,) rad, the target grasp's index and thumb motors.
        mode: ``"replan"`` or ``"online"`` (above).
        hold: s the target is held before done; period: s, the control period.
        replan_interval: steps at least between two plans; once the plan's last state (the
            target) is reached, the skill holds it and plans no more.
    """

    name = "planned_manipulation"

    def __init__(self, planner: Planner, goal: npt.ArrayLike, mode: Mode = "replan",
                 replan_tolerance: float = REPLAN_TOLERANCE, hold: float = 0.5, period: float = 0.01,
                 max_steps: int = 1000, replan_interval: int = REPLAN_INTERVAL) -> None:
        super().__init__()
        if mode not in ("replan", "online"):
            raise ConfigurationError(f"unknown planning mode {mode!r}; known: replan, online")
        self.planner, self.goal, self.mode = planner, np.asarray(goal, dtype=float), mode
        self.replan_tolerance, self.hold, self.period, self.max_steps = replan_tolerance, hold, period, max_steps
        self.replan_interval = replan_interval
        self._since_plan = 0
        self.replans = 0
        self._plan: Plan | None = None
        self._k = 0
        self._steps = 0
        self._held = 0
        self._base = np.zeros(0)

    def reset(self, obs: Observation, task: str | float | None = None) -> None:
        reading = read_hand(obs)
        self._base = np.array(obs.hand.positions, dtype=float)
        self._steps = self._held = self._k = self.replans = self._since_plan = 0
        self._plan = self.planner.plan(reading.motors, reading.touch, self.goal) if self.mode == "replan" else None
        self._info = SkillInfo(task=0.0)

    def _departed(self, touch: np.ndarray) -> bool:
        if self._plan is None or self._k >= len(self._plan.touch) - 1 or self._since_plan < self.replan_interval:
            return False
        s = self.planner.model.scaling
        return bool(np.max(np.abs(s.touch(touch) - s.touch(self._plan.touch[self._k]))) > self.replan_tolerance)

    def _next_motors(self, obs: Observation) -> np.ndarray:
        reading = read_hand(obs)
        if self.mode == "online":
            nxt, _, _ = self.planner.next_state(reading.motors, reading.touch, self.goal, self._base[list(MOTORS)])
            return nxt
        self._since_plan += 1
        if self._plan is None or self._departed(reading.touch):
            self._plan = self.planner.plan(reading.motors, reading.touch, self.goal)
            self._k = self._since_plan = 0
            self.replans += 1
        self._k = min(self._k + 1, len(self._plan.motors) - 1)
        return np.asarray(self._plan.motors[self._k])

    def step(self, obs: Observation) -> JointTarget:
        self._steps += 1
        motors = self._next_motors(obs)
        target = self._base.copy()
        target[list(MOTORS)] = motors
        at_goal = bool(np.max(np.abs(motors - self.goal)) <= self.planner.step + 1e-9)
        self._held = self._held + 1 if at_goal else 0
        reason = (DoneReason.GOAL_REACHED if self._held * self.period >= self.hold else
                  DoneReason.TIMEOUT if self._steps >= self.max_steps else DoneReason.RUNNING)
        start = self._base[list(MOTORS)]
        total = max(float(np.linalg.norm(self.goal - start)), 1e-9)
        progress = float(np.clip(1 - np.linalg.norm(self.goal - motors) / total, 0.0, 1.0))
        self._info = dataclasses.replace(self._info, steps=self._steps, progress=progress, reason=reason)
        return JointTarget(target, timestamp=obs.time)


class Pull(PlannedManipulation):
    """Seed 004's pull task (Fig. 9; our definition in ``docs/skills.md``)."""

    name = "pull"


class Roll(PlannedManipulation):
    """Seed 004's roll: the sphere from the bottom of the index fingertip to its side."""

    name = "roll"
