"""The ``Stage`` role: an XYZ positioning stage (seed 002 Fig. 5) that places objects.

Soft limits and resolution are enforced here, before a backend sees a move: a target outside
the travel raises :class:`SafetyLimitError` and nothing moves. A move or homing that was waited
for is confirmed from the stage's own state afterwards: one that ended elsewhere raises
:class:`StageMoveError`, never success. ``stop()`` halts any move where the stage is, and
``close()`` stops the stage before it lets go of it.
"""

from __future__ import annotations

import logging
from abc import abstractmethod
from typing import ClassVar

import numpy as np
import numpy.typing as npt

from handsdk.interfaces.device import Clock, Device, State
from handsdk.interfaces.errors import DeviceFaultError, DeviceTimeoutError, SafetyLimitError
from handsdk.interfaces.samples import FloatArray, StageState, stamped
from handsdk.interfaces.specs import StageSpec

logger = logging.getLogger(__name__)


class StageMoveError(DeviceFaultError):
    """A move or homing was accepted but the stage did not end where it should (``reached``, m)."""

    def __init__(self, message: str, reached: FloatArray) -> None:
        super().__init__(message)
        self.reached = reached


class Stage(Device):
    """A three-axis positioning stage; positions in m in the stage frame."""

    role: ClassVar[str] = "stage"

    def __init__(self, name: str, spec: StageSpec, clock: Clock | None = None) -> None:
        super().__init__(name, clock)
        self._spec = spec

    @property
    def spec(self) -> StageSpec:
        return self._spec

    def read(self) -> StageState:
        """The stage's newest state (position, idle, homed), with its age."""
        self._require_connected()
        state = self._state_now()
        return stamped(state, self.clock.now())

    def position(self) -> FloatArray:
        """(3,) m."""
        return self.read().position

    def is_idle(self) -> bool:
        return self.read().is_idle

    def home(self, wait: bool = True, timeout: float = 60.0) -> None:
        """Run the homing cycle; with ``wait``, block until done and confirm the stage is homed.

        Raises:
            StageMoveError: the cycle ended but the stage does not report itself homed.
        """
        self._require_active()
        self._home()
        if wait:
            self.wait_idle(timeout)
            self._confirm(None)

    def move_to(self, position: npt.ArrayLike, wait: bool = True, timeout: float = 30.0) -> FloatArray:
        """Move to an absolute position (3,) m; returns the position commanded after rounding to
        the stage's resolution. With ``wait``, blocks until idle and confirms the position reached.

        Raises:
            SafetyLimitError: non-finite or outside the soft limits; nothing moves.
            StageMoveError: the move ended more than one resolution step from the target.
        """
        self._require_active()
        target = self._checked(position)
        self._move_to(target)
        if wait:
            self.wait_idle(timeout)
            self._confirm(target)
        return target

    def move_by(self, delta: npt.ArrayLike, wait: bool = True, timeout: float = 30.0) -> FloatArray:
        return self.move_to(self.position() + np.asarray(delta, dtype=np.float64), wait, timeout)

    def stop(self, wait: bool = True, timeout: float = 5.0) -> None:
        """Halt any move and stay where the stage is. Allowed whenever connected, active or not:
        stopping is always safe. With ``wait``, blocks until the stage is idle."""
        self._require_connected()
        self._stop()
        if wait:
            self.wait_idle(timeout)

    def close(self) -> None:
        """Stop the stage, then close it; the transport is released even if stopping fails, and
        that failure is raised afterwards (the stage may still be moving)."""
        stop_failure: Exception | None = None
        if self.state is not State.CLOSED:
            try:
                self._stop()
            except Exception as err:  # whatever it was, the transport is still released below
                logger.error("%s: stopping on close failed: %s", self.label, err)
                stop_failure = err
        super().close()
        if stop_failure is not None:
            raise stop_failure

    def wait_idle(self, timeout: float = 30.0) -> None:
        """Block until no move is in progress; :class:`DeviceTimeoutError` after ``timeout`` s."""
        deadline = self.clock.now() + timeout
        while not self._state_now().is_idle:
            if self.clock.now() > deadline:
                raise DeviceTimeoutError(f"{self.label} still moving after {timeout:.1f} s")
            self._wait(0.01)

    def _checked(self, position: npt.ArrayLike) -> FloatArray:
        target = np.asarray(position, dtype=np.float64)
        if target.shape != (3,) or not np.all(np.isfinite(target)):
            raise SafetyLimitError(f"{self.label}: target {position!r} is not 3 finite numbers (m)")
        spec = self._spec
        if np.any(target < spec.lower - 1e-12) or np.any(target > spec.upper + 1e-12):
            raise SafetyLimitError(
                f"{self.label}: target {np.round(target, 6).tolist()} m is outside the soft limits "
                f"{spec.lower.tolist()} .. {spec.upper.tolist()} m; nothing moved"
            )
        return np.round(target / spec.resolution) * spec.resolution

    def _confirm(self, target: FloatArray | None) -> None:
        """After a waited move (``target``) or homing (None): the stage's own state must agree."""
        state = self._state_now()
        if target is None:
            if not state.is_homed:
                raise StageMoveError(f"{self.label}: homing ended but the stage is not homed", state.position)
            return
        if not np.allclose(state.position, target, rtol=0.0, atol=self._spec.resolution * 1.01):
            raise StageMoveError(
                f"{self.label}: the move to {np.round(target, 6).tolist()} m ended at "
                f"{np.round(state.position, 6).tolist()} m; the stage did not get there", state.position)

    def _wait(self, seconds: float) -> None:
        """Let time pass while polling (hardware: sleep; sim: step the world)."""
        import time

        time.sleep(seconds)

    @abstractmethod
    def _state_now(self) -> StageState: ...

    @abstractmethod
    def _home(self) -> None: ...

    @abstractmethod
    def _move_to(self, position: FloatArray) -> None:
        """Start a move to an already-checked absolute position (m)."""

    @abstractmethod
    def _stop(self) -> None:
        """Halt any move now (decelerating where the device does) and drop queued moves."""
