"""The target guard: the one place a joint target is validated and limited.

Every ``Hand.command()`` passes through :class:`TargetGuard` before a backend sees the target,
so a skill, a script or a replay cannot bypass it. Bad input (wrong shape, NaN, infinity) is
refused with :class:`SafetyLimitError` and nothing is sent; finite targets are clamped to the
joint limits and rate-limited: between two commands a joint's target moves at most
``max_speed`` (rad/s) times the time between them, and never more than ``max_step`` in one
command, however long the pause before it. Twenty commands sent back to back therefore move a
target no further than the time they took allows, not twenty steps.

Imports only from ``handsdk.interfaces`` samples, specs and errors.
"""

from __future__ import annotations

import logging

import numpy as np

from handsdk.interfaces.errors import SafetyLimitError
from handsdk.interfaces.samples import FloatArray, JointTarget
from handsdk.interfaces.specs import HandSpec

logger = logging.getLogger(__name__)


DEFAULT_COMMAND_PERIOD = 0.01  # s; a spec without max_speed allows max_step per 10 ms (100 Hz)
_TIME_RESOLUTION = 1e-6  # s; clocks that add up float steps (the simulation's) read 10 ms as 9.999999999 ms


class TargetGuard:
    """Validates and limits joint targets for one hand.

    Args:
        spec: the hand's limits, its ``max_step`` per command and its ``max_speed`` (rad/s;
            None: ``max_step`` per :data:`DEFAULT_COMMAND_PERIOD`).

    >>> from handsdk.hands.allegro import allegro_spec
    >>> guard = TargetGuard(allegro_spec())
    >>> reference = np.clip(np.zeros(16), guard.spec.lower, guard.spec.upper)
    >>> first = guard.apply(JointTarget([9.0] * 16), reference, now=0.0)
    >>> bool(np.all(first.positions - reference <= guard.spec.max_step + 1e-12))  # one step at most
    True
    >>> later = guard.apply(JointTarget([9.0] * 16), first.positions, now=0.001)  # 1 ms later
    >>> round(float(np.max(later.positions - first.positions)), 6)  # 5 rad/s for 1 ms
    0.005
    """

    def __init__(self, spec: HandSpec) -> None:
        self.spec = spec
        speed = spec.max_speed
        self.max_speed: float = float(speed) if speed is not None else spec.max_step / DEFAULT_COMMAND_PERIOD
        self._previous: float | None = None

    def reset(self) -> None:
        """Forget the previous command: the next target is stepped (by ``max_step`` at most) from
        the reference it is given, a measured posture after activation."""
        self._previous = None

    def check(self, target: JointTarget) -> FloatArray:
        """Refuse targets that cannot be made safe by clamping."""
        positions = np.asarray(target.positions, dtype=np.float64)
        if positions.shape != (self.spec.n_joints,):
            raise SafetyLimitError(
                f"joint target for {self.spec.name} has shape {positions.shape}, "
                f"expected ({self.spec.n_joints},); nothing was sent"
            )
        finite = np.isfinite(positions)
        if not finite.all():
            names = [self.spec.joint_names[i] for i in np.flatnonzero(~finite)]
            raise SafetyLimitError(
                f"joint target for {self.spec.name} has non-finite values at {names}; nothing was sent"
            )
        return positions

    def allowed_step(self, now: float | None) -> float:
        """rad a target may move from its reference at ``now`` (s), given the previous command."""
        if now is None or self._previous is None:
            return self.spec.max_step
        elapsed = round(max(0.0, now - self._previous) / _TIME_RESOLUTION) * _TIME_RESOLUTION
        return min(self.spec.max_step, self.max_speed * elapsed)

    def apply(self, target: JointTarget, reference: FloatArray, now: float | None = None) -> JointTarget:
        """Check, then clamp to the joint limits and to the allowed step around ``reference`` (rad).

        Args:
            target: what the caller asks for.
            reference: the previous target (the measured posture for the first command).
            now: s, the hand's clock at this command; the step allowed grows with the time since
                the previous command (:meth:`allowed_step`). None: one ``max_step``, and the rate
                limit is not tracked (a one-off check).

        Returns:
            The target that may be sent.
        """
        positions = self.check(target)
        lower, upper = self.spec.lower, self.spec.upper
        # np.minimum/np.maximum rather than np.clip: the same result, a fraction of the call
        # overhead on 16 values, and this runs on every command.
        ref = np.minimum(np.maximum(np.asarray(reference, dtype=np.float64), lower), upper)
        step = self.allowed_step(now)
        if now is not None:
            self._previous = now
        limited = np.minimum(np.maximum(positions, np.maximum(lower, ref - step)),
                             np.minimum(upper, ref + step))
        if logger.isEnabledFor(logging.DEBUG) and not np.array_equal(limited, positions):
            logger.debug("target clamped by %.4f rad at most", float(np.max(np.abs(limited - positions))))
        return JointTarget(limited, timestamp=target.timestamp)
