"""GRBL 1.1 (G-code over serial): replies, status reports, error and alarm tables.

Facts (reference/stage_twendy.md A.3; gnea/grbl ``doc/markdown/interface.md``,
``doc/markdown/realtime_cmds.md``, ``doc/csv/error_codes_en_US.csv``,
``doc/csv/alarm_codes_en_US.csv`` [S17]; issues gnea/grbl #160 [S18], grbl/grbl #978 [S19]):

* 115200 8N1; one line per command; Grbl answers every line with ``ok`` or ``error:N``;
* simple streaming: send a line, wait for its ``ok``; never more than the 128-byte RX buffer
  unanswered (sending everything at once overruns it, #978);
* realtime bytes, never answered with ``ok``: ``?`` status, ``~`` resume, ``!`` feed hold, 0x18 soft
  reset (which prints the welcome line ``Grbl 1.1x ['$' for help]``);
* opening the port resets an Arduino through DTR; the welcome line follows (#160);
* with homing enabled (``$22=1``) Grbl boots in Alarm and needs ``$H`` (home) or ``$X`` (unlock);
* status 1.1: ``<Idle|MPos:0.000,-10.000,5.000|FS:0,0|WCO:...>``; 0.9:
  ``<Idle,MPos:0.000,0.000,0.000,WPos:...>``; positions in mm; WPos = MPos - WCO;
* ``ALARM:N`` (1-9) and ``[MSG:...]`` lines arrive unsolicited;
* a hard or soft limit (ALARM:1, ALARM:2) is a critical event: ``[MSG:Reset to continue]``
  follows, and Grbl takes nothing but a soft reset (it answers no ``?`` meanwhile); after the reset
  it is in Alarm until ``$H`` or ``$X`` (interface.md, "Feedback Messages", "Status Reports");
* feed hold: ``Hold:1`` while decelerating ("reset will throw an alarm"), ``Hold:0`` once at rest;
  a reset in ``Hold:0`` or at rest keeps the position, one while moving throws ALARM:3;
* ``$G`` answers ``[GC:...]`` then ``ok``; lines are answered in the order sent, so the ``ok``
  after a ``[GC:`` line ends every earlier line's answer (the driver's resynchronisation).

This module imports nothing from handsdk but the errors.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from handsdk.interfaces.errors import DeviceFaultError, ProtocolError
from handsdk.interfaces.samples import FloatArray

BAUDRATE = 115200
RX_BUFFER_SIZE = 128  # bytes, Grbl's serial receive buffer [S17]
SOFT_RESET = b"\x18"
STATUS_QUERY = b"?"
FEED_HOLD = b"!"
CYCLE_START = b"~"
PARSER_STATE = "$G"  # answered by one [GC:...] line, then ok
RESET_TO_CONTINUE = "[MSG:Reset to continue]"
CRITICAL_ALARMS = frozenset({1, 2})  # hard and soft limit: locked until a soft reset [S17]
HOMING_ALARMS = frozenset({6, 7, 8, 9})
STATES = ("Idle", "Run", "Hold", "Jog", "Alarm", "Door", "Check", "Home", "Sleep")

# error:N meanings, paraphrased from doc/csv/error_codes_en_US.csv [S17]
ERROR_CODES: dict[int, str] = {
    1: "G-code word without a letter", 2: "bad or missing numeric value",
    3: "'$' system command not recognised", 4: "negative value where a positive one is expected",
    5: "homing is not enabled ($22)", 6: "step pulse shorter than 3 us",
    7: "EEPROM read failed; defaults restored", 8: "'$' command needs Grbl idle",
    9: "G-code locked out during alarm or jog", 10: "soft limits need homing enabled",
    11: "line too long; not executed", 12: "setting exceeds the maximum step rate",
    13: "safety door open", 14: "build info or startup line too long for EEPROM",
    15: "jog target exceeds machine travel", 16: "invalid jog command",
    17: "laser mode needs PWM output", 20: "unsupported or invalid G-code",
    21: "two G-codes of one modal group", 22: "feed rate not set", 23: "G-code needs an integer",
    24: "two G-codes both need axis words", 25: "G-code word repeated",
    26: "axis words missing", 27: "line number out of range", 28: "P or L word missing",
    29: "unsupported work coordinate system", 30: "G53 needs G0 or G1 mode",
    31: "axis words unused with G80", 32: "arc without axis words in plane",
    33: "invalid motion target", 34: "arc radius error", 35: "arc offset word missing",
    36: "unused G-code words left over", 37: "tool length offset on wrong axis",
    38: "tool number above maximum",
}
# ALARM:N meanings, paraphrased from doc/csv/alarm_codes_en_US.csv [S17]
ALARM_CODES: dict[int, str] = {
    1: "hard limit triggered", 2: "soft limit: target exceeds machine travel",
    3: "reset while in motion; position lost", 4: "probe fail: not in expected initial state",
    5: "probe fail: no contact", 6: "homing fail: reset during homing",
    7: "homing fail: safety door opened", 8: "homing fail: pull-off did not clear the switch",
    9: "homing fail: limit switch not found",
}

_STATUS_RE = re.compile(r"^<([A-Za-z]+)(?::(\d))?[|,](.*)>$", re.ASCII)
_BANNER_RE = re.compile(r"^Grbl \S+ \[.*\]$")


class GrblError(ProtocolError):
    """Grbl answered ``error:N`` (``code``)."""

    def __init__(self, message: str, code: int) -> None:
        super().__init__(message)
        self.code = code


class GrblAlarmError(DeviceFaultError):
    """Grbl is in Alarm (``code`` from ``ALARM:N``, or 0 when only the state says so)."""

    def __init__(self, message: str, code: int) -> None:
        super().__init__(message)
        self.code = code


class GrblHomingError(GrblAlarmError):
    """Homing failed (ALARM:6-9), after the driver's own recovery: a person has to look (limit
    switches, wiring, an obstacle) before homing again."""


def error_for(line: str, where: str) -> GrblError | GrblAlarmError | None:
    """The typed error an ``error:N`` or ``ALARM:N`` line means, else None."""
    for prefix, table in (("error:", ERROR_CODES), ("ALARM:", ALARM_CODES)):
        if line.startswith(prefix):
            digits = line[len(prefix):]
            if not (digits.isascii() and digits.isdigit() and len(digits) <= 3):
                raise ProtocolError(f"{where}: malformed Grbl line {line!r}")
            code = int(digits)
            text = table.get(code, "unknown code")
            if prefix == "error:":
                return GrblError(f"{where}: Grbl error {code} ({text})", code)
            if code in CRITICAL_ALARMS:
                advice = "Grbl is locked until a soft reset; home() resets and homes it"
            else:
                advice = "home() once the cause is fixed"
            return GrblAlarmError(f"{where}: Grbl alarm {code} ({text}); {advice}", code)
    return None


def is_banner(line: str) -> bool:
    """The welcome line Grbl prints after a reset: ``Grbl 1.1h ['$' for help]``."""
    return bool(_BANNER_RE.match(line))


@dataclass(frozen=True)
class GrblStatus:
    """One status report.

    Attributes:
        state: one of :data:`STATES`.
        machine_position: (3,) mm, MPos (computed from WPos + WCO when only WPos is reported,
            or WPos when no offset is known).
        work_offset: (3,) mm, WCO when the report carries it (1.1 sends it only now and then;
            0.9: MPos - WPos), else None. Work position = MPos - WCO, the frame G90 moves use.
    """

    state: str
    machine_position: FloatArray
    substate: int | None = None
    work_offset: FloatArray | None = None

    @property
    def is_idle(self) -> bool:
        return self.state == "Idle"


def _xyz(text: str) -> FloatArray:
    values = [float(v) for v in text.split(",")]
    if len(values) < 3 or not all(np.isfinite(values)):
        raise ValueError(text)
    return np.array(values[:3])


def parse_status(line: str) -> GrblStatus:
    """Parse a 1.1 (``|``-separated) or 0.9 (``,``-separated) status report.

    >>> parse_status("<Idle|MPos:0.000,-10.000,5.000|FS:0,0>").machine_position.tolist()
    [0.0, -10.0, 5.0]
    >>> parse_status("<Run,MPos:1.000,2.000,3.000,WPos:1.000,2.000,3.000>").state
    'Run'

    Raises:
        ProtocolError: not a status report.
    """
    match = _STATUS_RE.match(line.strip())
    if match is None or match.group(1) not in STATES:
        raise ProtocolError(f"not a Grbl status report: {line!r}")
    state, sub, rest = match.group(1), match.group(2), match.group(3)
    fields: dict[str, str] = {}
    try:
        if "|" in rest or rest.count(":") == 1 or not rest.startswith(("MPos:", "WPos:")):
            for part in rest.split("|"):
                key, _, value = part.partition(":")
                fields[key] = value
        else:  # 0.9: MPos:x,y,z,WPos:x,y,z
            for chunk in re.finditer(r"(\w+):([-\d.,]+?)(?=,\w+:|$)", rest, re.ASCII):
                fields[chunk.group(1)] = chunk.group(2)
        offset = _xyz(fields["WCO"]) if "WCO" in fields else None
        if "MPos" in fields:
            mpos = _xyz(fields["MPos"])
            if offset is None and "WPos" in fields:
                offset = mpos - _xyz(fields["WPos"])
        elif "WPos" in fields:
            mpos = _xyz(fields["WPos"]) + (offset if offset is not None else 0.0)
        else:
            raise ValueError("no position")
    except ValueError as err:
        raise ProtocolError(f"malformed Grbl status report {line!r}") from err
    return GrblStatus(state, mpos, int(sub) if sub is not None else None, offset)


def format_status(state: str, machine_position_mm: FloatArray) -> str:
    """A 1.1 status report (the emulator's side)."""
    x, y, z = (float(v) for v in machine_position_mm)
    return f"<{state}|MPos:{x:.3f},{y:.3f},{z:.3f}|FS:0,0>"
