"""The target guard: the one place a joint target is validated and limited.

Every ``Hand.command()`` passes through :class:`TargetGuard` before a backend sees the target,
so a skill, a script or a replay cannot bypass it. Bad input (wrong shape, NaN, infinity) is
refused with :class:`SafetyLimitError` and nothing is sent; finite targets are clamped to the
joint limits and to a maximum step per control cycle.

Imports only from ``handsdk.interfaces`` samples, specs and errors.
"""

from __future__ import annotations

import logging

import numpy as np

from handsdk.interfaces.errors import SafetyLimitError
from handsdk.interfaces.samples import FloatArray, JointTarget
from handsdk.interfaces.specs import HandSpec

logger = logging.getLogger(__name__)


class TargetGuard:
    """Validates and limits joint targets for one hand.

    Args:
        spec: the hand's limits and maximum step per cycle.

    >>> from handsdk.hands.allegro import allegro_spec
    >>> guard = TargetGuard(allegro_spec())
    >>> reference = np.clip(np.zeros(16), guard.spec.lower, guard.spec.upper)
    >>> sent = guard.apply(JointTarget([9.0] * 16), reference=reference)
    >>> bool(np.all(sent.positions - reference <= guard.spec.max_step + 1e-12))  # one step at most
    True
    """

    def __init__(self, spec: HandSpec) -> None:
        self.spec = spec

    def check(self, target: JointTarget) -> FloatArray:
        """Refuse targets that cannot be made safe by clamping."""
        positions = np.asarray(target.positions, dtype=np.float64)
        if positions.shape != (self.spec.n_joints,):
            raise SafetyLimitError(
                f"joint target for {self.spec.name} has shape {positions.shape}, "
                f"expected ({self.spec.n_joints},); nothing was sent"
            )
        bad = ~np.isfinite(positions)
        if bad.any():
            names = [self.spec.joint_names[i] for i in np.flatnonzero(bad)]
            raise SafetyLimitError(
                f"joint target for {self.spec.name} has non-finite values at {names}; nothing was sent"
            )
        return positions

    def apply(self, target: JointTarget, reference: FloatArray) -> JointTarget:
        """Check, then clamp to the joint limits and to ``max_step`` around ``reference`` (rad).

        Returns:
            The target that may be sent.
        """
        positions = self.check(target)
        lower, upper = self.spec.lower, self.spec.upper
        # np.minimum/np.maximum rather than np.clip: the same result, a fraction of the call
        # overhead on 16 values, and this runs on every command.
        ref = np.minimum(np.maximum(np.asarray(reference, dtype=np.float64), lower), upper)
        step = self.spec.max_step
        limited = np.minimum(np.maximum(positions, np.maximum(lower, ref - step)),
                             np.minimum(upper, ref + step))
        if not np.array_equal(limited, positions):
            logger.debug("target clamped by %.4f rad at most", float(np.max(np.abs(limited - positions))))
        return JointTarget(limited, timestamp=target.timestamp)
