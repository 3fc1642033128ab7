"""What answers on a serial port: the uSkin board, Zaber and GRBL stages, recognised by their own
traffic (``handsdk devices`` prints it).

Ports are named by their stable ``/dev/serial/by-id/...`` name where udev made one (it survives a
replug and a reordering of ``ttyUSB`` numbers). Probing listens for uSkin frames first (passive),
then asks Zaber devices to answer (``/``), then looks for a Grbl welcome line (opening resets an
Arduino; if none comes, a 0x18 soft reset asks for one). Probing sends bytes: not while a stage
is moving.
"""

from __future__ import annotations

import glob
import os
import time
from collections.abc import Callable

from handsdk.interfaces.errors import HandsdkError

BY_ID = "/dev/serial/by-id"
USKIN_BAUDRATE = 3_000_000  # the uSkin driver's default (handsdk.drivers.uskin_serial.config)


def stable_names() -> dict[str, str]:
    """Real device path -> its ``/dev/serial/by-id`` name."""
    names = {}
    for link in sorted(glob.glob(os.path.join(BY_ID, "*"))):
        names[os.path.realpath(link)] = link
    return names


def list_ports() -> list[tuple[str, str]]:
    """(stable name or device path, description) for every serial port pyserial enumerates."""
    from serial.tools import list_ports as tools

    names = stable_names()
    return [(names.get(os.path.realpath(p.device), p.device), p.description or "") for p in tools.comports()]


def probe_uskin(url: str, timeout: float) -> str | None:
    """Listen for uSkin frames; describes the boards and sensors heard."""
    from handsdk.drivers._serial import open_serial
    from handsdk.drivers.uskin_serial.protocol import UskinParser

    port = open_serial(url, USKIN_BAUDRATE, timeout=0.02)
    parser = UskinParser()
    seen: set[tuple[int, int, int]] = set()
    try:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and len(seen) < 64:
            for frame in parser.feed(port.read(4096)):
                seen.add((frame.board, frame.sensor, frame.counts.shape[0]))
    finally:
        port.close()
    if not seen:
        return None
    parts = ", ".join(f"board {b} sensor {s} ({n} taxels)" for b, s, n in sorted(seen))
    return f"uSkin serial board: {parts}"


def probe_zaber(url: str, timeout: float) -> str | None:
    """Send ``/`` (all devices, no command) and collect the replies."""
    from handsdk.drivers._serial import LinePort, ReconnectingPort
    from handsdk.drivers.xyz_stage import zaber
    from handsdk.interfaces.errors import ProtocolError

    lines = LinePort(ReconnectingPort(url, zaber.BAUDRATE, timeout=0.02))
    lines.port.open()
    devices: set[tuple[int, int]] = set()
    try:
        lines.write_line("/")
        deadline = time.monotonic() + timeout
        while (remaining := deadline - time.monotonic()) > 0:
            line = lines.read_line(remaining)
            if line is None:
                break
            try:
                reply = zaber.parse_reply(line)
            except ProtocolError:
                continue
            if reply.kind == "reply":
                devices.add((reply.device, reply.axis))
    finally:
        lines.port.close()
    if not devices:
        return None
    return "Zaber ASCII: " + ", ".join(f"device {d}" + (f" axis {a}" if a else "") for d, a in sorted(devices))


def probe_grbl(url: str, timeout: float) -> str | None:
    """Look for the Grbl welcome line, resetting once (0x18) if the open did not."""
    from handsdk.drivers._serial import LinePort, ReconnectingPort
    from handsdk.drivers.xyz_stage import grbl

    lines = LinePort(ReconnectingPort(url, grbl.BAUDRATE, timeout=0.02))
    lines.port.open()
    try:
        for attempt in range(2):
            if attempt:
                lines.write_bytes(grbl.SOFT_RESET)
            deadline = time.monotonic() + timeout
            while (remaining := deadline - time.monotonic()) > 0:
                line = lines.read_line(remaining)
                if line is None:
                    break
                if grbl.is_banner(line):
                    return f"GRBL: {line}"
    finally:
        lines.port.close()
    return None


PROBES: tuple[Callable[[str, float], str | None], ...] = (probe_uskin, probe_zaber, probe_grbl)


def identify(url: str, timeout: float) -> str:
    """What answers on ``url``: the first probe that recognises it, else why nothing did."""
    for probe in PROBES:
        try:
            answer = probe(url, timeout)
        except (HandsdkError, OSError) as err:
            return f"cannot open: {err}"
        if answer is not None:
            return answer
    return "nothing recognised (uSkin, Zaber, GRBL)"
