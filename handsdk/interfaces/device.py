"""The lifecycle every device shares, and the clocks samples are stamped with.

``connect()`` (transport up, identity read, stale frames drained) -> ``activate()`` (power and motion
on) -> ``deactivate()`` -> ``close()``. Reading works after ``connect()``, moving only after
``activate()``. ``close()`` may be called any number of times; the context manager closes on every
exit path, exceptions included, and closing an active device deactivates it first.

Backends implement the private hooks (``_connect`` ...); the public methods here own the state
machine, so no backend can skip a step.
"""

from __future__ import annotations

import enum
import logging
import time
import warnings
from abc import ABC
from types import TracebackType
from typing import ClassVar, Protocol, Self

from handsdk.interfaces.errors import DeviceFaultError, NotActiveError, NotConnectedError

logger = logging.getLogger(__name__)


class Clock(Protocol):
    """Where "now" comes from: wall time on hardware, simulated time in MuJoCo, recorded time in
    replay."""

    def now(self) -> float: ...


class MonotonicClock:
    """Seconds from ``time.monotonic()``."""

    def now(self) -> float:
        return time.monotonic()


class State(enum.Enum):
    CLOSED = "closed"
    CONNECTED = "connected"
    ACTIVE = "active"


class Device(ABC):
    """Base of every device role.

    Args:
        name: what this device is called in its rig (``"index"``, ``"hand"``); errors name it.
        clock: the clock samples are stamped with and aged against.
    """

    role: ClassVar[str] = "device"
    backend: ClassVar[str] = "abstract"

    def __init__(self, name: str, clock: Clock | None = None) -> None:
        self.name = name
        self.clock: Clock = clock if clock is not None else MonotonicClock()
        self._state = State.CLOSED
        self._fault: str | None = None

    # -- public lifecycle -------------------------------------------------------------------
    @property
    def state(self) -> State:
        return self._state

    @property
    def fault(self) -> str | None:
        """Why the device is faulted, or None. A faulted device refuses to move."""
        return self._fault

    @property
    def label(self) -> str:
        """``role 'name' (backend)``, for messages."""
        return f"{self.role} {self.name!r} ({self.backend})"

    def connect(self) -> Self:
        if self._state is State.CLOSED:
            self._connect()
            self._state = State.CONNECTED
            logger.info("%s connected", self.label)
        return self

    def activate(self) -> Self:
        self._require_connected()
        if self._state is State.CONNECTED:
            if self._fault is not None:
                raise DeviceFaultError(f"{self.label} is faulted ({self._fault}); clear_fault() first")
            self._activate()
            self._state = State.ACTIVE
            logger.info("%s active", self.label)
        return self

    def deactivate(self) -> None:
        if self._state is State.ACTIVE:
            try:
                self._deactivate()
            finally:
                self._state = State.CONNECTED
                logger.info("%s deactivated", self.label)

    def close(self) -> None:
        if self._state is State.CLOSED:
            return
        try:
            self.deactivate()
        finally:
            try:
                self._close()
            finally:
                self._state = State.CLOSED
                logger.info("%s closed", self.label)

    def clear_fault(self) -> None:
        """Forget a fault once its cause is gone (the next ``activate()`` is allowed)."""
        self._fault = None

    def __enter__(self) -> Self:
        return self.connect()

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()

    def __del__(self) -> None:
        if getattr(self, "_state", State.CLOSED) is not State.CLOSED:
            warnings.warn(f"{self.label} was not closed; closing it now", ResourceWarning, stacklevel=1)
            try:
                self.close()
            except Exception:
                logger.exception("closing %s from __del__ failed", self.label)

    # -- guards -----------------------------------------------------------------------------
    def _require_connected(self) -> None:
        if self._state is State.CLOSED:
            raise NotConnectedError(f"{self.label} is not connected; call connect() first")

    def _require_active(self) -> None:
        self._require_connected()
        if self._fault is not None:
            raise DeviceFaultError(f"{self.label} is faulted: {self._fault}")
        if self._state is not State.ACTIVE:
            raise NotActiveError(f"{self.label} is not active; call activate() first")

    def _set_fault(self, reason: str) -> None:
        """Fault the device; the first cause is kept (later ones are usually its consequences)."""
        if self._fault is None:
            logger.warning("%s fault: %s", self.label, reason)
            self._fault = reason
        else:
            logger.debug("%s fault while faulted (%s): %s", self.label, self._fault, reason)

    # -- hooks for backends -----------------------------------------------------------------
    def _connect(self) -> None:
        """Bring the transport up, read identity, drain stale frames."""

    def _activate(self) -> None:
        """Power and motion on."""

    def _deactivate(self) -> None:
        """Stop applying force (torques to zero, servo off)."""

    def _close(self) -> None:
        """Release the transport."""
