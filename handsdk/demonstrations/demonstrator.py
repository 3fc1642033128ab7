"""Demonstrators that know what a learned controller does not: the object's true contacts.

Two of them, both posture interpolation corrected on the 8 index/thumb joints:

- :class:`AdaptiveDemonstrator` adapts the goal posture between tries (below).
- :class:`ContactServo` corrects every control step, feeding back the true contacts against the
  centred trial's contact trajectory (a state-feedback policy, further below).

The adaptive demonstrator: posture interpolation whose goal is adapted to the true object
position, the way a teleoperator who sees the object corrects the motion and tries again.

Plain interpolation carries an off-centre grasp through the motion: the object ends as far off
the task's final contacts as it started off the centre (about 70% of the stage offset), and the
trial fails. The demonstrator knows what a learned controller does not, the object's true contacts
at the end of a try (ground truth from the simulation), and shoots: it runs the trial, measures how
far each pad's final contact is from the task's, corrects the goal posture through the
sensitivity of the final contacts to the goal joints, and runs the trial again from the same
initial offset, until it succeeds or runs out of tries. Only the successful try is recorded
(:mod:`handsdk.demonstrations.collect`), so the demonstrations cover offsets from which
interpolation fails, with the motion that works from there.

The sensitivity (4 contact coordinates and the grip, x 8 goal joints) is measured once per task
by finite differences on the centred trial and refined with Broyden updates along each offset's
tries. The grip row is what lets the twist be corrected towards the pads' base (-x): the twist
loosens the pinch as it rolls (0.7 N of summed pad force halfway, 0.2 N at the end from -3 mm),
and a correction of the contacts alone loosens it further, until the object drops at the end of
the motion; with only the contacts to aim at, the demonstrator stopped 1.5-2.6 mm off there. So a
grip below ``grip_floor`` over the motion's second half counts as an error too, and the step
squeezes while it corrects. Of 20 twist offsets with x < -1.5 mm (40 drawn within +-5 mm), 18 now
succeed, all within 0.7 mm, against 14 and 2 before; the other 2, in the -x, -y corner, drop the
object in every try. The joint space has 8 dimensions for 5 targets; each correction is the
smallest joint change (damped least squares), scaled as a whole (clipping joints one by one would
turn it) to a trust radius: ``max_correction`` at first, halved from the same base when a try
drops the object and doubled after one that holds it. Near the edge of the grasp only small steps
hold, and a step that is cut back must stay cut back. Steps (and Broyden's rank-one updates along
them) stay in the row space of the centred sensitivity, so a collection that starts from plain
interpolation finds one correction per offset, not one anywhere along the joint directions the
targets do not respond to: labels that vary smoothly with the offset.
"""

from __future__ import annotations

import dataclasses
import logging
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from handsdk.hands import allegro
from handsdk.interfaces import JointTarget, Observation
from handsdk.rig import Rig
from handsdk.sim.tasks import Outcome, StepCallback, run_episode
from handsdk.sim.tasks.truth import GroundTruth, pad_coordinates
from handsdk.skills.interpolation import InterpolationSkill
from handsdk.skills.postures import Postures
from handsdk.skills.postures.design import PostureDesignError

logger = logging.getLogger(__name__)

GOAL_JOINTS = np.array(allegro.INDEX + allegro.THUMB)


GRIP_KEY = "grip_min"  # outcome.extra: N, the least grip force over the motion's second half


def contact_error(outcome: Outcome, expected: np.ndarray) -> np.ndarray | None:
    """(4,) m on the pads: index height, index arc, thumb height, thumb arc minus the task's
    expected final contacts; None when the object was dropped."""
    if outcome.dropped or any(c is None for c in outcome.final_contacts):
        return None
    return pad_coordinates(np.array(outcome.final_contacts, dtype=float) - np.asarray(expected, dtype=float))


@dataclass(frozen=True)
class Demonstration:
    """What the demonstrator found for one offset: the goal posture that worked (or its last try),
    the outcome of that try and how many tries it took."""

    goal: np.ndarray
    outcome: Outcome
    tries: int


class AdaptiveDemonstrator:
    """Args:
        postures: the object's start and nominal goal postures, and the tasks' final contacts.
        tries: trials per offset, the first being plain interpolation.
        max_correction: rad, largest change of any goal joint per try (the trust radius's cap).
        probe: rad, finite-difference step of the sensitivity.
        aim: m, keep correcting until every pad's final contact is this close to the task's,
            not only within the success tolerance (2.5 mm): a demonstration that stopped at the
            first success would leave each offset's correction anywhere inside the tolerance, and
            the corrections would not be a smooth function of the offset for a network to learn.
            The closest successful try is returned.
        grip_floor: N, the least summed pad force wanted over the motion's second half; below
            it the correction also squeezes (0 turns the grip row off).
        grip_weight: m per N, how the grip's shortfall weighs against a contact error.
    """

    def __init__(self, postures: Postures, tries: int = 8, max_correction: float = 0.15,
                 probe: float = 0.04, aim: float = 0.0007, grip_floor: float = 0.4,
                 grip_weight: float = 0.01) -> None:
        self.postures = postures
        self.tries = tries
        self.aim = aim
        self.max_correction = max_correction
        self.probe = probe
        self.grip_floor = grip_floor
        self.grip_weight = grip_weight
        self._sensitivity: dict[float, np.ndarray] = {}

    def _try(self, rig: Rig, task: float, correction: np.ndarray, offset: npt.ArrayLike,
             on_step: StepCallback | None = None) -> Outcome:
        goal = self.postures.goal(task).copy()
        goal[GOAL_JOINTS] += correction
        adapted = dataclasses.replace(self.postures, goals={task: goal})
        skill = InterpolationSkill(adapted, period=rig.period)
        truth = GroundTruth(rig)
        grip: list[float] = []

        def step(obs: Observation, sent: JointTarget) -> None:
            grip.append(truth.grip_force())
            if on_step is not None:
                on_step(obs, sent)

        outcome = run_episode(rig, skill, self.postures, task, offset, on_step=step)
        motion = round(self.postures.duration / rig.period)
        late = grip[motion // 2:motion]
        return dataclasses.replace(outcome, controller="adaptive interpolation",
                                   extra={**outcome.extra, "goal_correction": correction.tolist(),
                                          GRIP_KEY: min(late) if late else 0.0})

    def error(self, outcome: Outcome, task: float) -> np.ndarray | None:
        """(5,): the contact errors (m, :func:`contact_error`) and the grip's distance from
        ``grip_floor`` weighed in m; None when the object was dropped."""
        contacts = contact_error(outcome, self.postures.final_contact(task))
        if contacts is None:
            return None
        grip = outcome.extra.get(GRIP_KEY, self.grip_floor) - self.grip_floor if self.grip_floor > 0 else 0.0
        return np.append(contacts, self.grip_weight * grip)

    def sensitivity(self, rig: Rig, task: float) -> np.ndarray:
        """(5, 8) m/rad: final contacts and weighed grip vs goal joints, around the centred
        trial, on the nominal hand (a world's ``encoder_error`` left out: it is the hand's
        kinematics a teleoperator knows, and a drawn error could drop the centred trial)."""
        if task not in self._sensitivity:
            with GroundTruth(rig).exact_encoders():
                self._sensitivity[task] = self._probe_sensitivity(rig, task)
        return self._sensitivity[task]

    def _probe_sensitivity(self, rig: Rig, task: float) -> np.ndarray:
        base = self.error(self._try(rig, task, np.zeros(GOAL_JOINTS.size), (0, 0, 0)), task)
        if base is None:
            raise PostureDesignError(f"the centred trial of task {task} drops the object")
        jac = np.zeros((base.size, GOAL_JOINTS.size))
        for k in range(GOAL_JOINTS.size):
            step = np.zeros(GOAL_JOINTS.size)
            step[k] = self.probe
            probed = self.error(self._try(rig, task, step, (0, 0, 0)), task)
            if probed is None:  # this direction drops the object: probe the other way
                probed = self.error(self._try(rig, task, -step, (0, 0, 0)), task)
                jac[:, k] = 0.0 if probed is None else (base - probed) / self.probe
            else:
                jac[:, k] = (probed - base) / self.probe
        return jac

    def demonstrate(self, rig: Rig, task: float, offset: npt.ArrayLike,
                    warm_start: npt.ArrayLike | None = None) -> Demonstration:
        """Shoot for a goal posture that succeeds from ``offset``, as close as ``aim``; returns
        the closest successful try, or the last try when none succeeded.

        ``warm_start`` (16,) rad: a goal posture to try first, e.g. what worked from a nearby
        offset; plain interpolation is tried next if it drops the object.
        """
        jac = self.sensitivity(rig, task).copy()
        first = [np.zeros(GOAL_JOINTS.size)]
        if warm_start is not None:
            first.insert(0, (np.asarray(warm_start, dtype=float) - self.postures.goal(task))[GOAL_JOINTS])
        tries = 0
        last_good: tuple[np.ndarray, Outcome, np.ndarray] | None = None
        for correction in first:
            outcome = self._try(rig, task, correction, offset)
            error = self.error(outcome, task)
            tries += 1
            if error is not None:
                last_good = (correction, outcome, error)
                break
        best = (correction, outcome) if outcome.success else None
        radius = self.max_correction
        while tries < self.tries and (best is None or max(best[1].contact_errors) > self.aim):
            if last_good is None:
                break  # dropped from the start: no contacts to correct from
            base, _, base_error = last_good
            wanted = base_error.copy()
            wanted[4] = min(wanted[4], 0.0)  # ask for more grip where it is short, never for less
            step = -jac.T @ np.linalg.solve(jac @ jac.T + 1e-8 * np.eye(len(jac)), wanted)
            size = float(np.max(np.abs(step)))
            scale = min(1.0, radius / max(size, 1e-12))  # as a whole, so it keeps its direction
            step, size = step * scale, size * scale
            correction = base + step
            outcome = self._try(rig, task, correction, offset)
            error = self.error(outcome, task)
            tries += 1
            if error is None:  # the step dropped the object: trust half as far from the same base
                radius = size / 2
                continue
            if size > 0:
                jac += np.outer(error - base_error - jac @ step, step) / float(step @ step)  # Broyden
            last_good = (correction, outcome, error)
            radius = min(self.max_correction, 2 * size)
            if outcome.success and (best is None or max(outcome.contact_errors) < max(best[1].contact_errors)):
                best = (correction, outcome)
        if best is not None:
            correction, outcome = best
        return Demonstration(self.postures.goal(task) + _embed(correction), outcome, tries)

    def replay(self, rig: Rig, task: float, offset: npt.ArrayLike, demo: Demonstration,
               on_step: StepCallback | None = None) -> Outcome:
        """Run a found demonstration again, e.g. to record it (the simulation is deterministic)."""
        correction = (demo.goal - self.postures.goal(task))[GOAL_JOINTS]
        return self._try(rig, task, correction, offset, on_step=on_step)


def _embed(correction: np.ndarray) -> np.ndarray:
    full = np.zeros(len(allegro.JOINT_NAMES))
    full[GOAL_JOINTS] = correction
    return full


@dataclass(frozen=True)
class ServoGains:
    """Gains of :class:`ContactServo`.

    gain: fraction of the damped-least-squares correction applied per control step.
    damping: m^2, of the damped least squares (keeps the weak, common-mode directions small).
    max_correction: rad, bound on each joint's accumulated correction.
    grip_fraction: below this fraction of the centred trial's grip force at the same instant the
        correction stops growing and decays (``leak`` per step): correcting must not cost the
        grasp. Without it the correction winds up where the error cannot be removed (offsets
        towards the fingertips' tips) and opens the pinch.
    """

    gain: float = 0.04
    damping: float = 1e-5
    max_correction: float = 0.6
    grip_fraction: float = 0.6
    leak: float = 0.98


@dataclass(frozen=True)
class ServoReference:
    """The centred trial of one task: contacts (T, 4) m as :func:`pad_coordinates`, grip (T,) N,
    and the sensitivity of the final contacts to the goal joints (4, 8) m/rad (the adaptive
    demonstrator's without its grip row)."""

    contacts: np.ndarray
    grip: np.ndarray
    sensitivity: np.ndarray

    @classmethod
    def measure(cls, rig: Rig, postures: Postures, task: float) -> ServoReference:
        truth = GroundTruth(rig)
        contacts: list[np.ndarray] = []
        grip: list[float] = []

        def record(obs: Observation, sent: JointTarget) -> None:
            now = truth.contacts()  # a step without both contacts repeats the last one
            contacts.append(now if now is not None else contacts[-1] if contacts else np.zeros(4))
            grip.append(truth.grip_force())

        run_episode(rig, InterpolationSkill(postures, period=rig.period), postures, task, on_step=record)
        return cls(np.array(contacts), np.array(grip), AdaptiveDemonstrator(postures).sensitivity(rig, task)[:4])


class ContactServo(InterpolationSkill):
    """Posture interpolation plus a correction of the index/thumb joints that drives the true
    contacts onto the centred trial's, step by step (integral action through the damped inverse
    of the contact sensitivity), while the grip holds. A state-feedback demonstrator: what it
    does at a step follows from where the object is on the pads then, which the taxels show.

    It reads the simulation's ground truth (``truth``), so it is a demonstrator, not a skill for
    hardware. Build it with :meth:`for_rig`.
    """

    name = "contact servo"

    def __init__(self, truth: GroundTruth, postures: Postures, reference: ServoReference,
                 gains: ServoGains = ServoGains(), period: float = 0.01, hold: float = 0.5) -> None:
        super().__init__(postures, period, hold)
        self.truth = truth
        self.reference = reference
        self.gains = gains
        jac = reference.sensitivity
        self._inverse = jac.T @ np.linalg.inv(jac @ jac.T + gains.damping * np.eye(4))
        self._correction = np.zeros(GOAL_JOINTS.size)

    @classmethod
    def for_rig(cls, rig: Rig, postures: Postures, task: float, gains: ServoGains = ServoGains(),
                reference: ServoReference | None = None) -> ContactServo:
        reference = reference or ServoReference.measure(rig, postures, task)
        return cls(GroundTruth(rig), postures, reference, gains, period=rig.period)

    def reset(self, obs: Observation, task: str | float | None = None) -> None:
        super().reset(obs, task)
        self._correction = np.zeros(GOAL_JOINTS.size)

    def step(self, obs: Observation) -> JointTarget:
        nominal = super().step(obs)
        k = min(self._steps, len(self.reference.contacts)) - 1
        moving = self._steps * self.period <= self.postures.duration + 1e-9
        contacts = self.truth.contacts()
        if moving and contacts is not None:
            g = self.gains
            if self.truth.grip_force() < g.grip_fraction * self.reference.grip[k]:
                self._correction *= g.leak
            else:
                step = g.gain * (self._inverse @ (contacts - self.reference.contacts[k]))
                self._correction = np.clip(self._correction - step, -g.max_correction, g.max_correction)
        target = np.array(nominal.positions, dtype=float)
        target[GOAL_JOINTS] += self._correction
        return JointTarget(target, timestamp=nominal.timestamp)
