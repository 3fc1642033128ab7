"""RollStick in the loop on the Allegro CAN driver and the Digit driver, against their emulators.

The emulator (:class:`~handsdk.sim.emulators.allegro_can.AllegroCanEmulator`) speaks the
hand's CAN protocol and drives the torque-driven roll-stick scene with the duty the driver
sends; the driver (:class:`~handsdk.drivers.allegro_can.AllegroCanHand`, unchanged) runs its own
PD on the bus side. They run in lockstep on the scene's clock
(:class:`~handsdk.sim.emulators.allegro_can.LockstepTimebase`), so the run is deterministic
however slow the computer. The skill commands the driver and reads the Digit either from the
scene directly or, with :func:`emulated_digit`, through the Digit driver
(:class:`~handsdk.drivers.digit.DigitCamera`: OpenCV reading an MJPEG stream over loopback) from
the Digit emulator, which renders the same scene in its own thread.
"""

from __future__ import annotations

import threading
from collections.abc import Iterator
from contextlib import AbstractContextManager, contextmanager, nullcontext
from typing import Any

import numpy as np

from handsdk.drivers.allegro_can import AllegroCanHand
from handsdk.drivers.allegro_can.config import AllegroCanConfig
from handsdk.drivers.digit import DigitCamera, DigitConfig
from handsdk.interfaces.samples import JointTarget, Observation
from handsdk.roll_stick.scene import Reading, RollScene, full_posture
from handsdk.sim.emulators.allegro_can import AllegroCanEmulator, LockstepTimebase
from handsdk.sim.emulators.digit_stream import DigitStreamEmulator, LiveFrames
from handsdk.sim.entities.base import prefixed
from handsdk.skills.base import DoneReason
from handsdk.skills.roll_stick import ContactSource, RollGoal, RollStick
from handsdk.tactile.digit_contact import DigitContact, DigitContactEstimator

SETTLE = 0.3  # s the driver holds the start posture before the skill starts


def run_over_can(scene: RollScene, skill: RollStick, start: np.ndarray, goal: RollGoal, *, y: float = 0.0,
                 channel: str = "roll-stick", period: float = 0.01, max_ticks: int = 400,
                 lock: AbstractContextManager[Any] | None = None) -> tuple[DoneReason, Reading, AllegroCanHand]:
    """Put the object at ``y`` m between the tips at posture ``start`` (7,) rad, hold it through
    the driver, then run ``skill`` to ``goal``; returns why it stopped, the last reading and
    the (closed) driver, whose diagnostics tell how the bus went. ``lock`` is held while the
    physics steps (shared with a Digit emulator rendering the scene from its own thread)."""
    stepping = lock if lock is not None else nullcontext()
    q = full_posture(start)
    with stepping:  # parked while the driver handshakes: the emulator runs in real time then
        scene.put_object(q, y)
        scene.park_object()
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
        with stepping:
            scene.put_object(q, y)
        hand.activate()
        hand.command(JointTarget(q))
        for _ in range(round(SETTLE / period)):
            with stepping:
                timebase.tick(period)
            hand.command(JointTarget(q))

        def observe() -> Observation:
            return Observation(scene.now(), hand.read())

        skill.reset(observe(), goal)
        for _ in range(max_ticks):
            if skill.done:
                break
            hand.command(skill.step(observe()))
            with stepping:
                timebase.tick(period)
        return skill.info.reason, scene.read(), hand
    finally:
        hand.close()
        emulator.close()


@contextmanager
def emulated_digit(scene: RollScene) -> Iterator[tuple[ContactSource, threading.Lock]]:
    """The scene's Digit through the Digit driver and emulator: a contact source and the lock
    to hold while stepping the physics. The object is parked first, so the driver's reference
    frame (taken at connect) has no contact; put the object back afterwards."""
    lock = threading.Lock()
    with lock:
        scene.park_object()
        scene.step(1)
    frames = LiveFrames(scene, camera=prefixed("thumb", scene.digit.camera), gel=prefixed("thumb", "gel"),
                        lock=lock, optics=scene.digit.optics)
    with DigitStreamEmulator(frames) as server, DigitCamera("thumb", DigitConfig(source=server.url)) as camera:
        estimator = DigitContactEstimator(np.asarray(camera.reference.image), scene.digit.optics.geometry)

        def contact() -> DigitContact:
            camera.wait_for_frame()  # the frame in flight may predate the last physics step
            return estimator.estimate(np.asarray(camera.wait_for_frame().image))

        yield contact, lock
    frames.close()
