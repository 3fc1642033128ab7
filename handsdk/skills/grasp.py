"""The grasp that starts every trial: close the fingers on an object the stage holds, press on
by taxel force, and let the stage go (seed 002 Fig. 5: the stage places the object between the
fingertips; the fingers close to the start posture).

It uses only a rig's interfaces (``rig.hand`` through its safety layer, the tactile arrays in
``rig.observe()``, ``rig.stage``, ``rig.tick()``), so the same code runs on MuJoCo, a replay and
the hardware. Where the object is placed is not its business: in simulation the task puts it
there (:meth:`handsdk.sim.tasks.PinchTask.place`); on hardware :meth:`Grasp.open` opens the
hand and the application moves the stage.

1. Close: the targets move from the pre-grasp to ``postures.start`` over ``close_time`` s, then
   hold it ``settle_time`` s.
2. Press (with a grasp force): the closing joints (index j1, thumb j2) flex on in small steps,
   each given time to press, while that pad's taxels read less than the force in all
   (:func:`press_on`).
3. Hand over: the stage lets go (:class:`ReleasingStage`, or a retreat by ``retract`` m), and
   the grasp settles ``settle_time`` s more.

>>> from handsdk.skills.postures import load_postures
>>> Grasp(load_postures("sphere_40"), force=GRASP_FORCE).force
0.05
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

from handsdk.control.interpolation import interpolate
from handsdk.hands import allegro
from handsdk.interfaces.errors import ConfigurationError, DeviceTimeoutError
from handsdk.interfaces.samples import JointTarget
from handsdk.skills.grip_reflex import light_pads
from handsdk.skills.postures import Postures

if TYPE_CHECKING:
    from handsdk.interfaces.stage import Stage
    from handsdk.rig import Rig

# N each pad is pressed to before the stage lets go, where the postures set no force of their
# own (``Postures.pressing_to``): enough to hold a grasp towards a pad's edge, too little to flex
# on from a centred one. The evaluations and the demo close so; collecting training data does
# not unless asked, so that the commands on the shipped network's card record what it was
# trained on (docs/skills.md).
GRASP_FORCE = 0.05

# The contact-guarded close: small steps, each given time to press, to at most 0.04 rad.
PRESS_STEP = 0.0025  # rad per step, on index j1 and thumb j2 each
PRESS_SETTLE = 5  # control steps between steps
PRESS_STEPS = 16  # steps at most

OPEN_TOLERANCE = 0.01  # rad: a hand this close to the pre-grasp on every joint is open


@runtime_checkable
class ReleasingStage(Protocol):
    """A stage whose holder can let go of the object (the simulated stage's weld; a gripper)."""

    def release(self) -> None: ...


def press_on(rig: Rig, start: npt.ArrayLike, force: float) -> npt.NDArray[np.float64]:
    """Flex the closing joints of ``start`` (16,) on, each while its pad's taxels read less than
    ``force`` N of normal force in all, commanding each step; returns the start so reached."""
    reached = np.array(start, dtype=float)
    for _ in range(PRESS_STEPS):
        light = light_pads(rig.observe(), force)
        if not any(light):
            break
        for joint, flex in zip(allegro.CLOSING_JOINTS, light):
            reached[joint] += PRESS_STEP if flex else 0.0
        for _ in range(PRESS_SETTLE):
            rig.hand.command(JointTarget(reached))
            rig.tick()
    return reached


class Grasp:
    """Close on the object the stage holds and take it over.

    Args:
        postures: ``pregrasp`` and ``start`` of the object.
        force: N of taxel normal force each pad is pressed to; default ``postures.grasp_force``
            (None there too: close to ``start`` as designed, no press).
        close_time: s from the pre-grasp to the start posture.
        settle_time: s held before and after the stage lets go.
        retract: (3,) m, the stage move that takes its holder away from the object, for a stage
            that cannot let go (:class:`ReleasingStage`); None: such a stage is an error.

    Raises:
        ConfigurationError: a force that is not a finite N > 0, or times that are not >= 0.
    """

    name = "grasp"

    def __init__(self, postures: Postures, force: float | None = None, close_time: float = 0.5,
                 settle_time: float = 0.3, retract: npt.ArrayLike | None = None) -> None:
        self.postures = postures
        self.force = postures.grasp_force if force is None else float(force)
        if self.force is not None and not (math.isfinite(self.force) and self.force > 0):
            raise ConfigurationError(f"grasp force must be a finite N > 0, got {self.force}")
        if not (close_time >= 0 and settle_time >= 0):
            raise ConfigurationError(f"grasp close_time {close_time} s and settle_time {settle_time} s must be >= 0")
        self.close_time = close_time
        self.settle_time = settle_time
        self.retract = None if retract is None else np.asarray(retract, dtype=float)
        self.start: npt.NDArray[np.float64] | None = None  # the start the last grasp reached

    def open(self, rig: Rig, timeout: float = 5.0) -> None:
        """Move the hand to the pre-grasp (the safety layer limits the speed), before the stage
        brings the object in; a hand already there is left as it is.

        Raises:
            DeviceTimeoutError: not there after ``timeout`` s.
        """
        pregrasp = self.postures.pregrasp
        for _ in range(round(timeout / rig.period)):
            if np.max(np.abs(rig.hand.read().positions - pregrasp)) <= OPEN_TOLERANCE:
                return
            rig.hand.command(JointTarget(pregrasp))
            rig.tick()
        raise DeviceTimeoutError(f"the hand did not reach the pre-grasp of {self.postures.name} in {timeout} s")

    def run(self, rig: Rig) -> npt.NDArray[np.float64]:
        """Close, press on, hand over and settle; returns the start posture the fingers hold
        (16,) rad: ``postures.start``, or further where the press flexed on."""
        start = self.postures.start
        steps = max(1, round(self.close_time / rig.period))
        for k in range(steps):
            rig.hand.command(JointTarget(interpolate(self.postures.pregrasp, start, (k + 1) / steps)))
            rig.tick()
        self._hold(rig, start)
        if self.force is not None:
            start = press_on(rig, start, self.force)
        self.hand_over(rig.stage)
        self._hold(rig, start)
        self.start = np.array(start, dtype=float)
        return self.start.copy()

    def hand_over(self, stage: Stage) -> None:
        """Let the stage go of the object: it releases it, or moves its holder by ``retract``.

        Raises:
            ConfigurationError: a stage that cannot let go, and no ``retract``.
        """
        if isinstance(stage, ReleasingStage):
            stage.release()
        elif self.retract is not None:
            stage.move_by(self.retract)
        else:
            raise ConfigurationError(
                f"{stage.label} cannot let go of the object; give Grasp(retract=...) the stage move"
                " (m) that takes its holder away")

    def _hold(self, rig: Rig, posture: npt.NDArray[np.float64]) -> None:
        for _ in range(round(self.settle_time / rig.period)):
            rig.hand.command(JointTarget(posture))
            rig.tick()
