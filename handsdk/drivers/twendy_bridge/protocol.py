"""The twendy-bridge wire protocol, version 1: datagrams between a host and the hand's controller.

Specified in ``docs/protocols/twendy-bridge.md`` (the TWENDY-ONE's own controller protocol is
not public; this is the small protocol a lab implements on its controller). Every datagram is::

    header  <2sBBIId   magic b"TW", version 1, type, session, sequence, time (s, sender's clock)
    payload            by type (below), little-endian
    crc     <I         CRC-32 (zlib) of header + payload

This module only packs and parses; it owns no socket. Every malformed datagram raises
:class:`~handsdk.interfaces.errors.ProtocolError` naming what is wrong.
"""

from __future__ import annotations

import enum
import struct
import zlib
from dataclasses import dataclass

import numpy as np

from handsdk.interfaces.errors import ProtocolError

MAGIC = b"TW"
VERSION = 1
HEADER = struct.Struct("<2sBBIId")
CRC = struct.Struct("<I")
N_MOTORS, N_JOINTS, N_SPRINGS, N_FT, N_SKIN = 13, 16, 6, 4, 241
DEFAULT_PORT = 50420


class MsgType(enum.IntEnum):
    HELLO = 0x01  # host -> controller: open a session
    COMMAND = 0x02  # host -> controller: 13 motor targets, rad
    ENABLE = 0x03  # host -> controller: servo on (1) or off (0)
    HEARTBEAT = 0x04  # host -> controller: still here (any host datagram also counts)
    BYE = 0x05  # host -> controller: servo off and close the session
    WELCOME = 0x81  # controller -> host: session opened; the hand's sizes and rate
    STATE = 0x82  # controller -> host: one sample, every period
    ERROR = 0x8F  # controller -> host: a refusal or a fault


class ErrorCode(enum.IntEnum):
    BUSY = 1  # another host holds the session
    BAD_DATAGRAM = 2  # CRC, magic, version, length or unknown type
    OVER_LIMIT = 3  # a target outside the motor limits: refused, servo off
    WATCHDOG = 4  # no datagram from the host within the watchdog: servo off
    NOT_ENABLED = 5  # a command while the servo is off
    NO_SESSION = 6  # a datagram with a session the controller does not know


class Status(enum.IntFlag):
    NONE = 0
    ENABLED = 0x01  # servo on
    OVER_LIMIT = 0x02  # a motor is outside its limits (the controller has stopped)
    FAULT = 0x04  # any other controller fault (the controller has stopped)
    WATCHDOG = 0x08  # the watchdog stopped the servo


WELCOME = struct.Struct("<HHHHI16s")  # n_motors, n_joints, n_springs, n_skin, period_us, model
COMMAND = struct.Struct(f"<{N_MOTORS}f")
ENABLE = struct.Struct("<B")
ERROR = struct.Struct("<H48s")
# motors, velocities, torques (13 each), springs (6), wrenches (4 x 6), skin (241 x uint8), status
STATE = struct.Struct(f"<{3 * N_MOTORS}f{N_SPRINGS}f{6 * N_FT}f{N_SKIN}BH")
_PAYLOAD = {MsgType.HELLO: 0, MsgType.COMMAND: COMMAND.size, MsgType.ENABLE: ENABLE.size,
            MsgType.HEARTBEAT: 0, MsgType.BYE: 0, MsgType.WELCOME: WELCOME.size,
            MsgType.STATE: STATE.size, MsgType.ERROR: ERROR.size}


@dataclass(frozen=True)
class Datagram:
    type: MsgType
    session: int
    sequence: int
    time: float
    payload: bytes = b""


@dataclass(frozen=True)
class Welcome:
    n_motors: int
    n_joints: int
    n_springs: int
    n_skin: int
    period: float  # s
    model: str


@dataclass(frozen=True)
class State:
    motors: np.ndarray  # (13,) rad
    velocities: np.ndarray  # (13,) rad/s
    torques: np.ndarray  # (13,) N*m
    springs: np.ndarray  # (6,) rad
    wrenches: np.ndarray  # (4, 6) N, N*m: index, middle, little, thumb
    skin: np.ndarray  # (241,) counts, uint8
    status: Status


def encode(d: Datagram) -> bytes:
    expected = _PAYLOAD[d.type]
    if len(d.payload) != expected:
        raise ProtocolError(f"{d.type.name} payload is {len(d.payload)} bytes, expected {expected}")
    body = HEADER.pack(MAGIC, VERSION, d.type, d.session & 0xFFFFFFFF, d.sequence & 0xFFFFFFFF, d.time) + d.payload
    return body + CRC.pack(zlib.crc32(body))


def decode(raw: bytes) -> Datagram:
    """Parse and check one datagram (magic, version, CRC, type, length)."""
    if len(raw) < HEADER.size + CRC.size:
        raise ProtocolError(f"datagram of {len(raw)} bytes is shorter than a header and CRC")
    body, (crc,) = raw[:-CRC.size], CRC.unpack(raw[-CRC.size:])
    if zlib.crc32(body) != crc:
        raise ProtocolError("datagram CRC mismatch")
    magic, version, kind, session, sequence, time = HEADER.unpack_from(body)
    if magic != MAGIC:
        raise ProtocolError(f"bad magic {magic!r}")
    if version != VERSION:
        raise ProtocolError(f"protocol version {version}, this host speaks {VERSION}")
    try:
        mtype = MsgType(kind)
    except ValueError as err:
        raise ProtocolError(f"unknown message type 0x{kind:02x}") from err
    payload = body[HEADER.size:]
    if len(payload) != _PAYLOAD[mtype]:
        raise ProtocolError(f"{mtype.name} payload is {len(payload)} bytes, expected {_PAYLOAD[mtype]}")
    return Datagram(mtype, session, sequence, time, payload)


def pack_command(targets: np.ndarray) -> bytes:
    values = np.asarray(targets, dtype=np.float64)
    if values.shape != (N_MOTORS,) or not np.all(np.isfinite(values)):
        raise ProtocolError(f"a command takes {N_MOTORS} finite motor targets, got {values.shape}")
    return COMMAND.pack(*values.tolist())


def unpack_command(payload: bytes) -> np.ndarray:
    return np.array(COMMAND.unpack(payload), dtype=np.float64)


def pack_state(s: State) -> bytes:
    skin = np.clip(np.rint(np.asarray(s.skin, dtype=np.float64)), 0, 255).astype(int)
    return STATE.pack(*np.concatenate([s.motors, s.velocities, s.torques, s.springs,
                                       np.asarray(s.wrenches).ravel()]).tolist(), *skin.tolist(), int(s.status))


def unpack_state(payload: bytes) -> State:
    values = STATE.unpack(payload)
    n = 3 * N_MOTORS
    floats = np.array(values[:n + N_SPRINGS + 6 * N_FT], dtype=np.float64)
    skin = np.array(values[n + N_SPRINGS + 6 * N_FT:-1], dtype=np.float64)
    return State(floats[:N_MOTORS], floats[N_MOTORS:2 * N_MOTORS], floats[2 * N_MOTORS:n],
                 floats[n:n + N_SPRINGS], floats[n + N_SPRINGS:].reshape(N_FT, 6), skin, Status(values[-1]))


def pack_welcome(w: Welcome) -> bytes:
    return WELCOME.pack(w.n_motors, w.n_joints, w.n_springs, w.n_skin, round(w.period * 1e6),
                        w.model.encode("ascii")[:16])


def unpack_welcome(payload: bytes) -> Welcome:
    m, j, s, k, period_us, model = WELCOME.unpack(payload)
    return Welcome(m, j, s, k, period_us * 1e-6, model.rstrip(b"\0").decode("ascii", "replace"))


def pack_error(code: ErrorCode, text: str) -> bytes:
    return ERROR.pack(int(code), text.encode("ascii", "replace")[:48])


def unpack_error(payload: bytes) -> tuple[int, str]:
    code, text = ERROR.unpack(payload)
    return int(code), text.rstrip(b"\0").decode("ascii", "replace")
