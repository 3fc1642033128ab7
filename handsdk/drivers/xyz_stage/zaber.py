"""Zaber ASCII protocol: message formats, checksum, warning flags; shared by driver and emulator.

Facts (reference/stage_twendy.md A.2; zaber.com/articles/ascii-protocol [S10], zaber.com/wiki/ASCII
[S11], Zaber Motion Library ``WarningFlags`` [S12], stphnt/zproto ``src/ascii`` [S13]):

* 115200 8N1 on current devices; the device takes CR, LF or both, and replies with CRLF.
* command ``/[device] [axis] [id] command args[:CC]`` (device 0 or omitted: all; axis 0: the device);
* reply ``@DD A [ID] FLAG STATUS WARN DATA[:CC]`` e.g. ``@01 0 OK IDLE -- 0``; FLAG is OK or RJ (the
  reason in DATA, e.g. ``BADCOMMAND``), STATUS BUSY or IDLE, WARN the highest-priority flag (``--``);
* alert ``!DD A STATUS WARN [data]`` (unsolicited, e.g. when a move ends) and info ``#DD A text``;
* the reply comes when a command is accepted, not when the move ends: poll until IDLE;
* checksum ``:CC``: sum of the bytes after the type character, mod 256, two's complement, 2 hex
  digits (``01 tools echo`` -> 0x8F).

Positions are in microsteps, whose size depends on the product (one published example:
0.49609375 um per microstep, PyPI ``zaber_device`` README [S16]).

This module imports nothing from handsdk but the errors.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from handsdk.interfaces.errors import DeviceFaultError, ProtocolError

BAUDRATE = 115200  # [S14]: typical for current Zaber ASCII devices

# Two-letter warning flags and their meaning [S12][S13]; F* faults, W* warnings, N* notices.
WARNING_FLAGS: dict[str, str] = {
    "FF": "critical system error", "FN": "peripheral not supported", "FZ": "peripheral inactive",
    "FH": "hardware emergency stop", "FV": "over- or under-voltage",
    "FO": "driver disabled (fw >= 7.11)", "FD": "driver disabled (fw <= 7.10)",
    "FC": "current inrush", "FM": "motor temperature", "FQ": "encoder error", "FI": "index error",
    "FA": "analog encoder sync", "FR": "overdrive limit", "FS": "stalled and stopped",
    "FB": "stream bounds", "FP": "interpolated path deviation", "FE": "limit error",
    "FT": "excessive twist", "WL": "unexpected limit trigger", "WV": "voltage out of range",
    "WT": "controller temperature high", "WS": "stalled with recovery",
    "WM": "displaced when stationary", "WP": "invalid calibration type",
    "WR": "no reference position", "WH": "device not homed", "NC": "manual control",
    "NI": "movement interrupted", "ND": "stream discontinuity", "NR": "value rounded",
    "NT": "value truncated", "NU": "setting update pending", "NJ": "joystick calibrating",
    "NB": "firmware update mode (fw 6)",
}
NOT_HOMED_FLAGS = frozenset({"WR", "WH"})


class ZaberRejectedError(ProtocolError):
    """The device answered ``RJ``: it refused the command (``reason``: BADCOMMAND, BADDATA...)."""

    def __init__(self, message: str, reason: str) -> None:
        super().__init__(message)
        self.reason = reason


def checksum(body: str) -> int:
    """LRC of the text after the type character and before ``:`` [S13].

    >>> f"{checksum('01 tools echo'):02X}"
    '8F'
    """
    return (-sum(body.encode("ascii"))) % 256


def _split_checksum(text: str) -> str:
    body, sep, cc = text.rpartition(":")
    if not sep or len(cc) != 2 or " " in cc:
        return text
    try:
        expected = int(cc, 16)
    except ValueError:
        return text
    if checksum(body[1:]) != expected:
        raise ProtocolError(f"Zaber message {text!r}: checksum {cc} does not match {checksum(body[1:]):02X}")
    return body


@dataclass(frozen=True)
class ZaberCommand:
    """A host command: ``/device axis [id] text``."""

    device: int
    axis: int
    text: str
    message_id: int | None = None

    def encode(self, with_checksum: bool = False) -> bytes:
        """Bytes on the wire, LF-terminated.

        >>> ZaberCommand(1, 1, "move abs 1000").encode()
        b'/1 1 move abs 1000\\n'
        """
        parts = [str(self.device), str(self.axis)]
        if self.message_id is not None:
            parts.append(str(self.message_id))
        body = " ".join(parts + ([self.text] if self.text else []))
        if with_checksum:
            body += f":{checksum(body):02X}"
        return f"/{body}\n".encode("ascii")

    @classmethod
    def parse(cls, line: str) -> ZaberCommand:
        """Parse a command line (the emulator's side). Device and axis default to 0."""
        text = _split_checksum(line.strip())
        if not text.startswith("/"):
            raise ProtocolError(f"Zaber command {line!r} does not start with '/'")
        words = text[1:].split()
        numbers: list[int] = []
        while words and _is_number(words[0]) and len(numbers) < 3:
            numbers.append(int(words.pop(0)))
        device = numbers[0] if numbers else 0
        axis = numbers[1] if len(numbers) > 1 else 0
        message_id = numbers[2] if len(numbers) > 2 else None
        return cls(device, axis, " ".join(words), message_id)


@dataclass(frozen=True)
class ZaberReply:
    """``@``: the answer to one command; ``!``: an alert; ``#``: info text.

    Attributes:
        kind: "reply", "alert" or "info".
        is_ok: flag OK (False: RJ). Always True for alerts and info.
        is_busy: status BUSY.
        warning: highest-priority warning flag, "--" for none.
        data: the rest (return value, RJ reason, info text).
    """

    kind: Literal["reply", "alert", "info"]
    device: int
    axis: int
    message_id: int | None = None
    is_ok: bool = True
    is_busy: bool = False
    warning: str = "--"
    data: str = ""

    def encode(self, with_checksum: bool = False) -> bytes:
        """Bytes on the wire, CRLF-terminated (the emulator's side).

        >>> ZaberReply("reply", 1, 0, data="0").encode()
        b'@01 0 OK IDLE -- 0\\r\\n'
        """
        head = f"{self.device:02d} {self.axis}"
        if self.kind == "info":
            body = f"{head} {self.data}"
            mark = "#"
        else:
            status = "BUSY" if self.is_busy else "IDLE"
            if self.kind == "alert":
                body, mark = f"{head} {status} {self.warning}", "!"
            else:
                ident = f" {self.message_id}" if self.message_id is not None else ""
                flag = "OK" if self.is_ok else "RJ"
                body, mark = f"{head}{ident} {flag} {status} {self.warning} {self.data or '0'}", "@"
        if with_checksum:
            body += f":{checksum(body):02X}"
        return f"{mark}{body}\r\n".encode("ascii")

    @property
    def value(self) -> int:
        """DATA as an integer (``get pos``)."""
        word = self.data.split()[0] if self.data.split() else ""
        digits = word[1:] if word.startswith("-") else word
        if not _is_number(digits):
            raise ProtocolError(f"Zaber reply data {self.data!r} is not an integer of at most "
                                f"{_MAX_DIGITS} digits")
        return int(word)

    def raise_for_fault(self, where: str) -> None:
        """Raise :class:`ZaberRejectedError` for RJ, :class:`DeviceFaultError` for an F* flag."""
        if not self.is_ok:
            raise ZaberRejectedError(f"{where}: Zaber device {self.device} axis {self.axis} rejected "
                                     f"the command ({self.data})", self.data)
        if self.warning.startswith("F"):
            meaning = WARNING_FLAGS.get(self.warning, "unknown fault")
            raise DeviceFaultError(f"{where}: Zaber device {self.device} axis {self.axis} reports "
                                   f"{self.warning} ({meaning}); fix the cause, then send "
                                   f"'warnings clear'")


def parse_reply(line: str) -> ZaberReply:
    """Parse one device line (``@``, ``!`` or ``#``).

    >>> parse_reply("@01 1 12 RJ IDLE -- BADCOMMAND").data
    'BADCOMMAND'

    Raises:
        ProtocolError: not a Zaber reply, or a bad checksum.
    """
    text = _split_checksum(line.strip())
    if not text or text[0] not in "@!#":
        raise ProtocolError(f"not a Zaber reply: {line!r}")
    mark, words = text[0], text[1:].split()
    try:
        device, axis = int(words[0]), int(words[1])
        if mark == "#":
            return ZaberReply("info", device, axis, data=" ".join(words[2:]))
        if mark == "!":
            return ZaberReply("alert", device, axis, is_busy=_status(words[2]), warning=words[3],
                              data=" ".join(words[4:]))
        rest = words[2:]
        message_id = int(rest.pop(0)) if rest and _is_number(rest[0]) else None
        flag, status, warning = rest[0], rest[1], rest[2]
        if flag not in ("OK", "RJ") or len(warning) != 2:
            raise ValueError(flag)
        return ZaberReply("reply", device, axis, message_id, flag == "OK", _status(status), warning,
                          " ".join(rest[3:]))
    except (IndexError, ValueError) as err:
        raise ProtocolError(f"malformed Zaber reply {line!r}") from err


_MAX_DIGITS = 19  # a device's values are 64-bit integers at most


def _is_number(word: str) -> bool:
    """ASCII digits only (``'²'.isdigit()`` is true, and ``int`` refuses it), and not too long."""
    return word.isascii() and word.isdigit() and len(word) <= _MAX_DIGITS


def _status(word: str) -> bool:
    if word not in ("BUSY", "IDLE"):
        raise ValueError(word)
    return word == "BUSY"
