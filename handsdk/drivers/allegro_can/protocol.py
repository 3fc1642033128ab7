"""The Allegro Hand V4 CAN protocol as data: one frame table and pure codec functions.

Owns the frame table (id, DLC, payload layout, unit, direction, public source), the 11-bit ID
layout with the hand id, and the scalings (encoder counts <-> rad, normalised duty <-> PWM).
Imports nothing but the standard library, numpy and ``handsdk.interfaces.errors``: no bus, no
threads, no I/O, so the driver and the firmware emulator share it and golden frames test it alone.

Every fact cites ``shared/reference/allegro.md`` (which names the public repositories: LNX4 =
``simlabrobotics/allegro_hand_linux_v4``, ROS4 = ``simlabrobotics/allegro_hand_ros_v4``, ROS2 =
``Wonikrobotics-git/allegro_hand_ros2``).

ID layout (§1.2, LNX4 ``grasp/canAPI.cpp``, ROS4 ``candrv/pcan.cpp``, ROS2 ``v4_spec.hpp``
``can_id_t``), standard 11-bit frames::

    bit   10 ........ 2   1   0
          [ command id  ][hand id]      can_id = (command_id << 2) | hand_id

Payloads are little-endian (§6 "Parsing"). Per-finger messages use four consecutive command ids,
finger 0 = index, 1 = middle, 2 = ring, 3 = thumb (§1.3 "Finger order"); inside a frame, joint 0 =
base roll ... joint 3 = distal.

>>> frame = set_torque(3, [100, -100, 0, 5])
>>> hex(frame.arbitration_id), frame.data.hex()
('0x18c', '64009cff00000500')
>>> decode(frame)
TorqueCommand(finger=3, pwm=(100, -100, 0, 5))
"""

from __future__ import annotations

import enum
import math
import struct
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal, NamedTuple

import numpy as np
import numpy.typing as npt

from handsdk.interfaces.errors import ProtocolError

if TYPE_CHECKING:  # the type only: the codec stays free of python-can at run time
    from handsdk.drivers._can import FrameLike

N_FINGERS = 4
JOINTS_PER_FINGER = 4
MAX_HAND_ID = 3  # §1.2: the hand id is 2 bits
BITRATE = 1_000_000  # §1.1: 1 Mbit/s in LNX4, ROS4 and ROS2

# §1.5: rad = count * (333.3 / 65536) * pi / 180 (LNX4 main.cpp, ROS4 _parseMessage, ROS2
# data_position_t::scale_factor_); counts are signed int16, already zeroed by the firmware.
RAD_PER_COUNT = (333.3 / 65536.0) * math.pi / 180.0
# §1.5: pwm = duty * 1200 on V4 at 12 V (LNX4 tau_cov_const_v4, ROS2 TORQUE2PWM).
PWM_PER_DUTY = 1200.0
INT16_MIN, INT16_MAX = -32768, 32767

TemperatureLayout = Literal["int32", "per_joint"]


class Direction(enum.Enum):
    TO_HAND = "host->hand"
    FROM_HAND = "hand->host"


class RawFrame(NamedTuple):
    """A CAN frame without a bus: what the codec produces and consumes.

    Attributes:
        arbitration_id: the 11-bit identifier.
        data: payload bytes (empty for a remote request).
        is_remote: a remote transmission request (RTR), DLC 0.
    """

    arbitration_id: int
    data: bytes
    is_remote: bool = False


@dataclass(frozen=True)
class FrameType:
    """One row of the frame table.

    Attributes:
        name: the message name used by the public drivers (``canDef.h``, ``v4_spec.hpp``).
        command_id: the (first) command id; per-finger messages use ``count`` consecutive ids.
        count: how many consecutive ids (4 for per-finger frames, else 1).
        layout: ``struct`` format of the payload ("" for none).
        min_dlc, max_dlc: accepted data lengths (bytes).
        fields: the names of the unpacked values.
        unit: what the values are.
        direction: who sends the data frame.
        can_request: the host may ask for it with an RTR on the same id.
        source: the section of ``reference/allegro.md`` and the public files behind it.
    """

    name: str
    command_id: int
    count: int
    layout: str
    min_dlc: int
    max_dlc: int
    fields: tuple[str, ...]
    unit: str
    direction: Direction
    can_request: bool
    source: str
    codec: struct.Struct = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "codec", struct.Struct(self.layout))

    def ids(self) -> range:
        return range(self.command_id, self.command_id + self.count)


_LNX4_ROS4 = "§1.3; LNX4 grasp/canDef.h, ROS4 candrv/candef.h, ROS2 v4_spec.hpp enum MessageId"
_J = ("j0", "j1", "j2", "j3")

#: The frame table (§1.3). Temperature has two published layouts; see :data:`TEMPERATURE_LAYOUTS`.
FRAMES: tuple[FrameType, ...] = (
    FrameType("SYSTEM_ON", 0x40, 1, "", 0, 0, (), "", Direction.TO_HAND, False, _LNX4_ROS4),
    FrameType("SYSTEM_OFF", 0x41, 1, "", 0, 0, (), "", Direction.TO_HAND, False, _LNX4_ROS4),
    FrameType("SET_TORQUE", 0x60, 4, "<4h", 8, 8, _J, "PWM counts (1200 = full duty, §1.5)",
              Direction.TO_HAND, False, _LNX4_ROS4),
    FrameType("CONFIG", 0x68, 1, "<BBI", 6, 6, ("set", "device_id", "baud"), "",
              Direction.TO_HAND, False, "§1.3 CONFIG; LNX4 41d3354 layout"),
    FrameType("SET_PERIOD", 0x81, 1, "<3H", 6, 6, ("position_ms", "imu_ms", "temperature_ms"),
              "ms (0 = stream off)", Direction.TO_HAND, False, _LNX4_ROS4),
    FrameType("SET_POSE", 0xE0, 4, "<4h", 8, 8, _J, "encoder counts (unused by V4 drivers)",
              Direction.TO_HAND, False, "§1.3 SET_POSE; ROS2 data_position_t"),
    FrameType("FINGER_POSE", 0x20, 4, "<4h", 8, 8, _J, "encoder counts (§1.5)",
              Direction.FROM_HAND, True, _LNX4_ROS4),
    FrameType("IMU", 0x30, 1, "<3H", 6, 8, ("roll", "pitch", "yaw"), "raw (ROS2 TEST PROTOCOL)",
              Direction.FROM_HAND, True, "§1.3 IMU; ROS2 v4_spec.hpp (unsigned, LE)"),
    FrameType("TEMPERATURE", 0x38, 4, "<4B", 4, 8, ("t0", "t1", "t2", "t3"), "deg C",
              Direction.FROM_HAND, True, "§1.3 TEMPERATURE; see TEMPERATURE_LAYOUTS"),
    FrameType("HAND_INFO", 0x80, 1, "<HHBBB", 7, 8,
              ("hardware_version", "firmware_version", "hand_type", "temperature_c", "status"),
              "", Direction.FROM_HAND, True, "§1.4; LNX4 main.cpp, ROS4 AllegroHandDrv.cpp, "
              "ROS2 v4_spec.hpp data_info_t"),
    FrameType("SERIAL", 0x88, 1, "<8s", 8, 8, ("text",), "ASCII", Direction.FROM_HAND, True,
              "§1.3 SERIAL; ROS2 data_serial_t"),
)

#: §1.3 TEMPERATURE: LNX4/ROS4 read bytes 0-3 as one int32 LE per sensor; ROS2
#: ``data_temperature_t`` reads 4 x uint8, one per joint of the finger.
TEMPERATURE_LAYOUTS: dict[str, struct.Struct] = {
    "int32": struct.Struct("<i"),
    "per_joint": struct.Struct("<4B"),
}

BY_NAME: dict[str, FrameType] = {f.name: f for f in FRAMES}
BY_COMMAND: dict[int, FrameType] = {cid: f for f in FRAMES for cid in f.ids()}


def _self_check() -> None:
    """The table refuses overlapping ids and layouts that do not fit their DLC."""
    seen: dict[int, str] = {}
    for frame in FRAMES:
        for cid in frame.ids():
            if cid in seen:
                raise AssertionError(f"{frame.name} overlaps {seen[cid]} at command id {cid:#x}")
            if (cid << 2) | MAX_HAND_ID > 0x7FF:
                raise AssertionError(f"{frame.name} does not fit an 11-bit id")
            seen[cid] = frame.name
        if not frame.min_dlc <= frame.codec.size <= frame.max_dlc and frame.name != "TEMPERATURE":
            raise AssertionError(f"{frame.name}: layout {frame.layout} does not fit its DLC")


_self_check()


# -- typed messages ------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class ServoCommand:
    is_on: bool


@dataclass(frozen=True, slots=True)
class TorqueCommand:
    finger: int
    pwm: tuple[int, int, int, int]


@dataclass(frozen=True, slots=True)
class PoseCommand:
    finger: int
    counts: tuple[int, int, int, int]


@dataclass(frozen=True, slots=True)
class PeriodCommand:
    position_ms: int
    imu_ms: int
    temperature_ms: int


@dataclass(frozen=True, slots=True)
class ConfigCommand:
    set: int
    device_id: int
    baud: int


@dataclass(frozen=True, slots=True)
class FingerPositions:
    finger: int
    counts: tuple[int, int, int, int]


@dataclass(frozen=True, slots=True)
class HandStatus:
    """§1.4 byte 6: bit0 servo on, bit1 high-temperature fault, bit2 internal-communication fault."""

    is_servo_on: bool
    is_over_temperature: bool
    has_internal_fault: bool

    @classmethod
    def from_byte(cls, value: int) -> HandStatus:
        return cls(bool(value & 0x1), bool(value & 0x2), bool(value & 0x4))

    def to_byte(self) -> int:
        return int(self.is_servo_on) | int(self.is_over_temperature) << 1 | int(self.has_internal_fault) << 2


@dataclass(frozen=True, slots=True)
class HandInfo:
    """§1.4 HAND_INFO reply. ``is_left``: byte 4 is 0 for a right hand, anything else left."""

    hardware_version: int
    firmware_version: int
    is_left: bool
    temperature_c: int
    status: HandStatus


@dataclass(frozen=True, slots=True)
class SerialNumber:
    text: str

    @property
    def full(self) -> str:
        """As ROS2 prints it: ``SAH040`` + the 8 characters (§1.3 SERIAL)."""
        return "SAH040" + self.text


@dataclass(frozen=True, slots=True)
class Temperature:
    """``index`` 0..3 (sensor or finger); ``celsius``: one value (int32) or four (per_joint)."""

    index: int
    celsius: tuple[int, ...]


@dataclass(frozen=True, slots=True)
class ImuReading:
    roll: int
    pitch: int
    yaw: int


@dataclass(frozen=True, slots=True)
class Request:
    """A remote request (RTR) for ``frame`` (its name) number ``index``."""

    frame: str
    index: int


Message = (ServoCommand | TorqueCommand | PoseCommand | PeriodCommand | ConfigCommand
           | FingerPositions | HandInfo | SerialNumber | Temperature | ImuReading | Request)


# -- ids -----------------------------------------------------------------------------------------
def can_id(command_id: int, hand_id: int = 0) -> int:
    """``(command_id << 2) | hand_id`` (§1.2)."""
    if not 0 <= hand_id <= MAX_HAND_ID:
        raise ProtocolError(f"hand id {hand_id} is outside 0..{MAX_HAND_ID}")
    return (command_id << 2) | hand_id


def split_id(arbitration_id: int) -> tuple[int, int]:
    """(command id, hand id) of a received 11-bit id (§1.2 "Receive")."""
    return (arbitration_id & 0x7FF) >> 2, arbitration_id & 0x3


def _frame_id(name: str, index: int, hand_id: int) -> int:
    frame = BY_NAME[name]
    if not 0 <= index < frame.count:
        raise ProtocolError(f"{name} index {index} is outside 0..{frame.count - 1}")
    return can_id(frame.command_id + index, hand_id)


def _pack(name: str, index: int, values: Sequence[object], hand_id: int) -> RawFrame:
    frame = BY_NAME[name]
    try:
        data = frame.codec.pack(*values)
    except struct.error as err:
        raise ProtocolError(f"cannot encode {name} from {tuple(values)}: {err}") from err
    return RawFrame(_frame_id(name, index, hand_id), data)


# -- host -> hand --------------------------------------------------------------------------------
def servo_on(hand_id: int = 0) -> RawFrame:
    """SYSTEM_ON, DLC 0 (§1.3)."""
    return RawFrame(_frame_id("SYSTEM_ON", 0, hand_id), b"")


def servo_off(hand_id: int = 0) -> RawFrame:
    """SYSTEM_OFF, DLC 0 (§1.3)."""
    return RawFrame(_frame_id("SYSTEM_OFF", 0, hand_id), b"")


def set_period(position_ms: int, imu_ms: int = 0, temperature_ms: int = 0, hand_id: int = 0) -> RawFrame:
    """SET_PERIOD: 3 x uint16 LE ms [position, IMU, temperature]; 0 turns a stream off (§1.3)."""
    return _pack("SET_PERIOD", 0, (position_ms, imu_ms, temperature_ms), hand_id)


def set_torque(finger: int, pwm: Sequence[int] | npt.NDArray[np.int16], hand_id: int = 0) -> RawFrame:
    """SET_TORQUE for one finger: 4 x int16 LE PWM duty, joints 0..3 (§1.3)::

        byte  0   1 | 2   3 | 4   5 | 6   7
              j0 LE | j1 LE | j2 LE | j3 LE     (int16, PWM counts)
    """
    return _pack("SET_TORQUE", finger, tuple(int(v) for v in pwm), hand_id)


def config(set_code: int, device_id: int, baud: int = 0, hand_id: int = 0) -> RawFrame:
    """CONFIG in the post-Dec-2018 layout (§1.3): byte0 set, byte1 device id, bytes 2-5 baud."""
    return _pack("CONFIG", 0, (set_code, device_id, baud), hand_id)


def request(name: str, index: int = 0, hand_id: int = 0) -> RawFrame:
    """A remote request (RTR, DLC 0) for a frame the hand answers (§1.3, §1.6)."""
    if not BY_NAME[name].can_request:
        raise ProtocolError(f"{name} cannot be requested by RTR")
    return RawFrame(_frame_id(name, index, hand_id), b"", is_remote=True)


_HAND_TORQUES = struct.Struct("<16h")


def hand_torque_payloads(pwm: Sequence[int]) -> tuple[bytes, bytes, bytes, bytes]:
    """The control loop's fast path: the four SET_TORQUE payloads for 16 PWM values in CAN
    joint order (finger f gets joints 4f..4f+3, same bytes as :func:`set_torque`)."""
    try:
        data = _HAND_TORQUES.pack(*pwm)
    except struct.error as err:
        raise ProtocolError(f"cannot encode SET_TORQUE from {tuple(pwm)}: {err}") from err
    return data[0:8], data[8:16], data[16:24], data[24:32]


# -- hand -> host (the firmware emulator sends these) --------------------------------------------
def finger_positions(finger: int, counts: Sequence[int] | npt.NDArray[np.int16], hand_id: int = 0) -> RawFrame:
    """FINGER_POSE for one finger: 4 x int16 LE encoder counts, same byte map as SET_TORQUE."""
    return _pack("FINGER_POSE", finger, tuple(int(v) for v in counts), hand_id)


def hand_info(info: HandInfo, hand_id: int = 0) -> RawFrame:
    """HAND_INFO reply (§1.4)::

        byte 0-1 hardware version LE | 2-3 firmware version LE | 4 hand type (0 right)
        byte 5 board temperature deg C | 6 status bits | 7 reserved (0)
    """
    frame = _pack("HAND_INFO", 0, (info.hardware_version, info.firmware_version, int(info.is_left),
                                   info.temperature_c, info.status.to_byte()), hand_id)
    return frame._replace(data=frame.data + b"\x00")


def serial_number(text: str, hand_id: int = 0) -> RawFrame:
    """SERIAL reply: 8 ASCII characters (§1.3)."""
    raw = text.encode("ascii")
    if len(raw) != 8:
        raise ProtocolError(f"a serial number is 8 ASCII characters, got {text!r}")
    return _pack("SERIAL", 0, (raw,), hand_id)


def temperature(index: int, celsius: Sequence[int], layout: TemperatureLayout, hand_id: int = 0) -> RawFrame:
    """TEMPERATURE reply in either published layout (§1.3), padded to 8 bytes.

    ``int32`` (LNX4/ROS4): bytes 0-3 one int32 LE; ``per_joint`` (ROS2): bytes 0-3 four uint8.
    """
    codec = TEMPERATURE_LAYOUTS[layout]
    try:
        data = codec.pack(*(int(c) for c in celsius))
    except struct.error as err:
        raise ProtocolError(f"cannot encode TEMPERATURE ({layout}) from {tuple(celsius)}: {err}") from err
    return RawFrame(_frame_id("TEMPERATURE", index, hand_id), data.ljust(8, b"\x00"))


def imu(roll: int, pitch: int, yaw: int, hand_id: int = 0) -> RawFrame:
    """IMU: 3 x uint16 LE raw (ROS2's byte order, §1.3)."""
    return _pack("IMU", 0, (roll, pitch, yaw), hand_id)


# -- decoding ------------------------------------------------------------------------------------
def frame_type(arbitration_id: int) -> FrameType | None:
    """The table row for a received id, or None for an id the protocol does not define."""
    return BY_COMMAND.get((arbitration_id & 0x7FF) >> 2)


def decode(frame: FrameLike, temperature_layout: TemperatureLayout = "int32") -> Message:
    """Decode any frame of the table into its typed message.

    Raises:
        ProtocolError: unknown id, or a data length outside the table's range.
    """
    command_id = (frame.arbitration_id & 0x7FF) >> 2
    kind = BY_COMMAND.get(command_id)
    if kind is None:
        raise ProtocolError(f"unknown Allegro command id {command_id:#x} (CAN id {frame.arbitration_id:#x})")
    index = command_id - kind.command_id
    if frame.is_remote:
        return Request(kind.name, index)
    data = bytes(frame.data)
    if not kind.min_dlc <= len(data) <= kind.max_dlc:
        raise ProtocolError(
            f"{kind.name} frame {frame.arbitration_id:#x} has DLC {len(data)}, expected "
            f"{kind.min_dlc}" + (f"..{kind.max_dlc}" if kind.max_dlc != kind.min_dlc else "")
        )
    if kind.name == "TEMPERATURE":
        return Temperature(index, TEMPERATURE_LAYOUTS[temperature_layout].unpack_from(data))
    values = kind.codec.unpack_from(data)
    return _build(kind.name, index, values)


def _build(name: str, index: int, values: tuple[object, ...]) -> Message:
    if name in ("SYSTEM_ON", "SYSTEM_OFF"):
        return ServoCommand(name == "SYSTEM_ON")
    if name == "SET_TORQUE":
        return TorqueCommand(index, values)  # type: ignore[arg-type]
    if name == "SET_POSE":
        return PoseCommand(index, values)  # type: ignore[arg-type]
    if name == "FINGER_POSE":
        return FingerPositions(index, values)  # type: ignore[arg-type]
    if name == "SET_PERIOD":
        return PeriodCommand(*values)  # type: ignore[arg-type]
    if name == "CONFIG":
        return ConfigCommand(*values)  # type: ignore[arg-type]
    if name == "IMU":
        return ImuReading(*values)  # type: ignore[arg-type]
    if name == "SERIAL":
        raw = values[0]
        text = raw.decode("ascii", errors="replace") if isinstance(raw, bytes) else str(raw)
        return SerialNumber(text)
    hw, fw, hand_type, temp, status = values
    return HandInfo(int(hw), int(fw), hand_type != 0, int(temp), HandStatus.from_byte(int(status)))  # type: ignore[call-overload]


_POSE = BY_NAME["FINGER_POSE"].codec


def decode_positions(data: bytes) -> tuple[int, int, int, int]:
    """The fast path of the control loop: the four int16 counts of a FINGER_POSE payload.

    Raises:
        ProtocolError: the payload is not 8 bytes.
    """
    if len(data) != 8:
        raise ProtocolError(f"FINGER_POSE has DLC {len(data)}, expected 8")
    a, b, c, d = _POSE.unpack(data)
    return a, b, c, d


# -- scalings (§1.5) -----------------------------------------------------------------------------
def counts_to_radians(counts: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Encoder counts -> rad (§1.5)."""
    return np.asarray(counts, dtype=np.float64) * RAD_PER_COUNT


def radians_to_counts(radians: npt.ArrayLike) -> npt.NDArray[np.int16]:
    """rad -> nearest encoder count, saturated to int16 (about +-2.9 rad)."""
    counts = np.rint(np.asarray(radians, dtype=np.float64) / RAD_PER_COUNT)
    return np.clip(counts, INT16_MIN, INT16_MAX).astype(np.int16)


def duty_to_pwm(duty: npt.ArrayLike) -> npt.NDArray[np.int16]:
    """Normalised duty (1.0 = full scale) -> PWM counts, rounded and saturated to int16 (§1.5).

    The per-joint clamp (§1.5 table) is the driver's job; this only scales.
    """
    pwm = np.rint(np.asarray(duty, dtype=np.float64) * PWM_PER_DUTY)
    return np.clip(pwm, INT16_MIN, INT16_MAX).astype(np.int16)


def pwm_to_duty(pwm: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """PWM counts -> normalised duty (§1.5)."""
    return np.asarray(pwm, dtype=np.float64) / PWM_PER_DUTY
