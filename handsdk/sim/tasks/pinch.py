"""The papers' tasks on an object in the index-thumb pinch: twist, push, the motions in between
(seed 002) and translate (seed 001), each judged as the papers define success.

Seed 001 Sec. V-A: success = the object was not dropped and the desired grasping posture was
reached. Seed 002 Sec. V-A says what the grasping posture is: where the object ends on the
fingertips (push, at the bottom of both fingertips, facing each other; twist, at the side of the
index fingertip and the middle of the thumb). Every outcome carries the grasp's measures
(:mod:`handsdk.sim.tasks.grasp_judge`: contact errors, pinch axis, pad opposition, joint margins,
the object's height) in ``extra["grasp"]``, and its verdict is the task's judge's:

* ``"full"`` (the default): held, the contacts where the task should leave them, and the
  fingertips arranged as in the centred reference trial, no index or thumb joint on a limit;
* ``"contacts"``: held, and the contacts where the task should leave them.

The joint angles themselves are not part of success: a controller that adapts to an off-centre
object must end at other joint angles than the nominal goal (the adaptive demonstrator,
:mod:`handsdk.demonstrations.demonstrator`, does exactly that). The largest index/thumb joint
error from the nominal goal is still reported (``posture_error``), and ``posture_tolerance``
(rad) makes it a requirement again where a study wants one.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from handsdk.rig import Rig
from handsdk.sim.tasks.base import Task, world_of
from handsdk.sim.tasks.grasp_judge import (
    CONTACT_TOLERANCE,
    DROP_HEIGHT,
    GRASP,
    Arrangement,
    JudgeName,
    Tolerances,
    measure,
    pad_distance,
    verdict,
)
from handsdk.sim.tasks.outcome import ENCODER_ERROR, ENCODER_OFFSETS, Outcome
from handsdk.sim.world import World
from handsdk.skills.base import PUSH, TWIST, task_parameter
from handsdk.skills.postures import Postures

__all__ = ["CONTACT_TOLERANCE", "DROP_HEIGHT", "GRASP", "PinchTask", "pad_distance", "world_extra"]

OVERRUN = 1.0  # s a skill may run past the postures' duration before the episode ends


class PinchTask(Task):
    """Move the pinched object to where the task's postures leave it.

    Args:
        postures: the object's postures: its grasp, and per task its goal and final contacts.
        task: ``"twist"``, ``"push"``, ``"translate"`` (on translate postures) or a task
            parameter in [-1, 1].
        posture_tolerance: rad; None: the joints' error is reported, not judged.
        contact_tolerance: m on the pad surface.
        judge: whose verdict ``success`` is (both can be applied again to ``extra["grasp"]``).
        measure_reference: run the centred reference trial for the arrangement it compares with
            (False: the outcome's measures lack it; the reference trial's own task).

    Raises:
        ConfigurationError: a task that does not run on ``postures``.
    """

    def __init__(self, postures: Postures, task: str | float = "twist", posture_tolerance: float | None = None,
                 contact_tolerance: float = CONTACT_TOLERANCE, judge: JudgeName = "full",
                 measure_reference: bool = True) -> None:
        postures.check_task(task)
        self.postures = postures
        self.parameter = task_parameter(task)
        self.name = task if isinstance(task, str) else {TWIST: "twist", PUSH: "push"}.get(task, f"{task:+.1f}")
        self.posture_tolerance = posture_tolerance
        self.contact_tolerance = contact_tolerance
        self.judge_name: JudgeName = judge
        self.measure_reference = measure_reference

    @classmethod
    def twist(cls, postures: Postures) -> PinchTask:
        """Roll the object from the top of the index fingertip to its side (seed 002 Fig. 4)."""
        return cls(postures, "twist")

    @classmethod
    def push(cls, postures: Postures) -> PinchTask:
        """Roll the object from the top of both fingertips to their bottom (seed 002 Fig. 4)."""
        return cls(postures, "push")

    @classmethod
    def translate(cls, postures: Postures) -> PinchTask:
        """Move the object sideways across both pads (seed 001 Fig. 5 b-2), on translate postures."""
        return cls(postures, "translate")

    def place(self, rig: Rig, offset: npt.ArrayLike) -> None:
        """The stage's frame centred between the pads of the start grasp (seed 002 Fig. 5), the
        object held at ``offset`` in it, the hand open at the pre-grasp; the hand's next target
        steps from there."""
        world = world_of(rig)
        world.define_stage_frame(self.postures.start)
        world.reset(self.postures.pregrasp, object_position=world.stage_to_world(offset), holding=True)
        rig.hand.deactivate()
        rig.hand.activate()  # the first target steps from the measured (pre-grasp) posture

    def step_limit(self, period: float) -> int:
        return round((self.postures.duration + OVERRUN) / period)

    def judge(self, rig: Rig, offset: npt.ArrayLike, steps: int, controller: str) -> Outcome:
        return self.judge_world(world_of(rig), offset, steps, controller)

    def judge_world(self, world: World, offset: npt.ArrayLike, steps: int, controller: str) -> Outcome:
        """:meth:`judge` on the world itself."""
        goal = self.postures.goal(self.parameter)
        measures = measure(world, self.postures.final_contact(self.parameter), goal, self.reference(world))
        tolerances = Tolerances(contact=self.contact_tolerance, posture=self.posture_tolerance)
        judged = verdict(measures, self.judge_name, tolerances)
        contacts = (world.contact_location("index"), world.contact_location("thumb"))
        errors = measures.contact_errors
        ox, oy, oz = (float(v) for v in np.asarray(offset, dtype=float))
        px, py, pz = (float(v) for v in world.object_position())
        return Outcome(task=self.parameter, offset=(ox, oy, oz), success=judged.success, dropped=measures.dropped,
                       posture_reached=self.posture_tolerance is None or measures.posture_error <= self.posture_tolerance,
                       contacts_reached=max(errors) <= self.contact_tolerance, posture_error=measures.posture_error,
                       contact_errors=errors, final_contacts=contacts, steps=steps, controller=controller,
                       reason=judged.reason, extra={**world_extra(world), GRASP: measures.to_dict()},
                       object_position=(px, py, pz), joint_positions=tuple(float(q) for q in world.hand_positions()))

    def reference(self, world: World) -> Arrangement | None:
        """The centred reference trial's arrangement in this world (None: not measured)."""
        if not self.measure_reference:
            return None
        from handsdk.sim.tasks.reference import reference_arrangement  # it runs a trial of this task

        return reference_arrangement(
            self.postures, self.parameter, world.config,
            lambda: PinchTask(self.postures, self.parameter, judge="contacts", measure_reference=False))


def world_extra(world: World) -> dict[str, Any]:
    """What an outcome records of its world beyond the defaults: the joints' hidden error."""
    error = world.config.sensors.encoder_error
    return {ENCODER_ERROR: error, ENCODER_OFFSETS: world.encoder_offsets.tolist()} if error else {}

