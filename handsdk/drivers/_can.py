"""The one CAN helper every CAN driver and emulator shares: open a python-can bus, convert frames.

Owns opening a bus by configuration (any python-can interface: socketcan, pcan, kvaser, slcan,
virtual, ...) with a clear error when it fails (its hint depends on the interface and the cause), and the conversion between the codec's
:class:`~handsdk.drivers.allegro_can.protocol.RawFrame`-shaped tuples and ``can.Message``.
Imports python-can and ``handsdk.interfaces.errors`` only.
"""

from __future__ import annotations

import errno
import logging
import re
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
        DeviceNotFoundError: python-can could not open the bus; the message says why and what to
            do for this interface and this cause (:func:`open_hint`).
    """
    try:
        if interface == "virtual":
            return can.Bus(interface=interface, channel=channel)
        return can.Bus(interface=interface, channel=channel, bitrate=bitrate)
    except Exception as err:  # the interfaces raise what they like (kvaser without canlib: NameError)
        raise DeviceNotFoundError(f"{who}: cannot open CAN bus interface={interface!r} channel={channel!r}: "
                                  f"{str(err).rstrip('.')}. {open_hint(interface, channel, bitrate, err)}") from err


# Python packages python-can's interfaces import on demand (python-can's setup extras).
_PACKAGES = {"usb": "pyusb", "serial": "pyserial", "canalystii": "canalystii", "gs_usb": "gs_usb",
             "uptime": "uptime", "pywin32": "pywin32", "win32event": "pywin32", "nican": "nixnet",
             "nixnet": "nixnet", "cantact": "cantact", "can_remote": "python-can-remote"}
# Vendor libraries outside Python that some interfaces load.
_NATIVE_LIBRARIES = {
    "pcan": "PEAK's PCAN-Basic library (libpcanbasic on Linux, PCANBasic.dll with the PEAK driver on Windows)",
    "kvaser": "Kvaser's CANlib (linuxcan on Linux, the Kvaser drivers on Windows)",
    "vector": "Vector's XL Driver Library",
    "ixxat": "HMS IXXAT's VCI driver",
}
_ADAPTER_HINTS = {
    "socketcan": "Is the adapter plugged in and its interface up? `ip link show {channel}` lists it; "
                 "bring it up with `sudo ip link set {channel} up type can bitrate {bitrate}`",
    "pcan": "Is the PCAN adapter plugged in, and is {channel!r} its channel (PCAN_USBBUS1 for the first "
            "USB adapter)?",
    "kvaser": "Is the Kvaser adapter plugged in, and is {channel!r} its channel number (0 for the first)?",
    "slcan": "Is the adapter plugged in, and is {channel!r} its serial port (/dev/ttyACM0, "
             "/dev/serial/by-id/..., COM3)? `handsdk devices` lists the ports",
    "virtual": "The virtual interface needs only a channel name; is python-can installed whole?",
}


def open_hint(interface: str, channel: str, bitrate: int, err: BaseException) -> str:
    """What to do about ``err`` from opening ``interface``: by its cause first (a missing Python
    package, a missing vendor library, an unknown interface, no SocketCAN in the kernel), then by
    the interface (only socketcan's adapters are configured with ``ip link``).

    >>> open_hint("gs_usb", "0", 1_000_000, ImportError("No module named 'usb'"))
    "python-can's 'gs_usb' interface needs the Python package pyusb: `pip install pyusb`"
    """
    text = f"{err} {err.__cause__ or ''}"
    missing = re.search(r"No module named '([\w.]+)'", text)
    if missing is not None:
        module = missing.group(1).split(".")[0]
        package = _PACKAGES.get(module, module)
        return f"python-can's {interface!r} interface needs the Python package {package}: `pip install {package}`"
    if interface not in can.VALID_INTERFACES:
        return f"python-can has no interface {interface!r}; it knows {', '.join(sorted(can.VALID_INTERFACES))}"
    library = _NATIVE_LIBRARIES.get(interface)
    if library is not None and (isinstance(err, NameError) or re.search(r"librar|unavailable|dll", text, re.I)):
        return f"python-can's {interface!r} interface needs {library}; install it and retry"
    if interface == "socketcan" and isinstance(err, OSError) and err.errno == errno.EAFNOSUPPORT:
        return "This system has no SocketCAN: it needs Linux with the CAN modules (`sudo modprobe can_raw`)"
    hint = _ADAPTER_HINTS.get(interface, "Is the adapter plugged in, its driver installed, and {channel!r} "
                                         "the channel python-can's {interface!r} interface expects?")
    return hint.format(channel=channel, bitrate=bitrate, interface=interface)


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


def receive_queued(bus: can.BusABC, max_frames: int = 10_000) -> list[Received]:
    """Every frame already queued, oldest first, without waiting (error frames skipped)."""
    out: list[Received] = []
    for _ in range(max_frames):
        message = bus.recv(timeout=0.0)
        if message is None:
            break
        if not message.is_error_frame:
            out.append(from_message(message))
    return out


def receive_until(bus: can.BusABC, deadline: float) -> Received | None:
    """The next frame that arrives before ``deadline`` (``time.monotonic()`` s), or None."""
    remaining = deadline - time.monotonic()
    message = bus.recv(timeout=0.0) if remaining <= 0 else bus.recv(timeout=remaining)
    if message is None or message.is_error_frame:
        return None
    return from_message(message)
