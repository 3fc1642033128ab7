"""RollStick in the loop on the Allegro CAN driver, against its emulator on a virtual bus.

The emulator (:class:`~handsdk.sim.emulators.allegro_can.AllegroCanEmulator`) speaks the
hand's CAN protocol and drives the torque-driven roll-stick scene with the duty the driver
sends; the driver (:class:`~handsdk.drivers.allegro_can.AllegroCanHand`, unchanged) runs its own
PD on the bus side. They run in lockstep on the scene's clock
(:class:`~handsdk.sim.emulators.allegro_can.LockstepTimebase`), so the run is deterministic
however slow the computer. The skill reads the Digit from the scene and commands the driver.
"""

from __future__ import annotations

import numpy as np

from handsdk.drivers.allegro_can import AllegroCanHand
from handsdk.drivers.allegro_can.config import AllegroCanConfig
from handsdk.interfaces.samples import JointTarget, Observation
from handsdk.roll_stick.scene import Reading, RollScene, full_posture
from handsdk.sim.emulators.allegro_can import AllegroCanEmulator, LockstepTimebase
from handsdk.skills.base import DoneReason
from handsdk.skills.roll_stick import RollGoal, RollStick

SETTLE = 0.3  # s the driver holds the start posture before the skill starts


def run_over_can(scene: RollScene, skill: RollStick, start: np.ndarray, goal: RollGoal, *, y: float = 0.0,
                 channel: str = "roll-stick", period: float = 0.01,
                 max_ticks: int = 400) -> tuple[DoneReason, Reading, AllegroCanHand]:
    """Put the object at ``y`` m between the tips at posture ``start`` (7,) rad, hold it through
    the driver, then run ``skill`` to ``goal``; returns why it stopped, the last reading and
    the (closed) driver, whose diagnostics tell how the bus went."""
    q = full_posture(start)
    scene.put_object(q, y)
    emulator = AllegroCanEmulator(channel=channel, plant=scene)
    hand = AllegroCanHand("hand", AllegroCanConfig(interface="virtual", channel=channel, foreign_listen_s=0.0),
                          clock=scene)
    timebase = LockstepTimebase(emulator, hand)
    emulator.start()  # real time while the driver handshakes, then lockstep
    try:
        hand.connect()
    finally:
        emulator.stop()
    try:
        hand.activate()
        hand.command(JointTarget(q))
        for _ in range(round(SETTLE / period)):
            timebase.tick(period)
            hand.command(JointTarget(q))

        def observe() -> Observation:
            return Observation(scene.now(), hand.read())

        skill.reset(observe(), goal)
        for _ in range(max_ticks):
            if skill.done:
                break
            hand.command(skill.step(observe()))
            timebase.tick(period)
        return skill.info.reason, scene.read(), hand
    finally:
        hand.close()
        emulator.close()
