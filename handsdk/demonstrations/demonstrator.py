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

The full judge (:mod:`handsdk.sim.tasks.grasp_judge`) also wants the fingertips arranged as in
the centred reference grasp and no joint on a limit, so with ``arrangement_weight`` the error
carries one-sided rows for them too: the pads' opposition loss beyond half its tolerance, the
pinch axis's tilt beyond half its tolerance, and each index/thumb joint's margin short of twice
the judge's (off by default; ``arrangement_weight=ARRANGEMENT_WEIGHT`` turns them on). A row
whose target is met leaves the step's system (it neither pulls nor holds), so a correction of
the contacts is free until it turns the arrangement too far.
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
from handsdk.sim.tasks import JudgeName, Outcome, PinchTask, StepCallback, run_episode
from handsdk.sim.tasks.grasp_judge import (
    JOINT_MARGIN,
    OPPOSITION_TOLERANCE,
    PINCH_AXIS_TOLERANCE,
    GraspMeasures,
    measures_of,
)
from handsdk.sim.tasks.truth import GroundTruth, pad_coordinates
from handsdk.skills.interpolation import InterpolationSkill
from handsdk.skills.postures import Postures
from handsdk.skills.postures.design import PostureDesignError

logger = logging.getLogger(__name__)

GOAL_JOINTS = np.array(allegro.INDEX + allegro.THUMB)


GRIP_KEY = "grip_min"  # outcome.extra: N, the least grip force over the motion's second half
ARRANGEMENT_AIM = 0.5  # of the full judge's angle tolerances: aim inside them, as at the contacts
MARGIN_AIM = 2 * JOINT_MARGIN  # rad a joint is kept from its limit
ARRANGEMENT_WEIGHT = 1e-4  # m per degree: 10 degrees of turn weigh as 1 mm of contact error
ARRANGEMENT_ROWS = 11  # opposition loss, pinch-axis tilt (2), joint margins (8)


def arrangement_rows(m: GraspMeasures) -> np.ndarray | None:
    """(11,): the opposition loss (degrees), the pinch axis's tilt from the reference's along two
    directions across it (degrees) and the index/thumb joint margins (rad); None without an
    arrangement or reference."""
    if m.arrangement is None or m.reference is None or m.opposition_loss is None:
        return None
    ref = np.asarray(m.reference.pinch_axis)
    across = np.cross(ref, [0.0, 0.0, 1.0]) if abs(ref[2]) < 0.9 else np.cross(ref, [1.0, 0.0, 0.0])
    across /= np.linalg.norm(across)
    basis = np.stack([across, np.cross(ref, across)])
    tilt = np.degrees(np.arcsin(np.clip(basis @ np.asarray(m.arrangement.pinch_axis), -1.0, 1.0)))
    return np.concatenate([[m.opposition_loss], tilt, m.joint_margins])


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
        arrangement_weight: m per degree of opposition loss or pinch-axis tilt beyond
            ``ARRANGEMENT_AIM`` of the full judge's tolerances (:data:`ARRANGEMENT_WEIGHT`:
            10 degrees weigh as 1 mm of contact error; 0, the default: the contacts and grip
            alone, the objective the shipped demonstrations were collected with).
        margin_weight: m per rad of a joint's margin short of ``MARGIN_AIM`` (with
            ``arrangement_weight``).
        judge: which judge's success a try must reach (:mod:`handsdk.sim.tasks.grasp_judge`;
            default the contacts, what the contacts and grip alone aim at).
    """

    def __init__(self, postures: Postures, tries: int = 8, max_correction: float = 0.15,
                 probe: float = 0.04, aim: float = 0.0007, grip_floor: float = 0.4,
                 grip_weight: float = 0.01, arrangement_weight: float = 0.0,
                 margin_weight: float = 0.02, judge: JudgeName = "contacts") -> None:
        self.postures = postures
        self.tries = tries
        self.aim = aim
        self.max_correction = max_correction
        self.probe = probe
        self.grip_floor = grip_floor
        self.grip_weight = grip_weight
        self.arrangement_weight = arrangement_weight
        self.margin_weight = margin_weight
        self.judge: JudgeName = judge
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

        pinch = PinchTask(self.postures, task, judge=self.judge)
        outcome = run_episode(rig, skill, self.postures, pinch, offset, on_step=step)
        motion = round(self.postures.duration / rig.period)
        late = grip[motion // 2:motion]
        return dataclasses.replace(outcome, controller="adaptive interpolation",
                                   extra={**outcome.extra, "goal_correction": correction.tolist(),
                                          GRIP_KEY: min(late) if late else 0.0})

    def error(self, outcome: Outcome, task: float) -> np.ndarray | None:
        """(5,): the contact errors (m, :func:`contact_error`) and the grip's distance from
        ``grip_floor`` weighed in m, and with ``arrangement_weight`` (16,): then the weighed
        :func:`arrangement_rows`; None when the object was dropped."""
        contacts = contact_error(outcome, self.postures.final_contact(task))
        if contacts is None:
            return None
        grip = outcome.extra.get(GRIP_KEY, self.grip_floor) - self.grip_floor if self.grip_floor > 0 else 0.0
        error = np.append(contacts, self.grip_weight * grip)
        if self.arrangement_weight <= 0:
            return error
        measures = measures_of(outcome)
        rows = None if measures is None else arrangement_rows(measures)
        if rows is None:
            return None
        weights = np.array([self.arrangement_weight] * 3 + [self.margin_weight] * 8)
        return np.concatenate([error, weights * rows])

    def wanted(self, error: np.ndarray) -> np.ndarray:
        """The change of ``error`` a step should undo: all of the contacts', the grip's shortfall
        (never less grip), and the one-sided rows' excess over their aims; NaN marks a row whose
        aim is met (it leaves the step's system)."""
        wanted = error.copy()
        wanted[4] = min(wanted[4], 0.0)  # ask for more grip where it is short, never for less
        if wanted.size == 5:
            return wanted
        loss, tilt, margins = error[5], error[6:8], error[8:]
        aim_loss = self.arrangement_weight * ARRANGEMENT_AIM * OPPOSITION_TOLERANCE
        aim_tilt = self.arrangement_weight * ARRANGEMENT_AIM * PINCH_AXIS_TOLERANCE
        aim_margin = self.margin_weight * MARGIN_AIM
        wanted[5] = loss - aim_loss if loss > aim_loss else np.nan
        norm = float(np.linalg.norm(tilt))
        wanted[6:8] = tilt * (1 - aim_tilt / norm) if norm > aim_tilt else np.nan
        wanted[8:] = np.where(margins < aim_margin, margins - aim_margin, np.nan)
        return wanted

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
            wanted = self.wanted(base_error)
            rows = ~np.isnan(wanted)
            active, target = jac[rows], wanted[rows]
            step = -active.T @ np.linalg.solve(active @ active.T + 1e-8 * np.eye(len(active)), target)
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
    joint_margin: rad the corrected index/thumb targets keep from the joint limits (0: none;
        :data:`MARGIN_AIM` keeps them clear of the full judge's margin): a correction that would
        drive a distal joint onto its stop stops there.
    """

    gain: float = 0.04
    damping: float = 1e-5
    max_correction: float = 0.6
    grip_fraction: float = 0.6
    leak: float = 0.98
    joint_margin: float = 0.0  # rad the corrected targets keep from each joint's limits (0: none)


@dataclass(frozen=True)
class ServoReference:
    """The centred trial of one task: contacts (T, 4) m as :func:`pad_coordinates`, grip (T,) N,
    and the sensitivity of the final contacts to the goal joints (4, 8) m/rad (the adaptive
    demonstrator's contact rows)."""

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
        if self.gains.joint_margin > 0:
            margin = self.gains.joint_margin
            target[GOAL_JOINTS] = np.clip(target[GOAL_JOINTS], allegro.LOWER[GOAL_JOINTS] + margin,
                                          allegro.UPPER[GOAL_JOINTS] - margin)
        return JointTarget(target, timestamp=nominal.timestamp)
