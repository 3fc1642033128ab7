"""The papers' tasks on an object in the index-thumb pinch: twist, push, the motions in between
(seed 002) and translate (seed 001), each judged as the papers define success.

Seed 001 Sec. V-A: success = the object was not dropped and the desired grasping posture was
reached. Seed 002 Sec. V-A says what the grasping posture is: where the object ends on the
fingertips (push, at the bottom of both fingertips; twist, at the side of the index fingertip and
the middle of the thumb). We judge:

* dropped: the object fell (its centre below :data:`DROP_HEIGHT`) or is no longer touched by
  both pads;
* contacts reached: each pad's final contact within ``contact_tolerance`` (m on the pad surface)
  of where the task should leave it (the centred reference trial, stored with the postures).

The joint angles are not part of success: a grasp is defined by where the object sits, and a
controller that adapts to an off-centre object must end at other joint angles than the nominal
goal (the adaptive demonstrator, :mod:`handsdk.demonstrations.demonstrator`, does exactly that).
The largest index/thumb joint error from the nominal goal is still reported (``posture_error``),
and ``posture_tolerance`` (rad) makes it a requirement again where a study wants one.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from handsdk.hands import allegro
from handsdk.rig import Rig
from handsdk.sim.entities.fingertip import PAD_SEMI_AXES
from handsdk.sim.tasks.base import Task, world_of
from handsdk.sim.tasks.outcome import ENCODER_ERROR, ENCODER_OFFSETS, Outcome
from handsdk.sim.world import World
from handsdk.skills.base import PUSH, TWIST, task_parameter
from handsdk.skills.postures import Postures

DROP_HEIGHT = 0.12  # m: an object whose centre falls below this was dropped
CONTACT_TOLERANCE = 0.0025  # m on the pad surface: half a taxel pitch, i.e. the object ends on
# the same taxel as in the reference trial
OVERRUN = 1.0  # s a skill may run past the postures' duration before the episode ends


def pad_distance(a: tuple[float, float], b: npt.NDArray[np.float64]) -> float:
    """Approximate distance on the pad surface between two (height, angle) points, m."""
    return float(np.hypot(a[0] - b[0], (a[1] - b[1]) * PAD_SEMI_AXES[1]))


class PinchTask(Task):
    """Move the pinched object to where the task's postures leave it.

    Args:
        postures: the object's postures: its grasp, and per task its goal and final contacts.
        task: ``"twist"``, ``"push"``, ``"translate"`` (on translate postures) or a task
            parameter in [-1, 1].
        posture_tolerance: rad; None: the joints' error is reported, not judged.
        contact_tolerance: m on the pad surface.

    Raises:
        ConfigurationError: a task that does not run on ``postures``.
    """

    def __init__(self, postures: Postures, task: str | float = "twist", posture_tolerance: float | None = None,
                 contact_tolerance: float = CONTACT_TOLERANCE) -> None:
        postures.check_task(task)
        self.postures = postures
        self.parameter = task_parameter(task)
        self.name = task if isinstance(task, str) else {TWIST: "twist", PUSH: "push"}.get(task, f"{task:+.1f}")
        self.posture_tolerance = posture_tolerance
        self.contact_tolerance = contact_tolerance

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
        joints = world.hand_positions()
        active = np.array(allegro.INDEX + allegro.THUMB)
        posture_error = float(np.max(np.abs(joints[active] - goal[active])))
        contacts = (world.contact_location("index"), world.contact_location("thumb"))
        expected = self.postures.final_contact(self.parameter)
        position = world.object_position()
        dropped = bool(position[2] < DROP_HEIGHT) or contacts[0] is None or contacts[1] is None
        errors = tuple(pad_distance(c, e) if c is not None else float("inf") for c, e in zip(contacts, expected))
        posture_ok = self.posture_tolerance is None or posture_error <= self.posture_tolerance
        contacts_ok = all(e <= self.contact_tolerance for e in errors)
        success = not dropped and posture_ok and contacts_ok
        if dropped:
            reason = "dropped"
        elif not posture_ok:
            reason = f"posture off by {posture_error:.2f} rad"
        elif not contacts_ok:
            reason = f"contacts off by {max(errors) * 1e3:.1f} mm"
        else:
            reason = "success"
        ox, oy, oz = (float(v) for v in np.asarray(offset, dtype=float))
        px, py, pz = (float(v) for v in position)
        return Outcome(task=self.parameter, offset=(ox, oy, oz), success=success, dropped=dropped,
                       posture_reached=posture_ok, contacts_reached=contacts_ok, posture_error=posture_error,
                       contact_errors=(errors[0], errors[1]), final_contacts=contacts, steps=steps,
                       controller=controller, reason=reason, extra=world_extra(world),
                       object_position=(px, py, pz), joint_positions=tuple(float(q) for q in joints))


def world_extra(world: World) -> dict[str, Any]:
    """What an outcome records of its world beyond the defaults: the joints' hidden error."""
    error = world.config.sensors.encoder_error
    return {ENCODER_ERROR: error, ENCODER_OFFSETS: world.encoder_offsets.tolist()} if error else {}

