"""The one CAN helper every CAN driver and emulator shares: open a python-can bus, convert frames.

Owns opening a bus by configuration (any python-can interface: socketcan, pcan, kvaser, slcan,
virtual, ...) with a clear error when it fails, and the conversion between the codec's
:class:`~handsdk.drivers.allegro_can.protocol.RawFrame`-shaped tuples and ``can.Message``.
Imports python-can and ``handsdk.interfaces.errors`` only.
"""

from __future__ import annotations

import logging
import time
from typing import NamedTuple, Protocol

import can

from handsdk.interfaces.errors import DeviceNotFoundError

logger = logging.getLogger(__name__)


class FrameLike(Protocol):
    """Anything with a frame's three fields (the codec's ``RawFrame``, a :class:`Received`
    frame with its timestamp): what the codec decodes and the bus sends."""

    @property
    def arbitration_id(self) -> int: ...

    @property
    def data(self) -> bytes: ...

    @property
    def is_remote(self) -> bool: ...


class Received(NamedTuple):
    """A received frame: the codec's three fields plus the bus timestamp (s)."""

    arbitration_id: int
    data: bytes
    is_remote: bool
    timestamp: float


def open_bus(interface: str, channel: str, bitrate: int, who: str) -> can.BusABC:
    """Open a python-can bus.

    Args:
        interface: python-can interface name (``socketcan``, ``pcan``, ``virtual`` ...).
        channel: the interface's channel (``can0``, ``PCAN_USBBUS1``, any name on ``virtual``).
        bitrate: bit/s; ignored by interfaces that set it outside the process (socketcan).
        who: the device, for the error message.

    Raises:
        DeviceNotFoundError: python-can could not open the bus; the message names the fix.
    """
    try:
        if interface == "virtual":
            return can.Bus(interface=interface, channel=channel)
        return can.Bus(interface=interface, channel=channel, bitrate=bitrate)
    except (can.CanError, OSError, ImportError, ValueError) as err:
        raise DeviceNotFoundError(
            f"{who}: cannot open CAN bus interface={interface!r} channel={channel!r}: {err}. "
            f"Is the adapter plugged in and the interface up "
            f"(e.g. `sudo ip link set {channel} up type can bitrate {bitrate}`)?"
        ) from err


def to_message(frame: FrameLike) -> can.Message:
    """A standard-id python-can message for a codec frame."""
    if frame.is_remote:
        return can.Message(arbitration_id=frame.arbitration_id, is_extended_id=False,
                           is_remote_frame=True, dlc=0)
    return can.Message(arbitration_id=frame.arbitration_id, is_extended_id=False, data=frame.data)


def from_message(message: can.Message) -> Received:
    return Received(message.arbitration_id, bytes(message.data), bool(message.is_remote_frame),
                    float(message.timestamp))


def send(bus: can.BusABC, frame: FrameLike) -> None:
    """Send one frame (raises ``can.CanError`` as python-can does)."""
    bus.send(to_message(frame))


def drain(bus: can.BusABC, max_frames: int = 10_000, timeout: float = 0.0) -> int:
    """Read and drop whatever is queued (stale frames from before we connected); returns how many."""
    dropped = 0
    while dropped < max_frames:
        if bus.recv(timeout=timeout) is None:
            break
        dropped += 1
    if dropped:
        logger.debug("drained %d stale CAN frames", dropped)
    return dropped


def receive_until(bus: can.BusABC, deadline: float) -> Received | None:
    """The next frame that arrives before ``deadline`` (``time.monotonic()`` s), or None."""
    remaining = deadline - time.monotonic()
    message = bus.recv(timeout=0.0) if remaining <= 0 else bus.recv(timeout=remaining)
    if message is None or message.is_error_frame:
        return None
    return from_message(message)
