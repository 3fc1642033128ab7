"""The ``Hand`` role: joint state in, joint targets out, through the safety layer.

``read()`` and ``command()`` are the same for every backend: state checks, validation, age stamping
and the target guard happen here; backends implement ``_read()`` and ``_send()`` only, so no
backend can send an unchecked target.
"""

from __future__ import annotations

from abc import abstractmethod
from dataclasses import replace
from typing import ClassVar

import numpy as np

from handsdk.control.safety import TargetGuard
from handsdk.interfaces.device import Clock, Device
from handsdk.interfaces.errors import ProtocolError
from handsdk.interfaces.samples import HandState, JointTarget, stamped
from handsdk.interfaces.specs import HandSpec


class Hand(Device):
    """A multi-joint hand commanded by joint position targets.

    Targets and ``positions`` are in the spec's commanded coordinates: the joints where the
    motors are the joints (the Allegro), the motors where they differ (the TWENDY-ONE: 13
    motors for 16 joints). There ``read()`` also checks the spring displacements and fills in
    the joint angles from ``spec.transmission`` if the backend left them out.

    >>> from handsdk.testing.fakes import FakeHand
    >>> with FakeHand() as hand:
    ...     _ = hand.activate()
    ...     sent = hand.command(JointTarget(hand.read().positions))
    ...     sent.positions.shape
    (16,)
    """

    role: ClassVar[str] = "hand"

    def __init__(self, name: str, spec: HandSpec, clock: Clock | None = None) -> None:
        super().__init__(name, clock)
        self._spec = spec
        self._guard = TargetGuard(spec)
        self._last_sent: JointTarget | None = None

    @property
    def spec(self) -> HandSpec:
        return self._spec

    @property
    def last_sent(self) -> JointTarget | None:
        """The last target that went out after safety, or None before the first command."""
        return self._last_sent

    def read(self) -> HandState:
        """The newest joint state, with its age."""
        self._require_connected()
        state = self._read()
        n = self._spec.n_joints
        if state.positions.shape != (n,) or state.velocities.shape != (n,):
            raise ProtocolError(
                f"{self.label} returned positions {state.positions.shape}, "
                f"velocities {state.velocities.shape}; expected ({n},)"
            )
        if self._spec.transmission is not None:
            state = self._with_joint_angles(state)
        return stamped(state, self.clock.now())

    def _with_joint_angles(self, state: HandState) -> HandState:
        """Check a coupled, sprung hand's extra state; derive the joint angles if the backend
        gave only motors and springs."""
        t = self._spec.transmission
        if t is None:
            return state
        springs = state.spring_displacements
        if springs is None or springs.shape != (t.n_springs,):
            raise ProtocolError(f"{self.label} returned spring displacements "
                                f"{None if springs is None else springs.shape}; expected ({t.n_springs},)")
        if state.joint_angles is None:
            return replace(state, joint_angles=t.joint_angles(state.positions, springs))
        if state.joint_angles.shape != (t.n_joints,):
            raise ProtocolError(f"{self.label} returned joint angles {state.joint_angles.shape}; "
                                f"expected ({t.n_joints},)")
        return state

    def command(self, target: JointTarget) -> JointTarget:
        """Send a target through the safety layer.

        Raises:
            SafetyLimitError: NaN, infinite or wrong-shape positions; nothing is sent.
            NotActiveError: the hand is not active.

        Returns:
            The target actually sent: clamped to the joint limits and rate-limited from the
            previous target (``spec.max_speed`` times the time since it, at most ``spec.max_step``).
        """
        self._require_active()
        reference = (
            self._last_sent.positions if self._last_sent is not None else self._read().positions
        )
        safe = self._guard.apply(target, reference, self.clock.now())
        sent = self._send(safe)
        self._last_sent = sent
        return sent

    def activate(self) -> Hand:
        # The first target after activation is stepped from the measured posture.
        self._last_sent = None
        self._guard.reset()
        super().activate()
        return self

    @abstractmethod
    def _read(self) -> HandState:
        """Newest state from the backend."""

    @abstractmethod
    def _send(self, target: JointTarget) -> JointTarget:
        """Apply an already-checked target; return what was sent."""


def hold_target(state: HandState) -> JointTarget:
    """A target that holds the hand where it is."""
    return JointTarget(np.array(state.positions), timestamp=state.timestamp)
