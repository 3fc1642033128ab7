"""The joint PD law and the velocity estimate a torque-controlled hand's loop runs.

``PDLaw`` computes ``clip(Kp*(q_des - q) - Kd*qdot + feedforward, -limit, limit)`` per joint, in
whatever torque unit the gains are in (the Allegro driver uses normalised duty, reference/allegro.md
§2.2: ROS2 ``PdController``). ``VelocityEstimator`` is a finite difference over the measured
interval followed by a first-order low-pass (ROS2 ``v4_sdk.hpp`` ``JointState``: derivative plus a
30 Hz low-pass, §2.1). Both are allocation-light numpy, for a 333 Hz loop in Python.

Imports numpy only.

>>> law = PDLaw(kp=np.full(2, 2.0), kd=np.full(2, 0.1), limit=np.full(2, 0.5))
>>> law.torque(np.array([1.0, 0.1]), np.zeros(2), np.zeros(2)).tolist()
[0.5, 0.2]
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from handsdk.interfaces.errors import ConfigurationError

FloatArray = npt.NDArray[np.float64]


class PDLaw:
    """Per-joint PD with a symmetric clamp.

    Args:
        kp: (n,) torque per rad.
        kd: (n,) torque * s per rad.
        limit: (n,) largest |torque| allowed, same unit.
    """

    def __init__(self, kp: FloatArray, kd: FloatArray, limit: FloatArray) -> None:
        self.kp = np.array(kp, dtype=np.float64)
        self.kd = np.array(kd, dtype=np.float64)
        self.limit = np.array(limit, dtype=np.float64)
        if not self.kp.shape == self.kd.shape == self.limit.shape:
            raise ConfigurationError(f"gain shapes differ: kp {self.kp.shape}, kd {self.kd.shape}, "
                             f"limit {self.limit.shape}")
        if np.any(self.limit < 0):
            raise ConfigurationError("torque limits must be >= 0")

    def torque(self, target: FloatArray, position: FloatArray, velocity: FloatArray,
               feedforward: FloatArray | None = None) -> FloatArray:
        """(n,) clamped torque for target and measured position (rad) and velocity (rad/s)."""
        out = self.kp * (target - position) - self.kd * velocity
        if feedforward is not None:
            out += feedforward
        np.clip(out, -self.limit, self.limit, out=out)
        return out


class VelocityEstimator:
    """Finite-difference velocity with a first-order low-pass.

    Args:
        n: number of joints.
        cutoff_hz: low-pass cutoff (Hz).
        nominal_period: s; measured intervals are kept within [0.25, 4] times this, so a late or
            duplicated sample cannot produce a velocity spike.

    >>> est = VelocityEstimator(1, cutoff_hz=1e6, nominal_period=0.01)
    >>> est.update(np.zeros(1), 0.0).tolist()
    [0.0]
    >>> round(float(est.update(np.full(1, 0.01), 0.01)[0]), 3)
    1.0
    """

    def __init__(self, n: int, cutoff_hz: float, nominal_period: float) -> None:
        self.tau = 1.0 / (2.0 * math.pi * cutoff_hz)
        self.nominal_period = nominal_period
        self._last_q: FloatArray | None = None
        self._last_t = 0.0
        self._v = np.zeros(n)

    def reset(self) -> None:
        self._last_q = None
        self._v[:] = 0.0

    def update(self, position: FloatArray, t: float) -> FloatArray:
        """The filtered velocity (rad/s) after a sample taken at ``t`` (s); returns a copy."""
        if self._last_q is None:
            self._last_q = np.array(position, dtype=np.float64)
            self._last_t = t
            return self._v.copy()
        dt = min(max(t - self._last_t, 0.25 * self.nominal_period), 4.0 * self.nominal_period)
        raw = (position - self._last_q) / dt
        alpha = dt / (dt + self.tau)
        self._v += alpha * (raw - self._v)
        self._last_q[:] = position
        self._last_t = t
        return self._v.copy()
