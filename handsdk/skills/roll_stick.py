"""``RollStick``: roll a stick between the index and the Digit-tipped thumb to a contact goal.

Seed 003's controller behind the common skill API. Every ``hold_steps`` control steps the skill
reads the Digit's tactile state ``(s, x, y, theta)`` and the index and thumb joint angles, asks
the dynamics ensemble for every filtered action's outcome, drops the actions that risk the grasp
(Pr(s < threshold) > 5 %), picks the one whose mean contact lands nearest the goal (optionally
refined by gradient descent through the ensemble, or chosen by a multi-step beam search), and
moves there over the next steps (a linear ramp of the targets). Done when the contact is within
``tolerance_mm`` of the goal (``GOAL_REACHED``) or after ``max_moves`` moves (``TIMEOUT``).

The goal is a contact position (mm on the gel, from its centre) and optionally an angle (rad):
the angle is reached by picking, among actions whose mean lands within ``tolerance_mm`` of the
goal position, the one whose predicted angle is nearest (two fingers control the angle little;
seed 003 Sec. 4.3).

The tactile state comes from a callable (``contact``), so the skill runs on any Digit: a
:class:`~handsdk.interfaces.camera.TactileCamera` through :func:`camera_contact`, the MuJoCo
scene, or a replay.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from handsdk.interfaces.camera import TactileCamera
from handsdk.interfaces.errors import ConfigurationError, HandsdkError
from handsdk.interfaces.samples import JointTarget, Observation
from handsdk.roll_stick.choice import ActionChooser
from handsdk.roll_stick.model import angle_error
from handsdk.roll_stick.planner import BeamPlanner
from handsdk.roll_stick.scene import HAND_JOINTS, full_posture
from handsdk.roll_stick.weights import load_dynamics, shipped_dynamics_path
from handsdk.skills.base import DoneReason, Skill, SkillInfo
from handsdk.tactile.digit_contact import DigitContact, DigitContactEstimator

ContactSource = Callable[[], DigitContact]


class GraspLostError(HandsdkError):
    """The Digit no longer sees a grasp (strength below the threshold): nothing left to roll."""


@dataclass(frozen=True)
class RollGoal:
    """Where the contact should be: mm from the gel centre; ``angle`` rad or None (any)."""

    x: float = 0.0
    y: float = 0.0
    angle: float | None = None


def camera_contact(camera: TactileCamera, estimator: DigitContactEstimator) -> ContactSource:
    """The tactile state of a Digit camera's newest frame."""
    return lambda: estimator.estimate(camera.read().image)


class RollStick(Skill):
    """Pose regulation of a rolled stick with the learned tactile dynamics.

    Args:
        chooser: the ensemble over its filtered action set.
        contact: the current tactile state.
        mode: ``"one-step"`` (the seed), ``"refine"`` (plus the gradient refinement) or ``"plan"``
            (the beam planner).
        hold_steps: control steps per move (0.3 s at 100 Hz).
        tolerance_mm: the goal is reached within this distance.
        max_moves: moves before TIMEOUT.
    """

    name = "roll_stick"

    def __init__(self, chooser: ActionChooser, contact: ContactSource, *, mode: str = "refine",
                 hold_steps: int = 30, tolerance_mm: float = 0.3, max_moves: int = 8) -> None:
        super().__init__()
        if mode not in ("one-step", "refine", "plan"):
            raise ConfigurationError(f"RollStick mode must be one-step, refine or plan, not {mode!r}")
        if hold_steps < 2 or max_moves < 1 or tolerance_mm <= 0:
            raise ConfigurationError("hold_steps >= 2, max_moves >= 1 and tolerance_mm > 0 are required")
        self.chooser, self.contact, self.mode = chooser, contact, mode
        self.planner = BeamPlanner(chooser) if mode == "plan" else None
        self.hold_steps, self.tolerance_mm, self.max_moves = hold_steps, tolerance_mm, max_moves
        self.goal = RollGoal()
        self._from = self._to = np.zeros(16)
        self._steps = self._moves = 0
        self.last_contact: DigitContact | None = None

    @classmethod
    def pretrained(cls, contact: ContactSource, **kwargs: object) -> RollStick:
        """The skill on the shipped ensemble (no torque inputs) and its action set."""
        model, card = load_dynamics(shipped_dynamics_path("dynamics"))
        return cls(ActionChooser(model, card.action_array(), card.grasp_strength), contact, **kwargs)  # type: ignore[arg-type]

    def reset(self, obs: Observation, task: RollGoal | str | float | None = None) -> None:
        """Start from ``obs`` towards ``task`` (a :class:`RollGoal`; None: the gel centre)."""
        if task is not None and not isinstance(task, RollGoal):
            raise ConfigurationError(f"RollStick's task is a RollGoal (contact x, y mm and angle), not {task!r}")
        self.goal = task or RollGoal()
        self._from = self._to = np.asarray(obs.hand.positions, dtype=float).copy()
        self._steps = self._moves = 0
        self._info = SkillInfo(task=0.0)

    def error_mm(self, contact: DigitContact) -> float:
        return float(np.hypot(contact.x - self.goal.x, contact.y - self.goal.y))

    def step(self, obs: Observation) -> JointTarget:
        if self._steps % self.hold_steps == 0 and not self.done:
            self._decide(np.asarray(obs.hand.positions, dtype=float))
        self._steps += 1
        phase = min(1.0, (self._steps % self.hold_steps or self.hold_steps) / (self.hold_steps / 2))
        target = self._from + (self._to - self._from) * phase
        return JointTarget(target, timestamp=obs.time)

    def _decide(self, positions: np.ndarray) -> None:
        contact = self.contact()
        self.last_contact = contact
        error = self.error_mm(contact)
        progress = 1.0 / (1.0 + error)
        if contact.strength < self.chooser.grasp_strength or not contact.in_contact:
            raise GraspLostError(f"RollStick: no grasp (strength {contact.strength:.2f}, threshold "
                                 f"{self.chooser.grasp_strength}; contact region seen: {contact.in_contact})")
        if error <= self.tolerance_mm:
            self._finish(DoneReason.GOAL_REACHED, progress)
            return
        if self._moves >= self.max_moves:
            self._finish(DoneReason.TIMEOUT, progress)
            return
        action = self.choose(contact, positions[list(HAND_JOINTS)])
        self._from, self._to = self._to, full_posture(action)
        self._from = positions if self._moves == 0 else self._from
        self._moves += 1
        self._info = SkillInfo(steps=self._steps, progress=progress, task=0.0)

    def _finish(self, reason: DoneReason, progress: float) -> None:
        self._from = self._to
        self._info = SkillInfo(steps=self._steps, progress=progress, task=0.0, reason=reason)

    def choose(self, contact: DigitContact, angles: np.ndarray) -> np.ndarray:
        """The next posture (7,) rad from this tactile state and the eight joint angles."""
        tactile = contact.as_array()
        goal = (self.goal.x, self.goal.y)
        if self.planner is not None:
            index, _ = self.planner.plan(tactile, angles, goal)
            return self.chooser.actions[index].numpy().astype(float)
        evaluation = self.chooser.evaluate(tactile, angles)
        index = self.chooser.towards(evaluation, goal)
        if self.goal.angle is not None:
            mean = evaluation.prediction.mean[:, 1:3].numpy()
            near = np.flatnonzero(evaluation.safe & (np.linalg.norm(mean - np.asarray(goal), axis=1)
                                                     <= max(self.tolerance_mm, self.error_mm(contact) / 2)))
            if len(near):
                angles_pred = evaluation.prediction.angle.numpy()[near]
                index = int(near[np.argmin(angle_error(angles_pred, self.goal.angle))])
        action = self.chooser.actions[index].numpy().astype(float)
        if self.mode == "refine":
            action = self.chooser.refine(tactile, angles, action, goal)
        return action
